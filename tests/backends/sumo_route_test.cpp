// A robot whose route crosses several junctions drives, in SUMO, the route of
// its legs' edges (issue 30, item 4): on the two-junction chain, through A
// and on through B, and SUMO's own record of its route is the three edges.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <pugixml.hpp>
#include <string>
#include <vector>

#include "chain_network.hpp"
#include "network/network.hpp"
#include "run_helpers.hpp"
#include "sumo/sumo_backend.hpp"

namespace intman {
namespace {

TEST(SumoRoute, ARobotOfTwoLegsDrivesThroughBothJunctionsOnItsThreeEdges) {
  const std::string net_file = testing::TwoJunctionChain().string();
  const Network network = LoadNetwork(net_file, {.several_junctions = true});
  ASSERT_EQ(network.junctions.size(), 2u);
  const SumoIntersection& a = network.junctions[0];
  const SumoIntersection& b = network.junctions[1];
  const auto dir = testing::FreshTempDir("sumo_route_of_legs");
  SumoBackendOptions o;
  o.net_file = net_file;
  o.step_s = 0.1;
  o.extra_args = {"--vehroute-output", (dir / "routes.xml").string()};
  auto world = MakeSumoBackend(network, o);

  // West to east: A's lane 2 (wa_0 -> ab_0), then B's lane 2 (ab_0 -> be_0).
  const std::vector<RouteLeg> route{{"A", 2}, {"B", 2}};
  const double d = a.geometry.lane(2).approach_length_m;
  const double v = 1.0;
  const RobotParams p{1, 2, 0.5, 1.5, -2.0, 2.0, 1.0};
  const Trajectory plan = Trajectory::ConstantSpeed(0.0, {-d, v});
  const std::map<int, const Trajectory*> plans{{1, &plan}};
  const RunClock clock(world->clock());
  world->Start(clock);
  EXPECT_EQ(world->Admit(p, {-d, v}, route).junction, "A");
  double max_x = -d, closest_to_b = 1e9;
  int n = 0;
  for (bool seen = true; seen && n < 2000; ++n) {
    const WorldSample s = world->Step(plans, 0.1 * (n + 1));
    seen = false;
    for (const RobotReport& r : s.robots) {
      if (r.id != 1) continue;
      seen = true;
      EXPECT_EQ(r.junction, "A");  // the junction of its first leg
      max_x = std::max(max_x, r.state.x);
      ASSERT_TRUE(r.pose.has_value());
      closest_to_b =
          std::min(closest_to_b, std::hypot(r.pose->x_m - b.centre.x, r.pose->y_m - b.centre.y));
    }
  }
  world->Shutdown();
  EXPECT_LT(n, 2000) << "the robot never left";
  // Past the end of A's RoI, on through B to the 15 m of be: its front
  // passed within a lane's half width of B's position.
  const LaneGeometry& lane_a = a.geometry.lane(2);
  EXPECT_GT(max_x, lane_a.intersection_length_m + lane_a.exit_length_m + 10.0);
  EXPECT_LT(closest_to_b, 1.0);
  pugi::xml_document doc;
  ASSERT_TRUE(doc.load_file((dir / "routes.xml").c_str()));
  const pugi::xml_node vehicle = doc.child("routes").find_child_by_attribute("vehicle", "id", "r1");
  ASSERT_TRUE(vehicle);
  EXPECT_STREQ(vehicle.child("route").attribute("edges").value(), "wa ab be");
}

}  // namespace
}  // namespace intman
