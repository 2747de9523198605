// The kinematic world on a network (kinematic/kinematic_backend.hpp;
// docs/design.md §18.2), on the shipped 3 x 3 grid with its links
// (run/network_links.hpp): a robot that crosses three junctions at constant
// speed is reported on each leg in turn, in that junction's coordinate (its
// position along the route less the offsets of the links behind it), from
// the first step its front is past the split, and leaves the world at the end
// of its last leg's exit; a route whose legs are not linked, and a link to a
// lane path the network lacks, are refused.
#include <gtest/gtest.h>

#include <map>
#include <string>
#include <vector>

#include "kinematic/kinematic_backend.hpp"
#include "run/network_links.hpp"
#include "run/prepared_run.hpp"
#include "scenario/scenario.hpp"
#include "util/data_paths.hpp"

namespace intman {
namespace {

struct GridWorld {
  GridWorld() {
    ScenarioConfig sc = LoadScenario(ResolveScenarioPath("default"));
    sc.network = "@grid3x3";
    network = PrepareNetwork(sc, ResolveNetworkPath(sc.network), true).network;
    for (const ChainedLink& l : ChainedLinks(network, sc.robots.length_m)) {
      links.push_back(
          {{l.from_junction, l.from_path}, {l.to_junction, l.to_path}, l.offset_m, l.split_m});
      by_from[{l.from_junction, l.from_path}] = links.back();
    }
  }
  // A route of three legs: a link, and the link out of its end.
  std::vector<RouteLeg> ThreeLegs() const {
    for (const LegLink& first : links) {
      const auto second = by_from.find({first.to.junction, first.to.lane});
      if (second != by_from.end()) return {first.from, first.to, second->second.to};
    }
    return {};
  }
  Network network;
  std::vector<LegLink> links;
  std::map<std::pair<std::string, int>, LegLink> by_from;
};

TEST(KinematicNetwork, ARobotIsReportedOnEachLegInTurnAndLeavesAtTheEnd) {
  const GridWorld grid;
  const double dt = 0.1, v = 1.2;
  auto world = MakeKinematicNetworkBackend(grid.network, grid.links, dt);
  const RunClock clock(ClockKind::kSimulated);
  world->Start(clock);
  const std::vector<RouteLeg> route = grid.ThreeLegs();
  ASSERT_EQ(route.size(), 3u);
  const LaneGeometry& first = grid.network.Find(route[0].junction)->geometry.lane(route[0].lane);
  const LaneGeometry& last = grid.network.Find(route[2].junction)->geometry.lane(route[2].lane);
  RobotParams params;
  params.id = 7;
  params.lane = route[0].lane;
  const RobotReport admitted = world->Admit(params, {0.0, v}, route);
  EXPECT_EQ(admitted.junction, route[0].junction);
  EXPECT_DOUBLE_EQ(admitted.state.x, -first.approach_length_m);
  const Trajectory plan = Trajectory::ConstantSpeed(0.0, {admitted.state.x, v});
  const PlanTable plans(std::map<int, const Trajectory*>{{7, &plan}});
  const LegLink& a = grid.by_from.at({route[0].junction, route[0].lane});
  const LegLink& b = grid.by_from.at({route[1].junction, route[1].lane});
  int legs_seen = 1;
  std::string junction = route[0].junction;
  for (int n = 1; n < 100000; ++n) {
    const WorldSample s = world->Step(plans, n * dt);
    // Along the route from the first leg's coordinate, and where that puts it.
    const double along = -first.approach_length_m + v * n * dt;
    int leg = 0;
    double x = along;
    if (x >= a.split_m) {
      x -= a.offset_m;
      leg = 1;
      if (x >= b.split_m) {
        x -= b.offset_m;
        leg = 2;
      }
    }
    if (leg == 2 && x >= last.intersection_length_m + last.exit_length_m) {
      EXPECT_TRUE(s.robots.empty()) << "still in the world at x = " << x;
      break;
    }
    ASSERT_EQ(s.robots.size(), 1u) << "left early at t = " << n * dt;
    const RobotReport& r = s.robots.front();
    EXPECT_EQ(r.junction, route[leg].junction) << "t = " << n * dt;
    EXPECT_EQ(r.lane, route[leg].lane);
    EXPECT_NEAR(r.state.x, x, 1e-9);
    EXPECT_DOUBLE_EQ(r.state.v, v);
    if (r.junction != junction) {
      ++legs_seen;
      junction = r.junction;
    }
  }
  EXPECT_EQ(legs_seen, 3);
}

TEST(KinematicNetwork, UnlinkedRoutesAndUnknownLanePathsAreRefused) {
  const GridWorld grid;
  auto world = MakeKinematicNetworkBackend(grid.network, grid.links, 0.1);
  const std::vector<RouteLeg> route = grid.ThreeLegs();
  RobotParams params;
  params.lane = route[0].lane;
  EXPECT_THROW(world->Admit(params, {0.0, 1.0}, {route[0], route[2]}), std::invalid_argument);
  EXPECT_THROW(world->Admit(params, {0.0, 1.0}, {}), std::invalid_argument);
  std::vector<LegLink> bad = grid.links;
  bad.front().to.lane = 99;
  EXPECT_THROW(MakeKinematicNetworkBackend(grid.network, bad, 0.1), std::invalid_argument);
  bad = grid.links;
  bad.push_back(grid.links.front());
  EXPECT_THROW(MakeKinematicNetworkBackend(grid.network, bad, 0.1), std::invalid_argument);
}

}  // namespace
}  // namespace intman
