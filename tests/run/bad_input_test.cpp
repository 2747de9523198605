// Issue 31, the rules of bad input for `intman run`, `replay`, `scenario
// generate` and `mocap dump`: every option and scenario key with a bad value
// gives one line "intman: error: ...", exit status 2, writes nothing and
// changes no file, before any work starts (tests/support/bad_input.hpp).
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <thread>
#include <vector>

#include "bad_input.hpp"
#include "run_helpers.hpp"

namespace intman {
namespace {

using testing::BadInputCase;
using testing::ExpectCleanRefusals;
using testing::IntmanExe;
using testing::Slurp;
using testing::SourceDir;

std::string IntmanRun(const std::string& args) {
  return IntmanExe() + " run --quiet --backend kinematic --out o " + args;
}

// A scenario file holding `toml`, for the keys that have no option.
std::map<std::string, std::string> Scenario(const std::string& toml) { return {{"s.toml", toml}}; }
std::string RunScenario() { return IntmanRun("--scenario s.toml"); }

// Rule 1: a number too large (or too small) for the work it asks for is
// refused in one line before any work starts, naming the field and its bound.
TEST(BadInput, HugeValuesAreRefusedBeforeAnyWork) {
  ExpectCleanRefusals(
      "intman",
      {
          {IntmanRun("--duration 1e12"), "timing.duration_s: must be at most 86400 s"},
          {IntmanRun("--duration 1e308"), "timing.duration_s: must be at most 86400 s"},
          {IntmanRun("--rate 1e9"), "traffic.rate_per_lane: must be at most 10 robots/lane/s"},
          {IntmanRun("--lane-rates 1=1e9"), "traffic.lane_rates.1: must be at most 10"},
          {IntmanRun("--sim-step 1e-300"), "timing.sim_step_s: must be at least 0.001 s"},
          {IntmanRun("--plan-step 1e9"), "timing.plan_step_s: must be at most 60 s"},
          {IntmanRun("--horizon 1e308"), "timing.horizon_s: must be at most 3600 s"},
          {IntmanRun("--plan-step 0.1 --sim-step 0.1 --horizon 1200"),
           "timing.horizon_s: must be at most 10000 plan steps"},
          {IntmanRun("--warmup 1e308"), "timing.warmup_s"},
          {IntmanRun("--seed 18446744073709551616"), "--seed"},
          {IntmanRun("--traci-wait 1e9"), "--traci-wait"},
          // The work of the whole stream: the robots it expects, the steps.
          {IntmanRun("--rate 9 --duration 86000"), "asks for 6.19e+06 robots; at most 200000"},
          {IntmanRun("--sim-step 0.001 --plan-step 0.001 --horizon 6 --duration 86400"),
           "simulation steps"},
          {RunScenario(), "timing.drain_limit_s: must be at most 86400 s",
           Scenario("[timing]\ndrain_limit_s = 1e308\n")},
          {RunScenario(), "timing.coordination_period_s: must be at most 3600 s",
           Scenario("[timing]\ncoordination_period_s = 1e9\nhorizon_s = 2e9\n")},
          {RunScenario(), "timing.reward_horizon_s: must be at most 3600 s",
           Scenario("[timing]\nreward_horizon_s = 1e308\n")},
          {RunScenario(), "traffic.burst.period_s: must be at most 86400 s",
           Scenario("[traffic]\nmode = \"burst\"\n[traffic.burst]\nperiod_s = 1e308\n")},
          {RunScenario(), "traffic.burst.high_rate: must be at most 10",
           Scenario("[traffic.burst]\nhigh_rate = 1e9\n")},
          {RunScenario(), "traffic.random.resample_period_s: must be at most 86400 s",
           Scenario("[traffic.random]\nresample_period_s = 1e308\n")},
          {RunScenario(), "traffic.random.rate_choices[0]: must be at most 10",
           Scenario("[traffic.random]\nrate_choices = [1e9]\n")},
          {RunScenario(), "traffic.rates[0]: must be at most 10",
           Scenario("[traffic]\nrates = [1e300]\n")},
          {RunScenario(), "robots.vmax_mps: must be at most 100 m/s",
           Scenario("[robots]\nvmax_mps = 1e308\n")},
          {RunScenario(), "robots.umax_mps2: must be at most 100 m/s^2",
           Scenario("[robots]\numax_mps2 = 1e308\n")},
          {RunScenario(), "robots.umin_mps2: must be at least -100 m/s^2",
           Scenario("[robots]\numin_mps2 = -1e300\n")},
          {RunScenario(), "robots.length_m: must be at most 100 m",
           Scenario("[robots]\nlength_m = 1e300\n")},
          {RunScenario(), "robots.width_m: must be at most 20 m",
           Scenario("[robots]\nwidth_m = 1e300\n")},
          {RunScenario(), "robots.tracking_error_bound_m: must be at most 10 m",
           Scenario("[robots]\ntracking_error_bound_m = 1e300\n")},
          {RunScenario(), "robots.lane_vmax_mps.1: must be at most 100 m/s",
           Scenario("[robots.lane_vmax_mps]\n1 = 1e300\n")},
          {RunScenario(), "robots.priorities[0]: must be at most 1000000, got 1e+300",
           Scenario("[robots]\npriorities = [1e300]\npriority_probabilities = [1.0]\n")},
          {IntmanExe() + " scenario generate --set timing.duration_s=1e308 --out g",
           "timing.duration_s: must be at most 86400 s"},
          {IntmanExe() + " scenario generate --rates 9 --set timing.duration_s=86000 --out g",
           "at most 200000 in one stream"},
          {IntmanExe() + " mocap dump --server 127.0.0.1 --timeout 1e308", "--timeout"},
      });
}

// Rule 2: no input reaches an internal error. Every option of `intman run`
// with values that are bad for it (NaN, infinities, signs, sizes, words).
TEST(BadInput, NoOptionOfRunReachesAnInternalError) {
  const std::vector<std::pair<std::string, std::vector<std::string>>> options = {
      {"--duration", {"nan", "inf", "-inf", "-1", "0", "1e308", "x"}},
      {"--warmup", {"nan", "inf", "-1", "300", "x"}},
      {"--rate", {"nan", "inf", "-1", "1e308", "x"}},
      {"--plan-step", {"nan", "inf", "0", "-1", "1e-300", "0.7"}},
      {"--sim-step", {"nan", "inf", "0", "-1", "1e-300", "2"}},
      {"--horizon", {"nan", "inf", "0", "-1", "1e308", "1e-300", "6.5"}},
      {"--traci-wait", {"nan", "inf", "0", "-1"}},
      {"--seed", {"-1", "1.5", "x", "99999999999999999999"}},
      {"--lane-rates", {"1", "1=", "=1", "x=1", "1=nan", "1=-1", "1=1e308", "99=0.1", ","}},
      {"--backend", {"x", ""}},
      {"--policy",
       {"x", "", "ttr:x=1", "bestseq:max_orders=-1", "bestseq:max_orders=1e308",
        "cml:file=missing.json", "sumo-native", "bestseq:max_orders=1e300",
        "bestseq:max_seconds=1e300", "bestseq:max_seconds=nan",
        "combined:max_orders=99999999999999999999", "combined:max_orders=1e13"}},
      // A name longer than the system takes (ENAMETOOLONG) was a filesystem_error.
      {"--scenario",
       {"missing.toml", "", "/", "sim-99", std::string(5000, 'x'),
        std::string(5000, 'x') + ".toml"}},
      {"--solver", {"x"}},
      {"--fallback-solver", {"x"}},
      {"--save-problems", {"x"}},
      {"--lab-config", {"missing.toml"}},
      {"--replay-session", {"missing.jsonl.gz"}},
      {"--traci", {"x", "localhost:0", "localhost:65536", "localhost:x"}},
      {"--video", {"v.xyz", "v", "missing/v.mp4"}},
  };
  std::vector<BadInputCase> table;
  for (const auto& [option, values] : options)
    for (const std::string& v : values)
      table.push_back({IntmanRun(option + " '" + v + "'"), "", {}, 2, 30.0});
  ExpectCleanRefusals("intman", table);
}

// Rule 2, the other commands of intman that this file covers: replay,
// scenario generate, mocap dump and policies (compare, optgap and render have
// their own tables in tests/compare and tests/render).
TEST(BadInput, NoOptionOfReplayScenarioOrMocapReachesAnInternalError) {
  const std::string problems = Slurp(SourceDir() / "tests/data/pinned_instances.jsonl");
  const std::map<std::string, std::string> p = {
      {"p.jsonl", problems.substr(0, problems.find('\n') + 1)}};
  const std::string replay = IntmanExe() + " replay ";
  const std::string generate = IntmanExe() + " scenario generate --out g ";
  const std::string dump = IntmanExe() + " mocap dump ";
  std::vector<BadInputCase> table;
  for (const std::string& args :
       {"missing.jsonl", "/", "p.jsonl --solver x", "p.jsonl --compare x", "p.jsonl --every 0",
        "p.jsonl --every -1", "p.jsonl --every x", "p.jsonl --every 1e30", "p.jsonl --csv c.csv"})
    table.push_back({replay + args, "", p});
  table.push_back({replay + "e.jsonl", "e.jsonl:1", {{"e.jsonl", "{}\n"}}});
  table.push_back({replay + "e.jsonl", "e.jsonl:1", {{"e.jsonl", "[1,2]\n"}}});
  for (const std::string& args : {"--scenario missing.toml",
                                  "--form x",
                                  "--rates nan",
                                  "--rates -1",
                                  "--rates 1e9",
                                  "--rates x",
                                  "--rates ''",
                                  "--rates 0.1,0.1",
                                  "--seeds -1",
                                  "--seeds x",
                                  "--seeds 5-1",
                                  "--seeds 1-99999999",
                                  "--seeds 1,1",
                                  "--set x",
                                  "--set a=b",
                                  "--set timing.duration_s=nan",
                                  "--set timing.duration_s=1e308",
                                  "--set timing.sim_step_s=1e-300",
                                  "--set robots.vmax_mps=inf",
                                  "--set traffic.mode=x",
                                  "--set seed=-1"})
    table.push_back({generate + args, ""});
  table.push_back({IntmanExe() + " scenario generate --out ''", ""});
  table.push_back({IntmanExe() + " scenario generate --out /", ""});
  for (const std::string& args :
       {"", "--pcap missing.pcap", "--session missing.jsonl.gz", "--pcap x --session y",
        "--server 127.0.0.1 --command-port 0", "--server 127.0.0.1 --command-port 70000",
        "--server 127.0.0.1 --data-port -2", "--server 127.0.0.1 --frames -1",
        "--server 127.0.0.1 --timeout nan", "--server 127.0.0.1 --timeout 0",
        "--server 127.0.0.1 --timeout -1", "--pcap p.jsonl --port 70000",
        "--pcap p.jsonl --natnet-version x"})
    table.push_back({dump + args, "", p});
  table.push_back({IntmanExe() + " policies x", ""});
  table.push_back({IntmanExe() + " nosuchcommand", "unknown command 'nosuchcommand'"});
  ExpectCleanRefusals("intman", table);
}

// Rule 3: everything is checked before anything is written.
TEST(BadInput, EverythingIsCheckedBeforeAnythingIsWritten) {
  ExpectCleanRefusals(
      "intman",
      {
          {IntmanRun("--video v.xyz"), "--video v.xyz: cannot tell a video container"},
          {IntmanRun("--video v.mp4"), "--video v.mp4: exists", {{"v.mp4", "a user's video"}}},
          {IntmanExe() + " replay p.jsonl --quiet --compare ipopt --csv c.csv",
           "p.jsonl:2: not JSON",
           {{"p.jsonl",
             Slurp(SourceDir() / "tests/data/pinned_instances.jsonl")
                     .substr(
                         0,
                         Slurp(SourceDir() / "tests/data/pinned_instances.jsonl").find('\n') + 1) +
                 "{not json\n"}},
           2,
           120.0},
      });
}

// Rule 4: no command replaces a user's file.
TEST(BadInput, NoCommandReplacesAUsersFile) {
  const std::string problems = Slurp(SourceDir() / "tests/data/pinned_instances.jsonl");
  const std::string one_problem = problems.substr(0, problems.find('\n') + 1);
  ExpectCleanRefusals(
      "intman",
      {
          {IntmanExe() + " replay p.jsonl --compare ipopt --csv c.csv",
           "--csv c.csv: exists",
           {{"p.jsonl", one_problem}, {"c.csv", "a user's table\n"}}},
          {IntmanExe() + " replay p.jsonl --compare ipopt --csv d/",
           "--csv d/",
           {{"p.jsonl", one_problem}, {"d/", ""}}},
          {IntmanRun("--video v.mp4"), "--video v.mp4: exists", {{"v.mp4", "a user's video"}}},
          {IntmanRun(""), "--out o", {{"o/notes.txt", "a user's notes"}}},
          {IntmanExe() + " scenario generate --rates 0.1 --out g",
           "g: is not empty and was not written by intman",
           {{"g/notes.txt", "a user's notes"}}},
      });
}

// Rule 4, the other half: --overwrite does replace the table it names.
TEST(BadInput, ReplayOverwritesItsTableWhenAsked) {
  const auto dir = testing::FreshTempDir("overwrite");
  const std::string problems = Slurp(SourceDir() / "tests/data/pinned_instances.jsonl");
  std::ofstream(dir / "p.jsonl") << problems.substr(0, problems.find('\n') + 1);
  std::ofstream(dir / "c.csv") << "a user's table\n";
  const auto r = testing::RunCommand("cd '" + dir.string() + "' && " + IntmanExe() +
                                     " replay p.jsonl --compare ipopt --csv c.csv --overwrite");
  EXPECT_NE(r.exit_code, 2) << r.output;
  EXPECT_EQ(Slurp(dir / "c.csv").rfind("index,kind,steps", 0), 0u) << Slurp(dir / "c.csv");
  for (const auto& e : std::filesystem::directory_iterator(dir))
    EXPECT_EQ(e.path().filename().string().find(".partial"), std::string::npos) << e.path();
}

// Rule 5: a peer that is not there ends the wait with a message naming it.
TEST(BadInput, ASumoThatIsNotThereEndsTheWaitWithAMessage) {
  ExpectCleanRefusals("intman", {{IntmanExe() + " run --quiet --traci localhost:1 --traci-wait "
                                                "1 --out o",
                                  "--traci localhost:1: no SUMO answered there within 1 s",
                                  {},
                                  2,
                                  10.0}});
}

// Rule 5: an interrupt while waiting for SUMO cleans up within a second.
TEST(BadInput, AnInterruptWhileWaitingForSumoCleansUpWithinASecond) {
  const auto dir = testing::FreshTempDir("interrupt");
  const auto r = testing::InterruptAfter(
      IntmanExe(), {"run", "--quiet", "--traci", "localhost:1", "--out", "o"}, dir, 2.0, SIGINT);
  EXPECT_LT(r.after_signal_s, 1.0);
  ASSERT_TRUE(r.exited) << "killed by signal " << r.status;
  EXPECT_EQ(r.status, 128 + SIGINT);
  EXPECT_TRUE(testing::Tree(dir).empty()) << "left behind: " << testing::Tree(dir).begin()->first;
}

// Rule 5: the commands that stage outputs (replay --csv, scenario generate,
// render) end within a second of SIGTERM and leave nothing behind.
TEST(BadInput, AnInterruptEndsEveryStagingCommandAndLeavesNothing) {
  const auto dir = testing::FreshTempDir("interrupt_commands");
  ASSERT_EQ(testing::RunCommand("cd '" + dir.string() + "' && " + IntmanExe() +
                                " run --quiet --backend kinematic --duration 300 --out r")
                .exit_code,
            0);
  // Enough work that each command is still busy when the signal comes (on
  // a quiet machine too): the problems 20 times over, a grid of 8000 points.
  {
    const std::string problems = Slurp(SourceDir() / "tests/data/pinned_instances.jsonl");
    std::ofstream p(dir / "p.jsonl");
    for (int i = 0; i < 20; ++i) p << problems;
  }
  const auto before = testing::Tree(dir);
  // The signal comes after `delay_s`. scenario generate writes about 1,000
  // scenario directories a second from 0.4 s on, and what it wrote goes with
  // it: after 2 s that was 200 MB to delete, which took 1.4 s on a loaded CI
  // machine; after 1 s it is still busy (8,000 points) with a quarter of it.
  struct Command {
    std::vector<std::string> args;
    double delay_s;
  };
  const std::vector<Command> commands = {
      {{"render", "r", "-o", "v.mp4", "--size", "1920x1080", "--quiet"}, 2.0},
      {{"scenario", "generate", "--quiet", "--rates", "0.1,0.2,0.05,0.15", "--seeds", "1-2000",
        "--out", "g"},
       1.0},
      {{"replay", "p.jsonl", "--compare", "ipopt", "--quiet", "--csv", "c.csv"}, 2.0},
  };
  for (const auto& [args, delay_s] : commands) {
    SCOPED_TRACE(args.front());
    const auto r = testing::InterruptAfter(IntmanExe(), args, dir, delay_s, SIGTERM);
    EXPECT_LT(r.after_signal_s, 1.0);
    ASSERT_TRUE(r.exited) << "killed by signal " << r.status;
    EXPECT_EQ(r.status, 128 + SIGTERM);
    EXPECT_TRUE(testing::Tree(dir) == before) << "it left something, or changed a file";
  }
}

// Rule 9: the smaller ones of intman run and its scenario files.
TEST(BadInput, TheSmallerOnes) {
  ExpectCleanRefusals(
      "intman",
      {
          {IntmanRun("--lane-rates 1=0.1,1=0.2"), "--lane-rates: lane 1 is given twice"},
          {RunScenario(), "traffic.lane_rates.42: lane 42 is not in the network",
           Scenario("[traffic]\nmode = \"homogeneous\"\nlane_rates = { 1 = 0.1, 42 = 0.2 }\n")},
          {RunScenario(), "robots.lane_vmax_mps.99: lane 99 is not in the network",
           Scenario("parameter_mode = \"homogeneous\"\n[robots]\nlane_vmax_mps = { 99 = 1.0 }\n")},
          {IntmanExe() + " replay p.jsonl --csv c.csv",
           "--csv: only with --compare",
           {{"p.jsonl", "{}\n"}}},
      });
}

}  // namespace
}  // namespace intman
