// `intman capacity` and the scenario's capacity bound (run/scenario_capacity.hpp,
// docs/design.md §11.4) on the warehouse at Sim-2's parameters: the headways
// are (6)'s at each lane's speed bound, the bounds are ordered as the LPs are
// nested, the JSON is the in-process bound, and bad input is one line.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "run/scenario_capacity.hpp"
#include "run_helpers.hpp"
#include "util/data_paths.hpp"

namespace intman {
namespace {

using testing::IntmanExe;
using testing::RunCommand;

TEST(CapacityCommand, Sim2BoundFromItsHeadwaysAndConflicts) {
  const ScenarioConfig sc = LoadScenario(ResolveScenarioPath("sim-2"));
  NetworkCache networks;
  const CapacityBound b = ScenarioCapacity(sc, networks);
  const Geometry& g = networks.Get(sc)->intersection().geometry;
  ASSERT_EQ(b.lanes.size(), 8u);
  double sum_of_rates = 0.0;
  for (const LaneCapacity& l : b.lanes) {
    const LaneGeometry& lane = g.lane(l.lane);
    const double v = sc.robots.lane_vmax_mps.at(l.lane);  // Sim-2: heterogeneous speeds
    EXPECT_NEAR(l.headway_s, (sc.robots.length_m + lane.rear_end_clearance_m) / v, 1e-12)
        << ::testing::Message() << "lane " << l.lane;
    EXPECT_LE(l.occupancy_s, l.headway_s);
    sum_of_rates += 1.0 / l.headway_s;
  }
  // Nested LPs: every lane at its headway >= cliques >= independent sets, and
  // equal flows are one of the flows the free LP allows.
  EXPECT_LT(b.capacity, sum_of_rates);
  EXPECT_GE(b.clique_capacity, b.capacity - 1e-9);
  EXPECT_GE(b.capacity, b.equal_flow_capacity - 1e-9);
  EXPECT_GE(b.equal_flow_clique_capacity, b.equal_flow_capacity - 1e-9);
  EXPECT_NEAR(b.capacity, b.lp_value, 1e-7);
  EXPECT_GT(b.equal_flow_capacity, 0.0);

  const auto r = RunCommand(IntmanExe() + " capacity --scenario sim-2 --json 2>&1");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto j = nlohmann::json::parse(r.output);
  EXPECT_DOUBLE_EQ(j.at("capacity").get<double>(), b.capacity);
  EXPECT_DOUBLE_EQ(j.at("equal_flow_capacity").get<double>(), b.equal_flow_capacity);
  EXPECT_EQ(j.at("lanes").size(), 8u);
  EXPECT_EQ(j.at("cliques").size(), b.cliques.size());
  EXPECT_FALSE(j.at("schedule").empty());
}

TEST(CapacityCommand, TextNamesTheBoundAndBadInputIsOneLine) {
  const auto text = RunCommand(IntmanExe() + " capacity --scenario sim-2 2>&1");
  ASSERT_EQ(text.exit_code, 0) << text.output;
  EXPECT_NE(text.output.find("capacity: "), std::string::npos) << text.output;
  EXPECT_NE(text.output.find("binding"), std::string::npos) << text.output;
  // Shorter robots: shorter headways (6), a larger bound.
  const auto slow = RunCommand(IntmanExe() + " capacity --scenario sim-1 --json 2>&1");
  const auto fast =
      RunCommand(IntmanExe() + " capacity --scenario sim-1 --set robots.length_m=0.5 --json 2>&1");
  ASSERT_EQ(fast.exit_code, 0) << fast.output;
  EXPECT_GT(nlohmann::json::parse(fast.output).at("capacity").get<double>(),
            nlohmann::json::parse(slow.output).at("capacity").get<double>());
  for (const char* args : {" --set foo", " --set robots.length_m=-1", " --scenario nope"}) {
    const auto bad = RunCommand(IntmanExe() + " capacity" + args + " 2>&1");
    EXPECT_EQ(bad.exit_code, 2) << args;
    EXPECT_EQ(bad.output.rfind("intman: error: ", 0), 0u) << bad.output;
    EXPECT_EQ(std::count(bad.output.begin(), bad.output.end(), '\n'), 1) << bad.output;
  }
}

// A scenario whose bound cannot be had (intman compare's tables then leave
// its columns empty) is said on stderr, not dropped silently.
TEST(CapacityCommand, AScenarioWithoutABoundIsSaid) {
  ::testing::internal::CaptureStderr();
  const auto bounds = ScenarioCapacities({"sim-2", "no-such-scenario.toml"});
  const std::string err = ::testing::internal::GetCapturedStderr();
  EXPECT_EQ(bounds.count("sim-2"), 1u);
  EXPECT_EQ(bounds.count("no-such-scenario.toml"), 0u);
  EXPECT_NE(err.find("intman: warning: scenario no-such-scenario.toml: no capacity bound"),
            std::string::npos)
      << err;
  EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << err;
}

}  // namespace
}  // namespace intman
