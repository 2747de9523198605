// The world registry (run/world_registry.hpp) and the built-in worlds of the
// composition root (app/builtin_worlds.hpp).
#include "run/world_registry.hpp"

#include <gtest/gtest.h>

#include <stdexcept>

#include "scenario/baseline_policies.hpp"
#include "test_worlds.hpp"
#include "util/input_error.hpp"

namespace intman {
namespace {

WorldEntry Entry(const std::string& name, const std::string& policy = "") {
  WorldEntry e;
  e.name = name;
  e.policy = policy;
  e.prepare = [](const RunConfig&, ScenarioConfig&) -> std::unique_ptr<World> { return nullptr; };
  return e;
}

TEST(WorldRegistry, TheBuiltInWorldsInTheirOrder) {
  const WorldRegistry& worlds = TestWorlds();
  EXPECT_EQ(worlds.Names(), (std::vector<std::string>{"sumo", "kinematic", "lab"}));
  EXPECT_EQ(worlds.BatchNames(), (std::vector<std::string>{"sumo", "kinematic"}));
  EXPECT_EQ(worlds.BatchProblem("lab"), "--backend lab: sumo or kinematic");
  EXPECT_FALSE(worlds.BatchProblem("kinematic"));
  ASSERT_TRUE(worlds.FindWorldDriven("sumo-native"));
  EXPECT_EQ(worlds.FindWorldDriven("sumo-native")->name, "sumo");
  EXPECT_EQ(&worlds.Select("sumo", "sumo-native"), worlds.FindWorldDriven("sumo-native"));
  EXPECT_EQ(&worlds.Select("sumo", "ttr"), worlds.Find("sumo"));
  // sumo and sumo-native declare the same options: the command line has each once.
  std::vector<std::string> options;
  for (const WorldOption& o : worlds.Options()) options.push_back(o.name);
  EXPECT_EQ(options, (std::vector<std::string>{"traci", "traci-wait", "gui", "lab-config",
                                               "replay-session"}));
}

TEST(WorldRegistry, AWorldDrivenPolicyIsOneTheScenarioFilesAccept) {
  // The scenario files name these policies, below the registry (baseline_policies.hpp).
  int driven = 0;
  for (const WorldEntry& e : TestWorlds().entries())
    if (e.world_driven()) {
      ++driven;
      EXPECT_FALSE(PolicyProblem(e.policy)) << e.policy;
    }
  EXPECT_EQ(driven, 1);
}

TEST(WorldRegistry, RefusesARepeatedOrIncompleteEntryAndNamesAnUnknownWorld) {
  WorldRegistry worlds;
  worlds.Add(Entry("a"));
  worlds.Add(Entry("a", "a-native"));
  EXPECT_THROW(worlds.Add(Entry("a")), std::invalid_argument);
  EXPECT_THROW(worlds.Add(Entry("")), std::invalid_argument);
  WorldEntry no_prepare = Entry("b");
  no_prepare.prepare = nullptr;
  EXPECT_THROW(worlds.Add(no_prepare), std::invalid_argument);
  try {
    worlds.Select("b", "ttr");
    FAIL() << "expected an error";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), "--backend: unknown backend 'b' (known: a)");
  }
  worlds.Add(Entry("c"));
  try {
    worlds.Select("c", "a-native");
    FAIL() << "expected an error";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), "--policy a-native: only with --backend a");
  }
}

}  // namespace
}  // namespace intman
