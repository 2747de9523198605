// Adding a world takes one new folder and one registry entry: the replay
// world of this folder (replay_world.hpp), registered here beside the
// built-in ones, runs through intman's own code paths (PrepareRun, Execute,
// the run's file outputs, and intman compare's workers) as the kinematic
// world does. Replaying a kinematic run's trajectories.csv under the same
// controller gives that run again, file for file, and the same comparison.
#include "replay_world.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <fstream>

#include "compare/compare_runner.hpp"
#include "run/run_outputs.hpp"
#include "run_helpers.hpp"
#include "test_worlds.hpp"
#include "util/output_directory.hpp"

namespace intman {
namespace {

namespace fs = std::filesystem;
using testing::FreshTempDir;
using testing::Slurp;

// Sim-2 with 60 s streams (20 s warm-up), written into `dir`.
fs::path ShortSim2(const fs::path& dir) {
  std::string toml = Slurp(testing::SourceDir() / "scenarios" / "sim-2.toml");
  for (const auto& [from, to] :
       {std::pair<std::string, std::string>{"duration_s = 300.0", "duration_s = 60.0"},
        {"warmup_s = 90.0", "warmup_s = 20.0"}}) {
    const size_t at = toml.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    if (at != std::string::npos) toml.replace(at, from.size(), to);
  }
  std::ofstream(dir / "short.toml") << toml;
  return dir / "short.toml";
}

// The built-in worlds and the replay world of the recordings in `dir`.
WorldRegistry WithReplay(const fs::path& dir) {
  WorldRegistry worlds = BuiltinWorlds();
  worlds.Add(testing::ReplayWorld(dir));
  return worlds;
}

// One stream of `scenario` (as intman compare makes it: the policy, the
// seed, rate 0.1) in `world`, its run directory written into `out`.
RunResult RunStream(const fs::path& scenario, const std::string& policy, uint64_t seed,
                    const std::string& world, const WorldRegistry& worlds, const fs::path& out) {
  ScenarioConfig sc = LoadScenario(scenario.string());
  sc.policy = policy;
  sc.traffic.mode = TrafficMode::kHomogeneous;
  sc.traffic.rate_per_lane = 0.1;
  sc.seed = seed;
  sc.Validate();
  RunConfig config;
  config.world = world;
  NetworkCache networks;
  PreparedRun run = PrepareRun(sc, config, worlds, networks);
  OutputDirectory dir(out.string(), OutputKind::kRun);
  const auto outputs = RunFileOutputs(dir, run.spec);
  std::vector<RunObserver*> observers;
  for (const auto& o : outputs) observers.push_back(o.get());
  RunResult r = Execute(run, observers);
  dir.Commit();
  return r;
}

TEST(ReplayWorld, ReplayingAKinematicRunGivesItsFilesAgain) {
  const fs::path dir = FreshTempDir("replay_world_run");
  const fs::path scenario = ShortSim2(dir);
  const WorldRegistry worlds = WithReplay(dir / "rec");
  const RunResult recorded =
      RunStream(scenario, "ttr", 40, "kinematic", worlds, dir / "rec" / "ttr-40");
  const RunResult replayed = RunStream(scenario, "ttr", 40, "replay", worlds, dir / "replay");
  ASSERT_GT(recorded.robots_admitted, 5);
  EXPECT_EQ(replayed.robots_admitted, recorded.robots_admitted);
  EXPECT_EQ(replayed.safety_violations, 0);
  for (const char* file : {"trajectories.csv", "robots.csv", "collisions.csv"})
    EXPECT_EQ(Slurp(dir / "replay" / file), Slurp(dir / "rec" / "ttr-40" / file)) << file;
  const nlohmann::json summary = nlohmann::json::parse(Slurp(dir / "replay" / "summary.json"));
  EXPECT_EQ(summary.value("backend", ""), "replay");
}

TEST(ReplayWorld, ARunTheRecordingDoesNotHoldIsAWorldError) {
  const fs::path dir = FreshTempDir("replay_world_other");
  const fs::path scenario = ShortSim2(dir);
  const WorldRegistry worlds = WithReplay(dir / "rec");
  RunStream(scenario, "ttr", 40, "kinematic", worlds, dir / "rec" / "ttr-40");
  // Seed 41's robots arrive at other times than those recorded with seed 40.
  fs::copy(dir / "rec" / "ttr-40", dir / "rec" / "ttr-41");
  EXPECT_THROW(RunStream(scenario, "ttr", 41, "replay", worlds, dir / "replay"), WorldError);
  EXPECT_THROW(RunStream(scenario, "cdt", 40, "replay", worlds, dir / "none"), InputError);
}

TEST(ReplayWorld, CompareRunsItAsItRunsTheWorldItReplays) {
  const fs::path dir = FreshTempDir("replay_world_compare");
  const fs::path scenario = ShortSim2(dir);
  const WorldRegistry worlds = WithReplay(dir / "rec");
  for (const std::string policy : {"ttr", "cdt"})
    for (const uint64_t seed : {40, 41})
      RunStream(scenario, policy, seed, "kinematic", worlds,
                dir / "rec" / fmt::format("{}-{}", policy, seed));
  CompareSettings settings;
  settings.scenarios = {scenario.string()};
  settings.policies = {"ttr", "cdt"};
  settings.rates = {0.1};
  settings.streams = 2;
  settings.first_seed = 40;
  settings.worlds = &worlds;
  const std::atomic<bool> stop{false};
  for (const std::string world : {"kinematic", "replay"}) {
    settings.backend = world;
    const CompareReport r = RunComparison(settings, dir / world, 2, false, stop);
    EXPECT_EQ(r.jobs, 4);
    EXPECT_EQ(r.failed, 0) << Slurp(dir / world / "failures.csv");
    EXPECT_EQ(r.check_violations, 0);
  }
  EXPECT_EQ(Slurp(dir / "replay" / "streams.csv"), Slurp(dir / "kinematic" / "streams.csv"));
  EXPECT_EQ(Slurp(dir / "replay" / "tables.csv"), Slurp(dir / "kinematic" / "tables.csv"));
  // The built-in registry has no such world.
  settings.worlds = &TestWorlds();
  try {
    settings.Validate();
    FAIL() << "expected an error";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), "--backend replay: sumo or kinematic");
  }
}

}  // namespace
}  // namespace intman
