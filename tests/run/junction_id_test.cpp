// The junction id in a run (issue 30, item 4): the controllers are keyed by
// the network's junction, and every robot's route, record and report name it.
#include <gtest/gtest.h>

#include <map>
#include <set>
#include <string>

#include "run/prepared_run.hpp"
#include "run/run_loop.hpp"
#include "test_worlds.hpp"
#include "util/data_paths.hpp"

namespace intman {
namespace {

// The junction ids that the step rows' reports and records and the final
// records carry.
class JunctionIds final : public RunObserver {
 public:
  void OnStep(const StepSample& s) override {
    for (const StepRobot& r : *s.robots) {
      reported.insert(r.report->junction);
      recorded.insert(r.record->junction);
    }
  }
  void OnFinish(const std::map<int, RobotRecord>& robots, const RunResult&) override {
    for (const auto& [id, r] : robots) finished.insert(r.junction);
  }
  std::set<std::string> reported, recorded, finished;
};

ScenarioConfig Sim2(const std::string& policy) {
  ScenarioConfig sc = LoadScenario(ResolveScenarioPath("sim-2"));
  sc.policy = policy;
  sc.traffic.mode = TrafficMode::kHomogeneous;
  sc.traffic.rate_per_lane = 0.1;
  sc.seed = 3;
  sc.timing.duration_s = 30.0;
  sc.timing.warmup_s = 5.0;
  sc.Validate();
  return sc;
}

TEST(JunctionId, EveryRouteRecordAndReportNamesTheNetworksJunction) {
  NetworkCache networks;
  RunConfig c;
  c.world = "kinematic";
  PreparedRun run = PrepareRun(Sim2("ttr"), c, TestWorlds(), networks);
  const std::string junction = run.network->intersection().junction_id;
  ASSERT_FALSE(junction.empty());
  ASSERT_EQ(run.network->network.junctions.size(), 1u);
  ASSERT_FALSE(run.stream.empty());
  for (const TentativeRobot& r : run.stream) {
    ASSERT_EQ(r.route.size(), 1u);
    EXPECT_EQ(r.route.front(), (RouteLeg{junction, r.params.lane}));
  }
  JunctionIds ids;
  const RunResult result = Execute(run, {&ids});
  EXPECT_GT(result.robots_admitted, 0);
  EXPECT_EQ(ids.reported, std::set<std::string>{junction});
  EXPECT_EQ(ids.recorded, std::set<std::string>{junction});
  EXPECT_EQ(ids.finished, std::set<std::string>{junction});
}

TEST(JunctionId, ARobotForAJunctionTheRunDoesNotManageIsRefused) {
  NetworkCache networks;
  RunConfig c;
  c.world = "kinematic";
  PreparedRun run = PrepareRun(Sim2("fcfs"), c, TestWorlds(), networks);
  ASSERT_FALSE(run.stream.empty());
  run.stream.front().route.front().junction = "elsewhere";
  EXPECT_THROW(Execute(run, {}), std::invalid_argument);
}

}  // namespace
}  // namespace intman
