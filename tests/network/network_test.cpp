// The network of junctions (network/network.hpp): on the warehouse it is the
// one intersection LoadSumoIntersection builds; several junctions are refused
// with the one-junction loader's message unless asked for, and then each is
// built as its own intersection, with routes of legs chained lane to lane.
#include "network/network.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <regex>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "chain_network.hpp"
#include "network/footprint_clearance.hpp"
#include "run_helpers.hpp"
#include "util/input_error.hpp"

namespace intman {
namespace {

namespace fs = std::filesystem;
using intman::testing::FreshTempDir;
using intman::testing::TwoJunctionChain;
using intman::testing::WarehouseNetwork;

std::string ErrorOf(const fs::path& net, const NetworkOptions& options = {}) {
  try {
    LoadNetwork(net.string(), options);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(Network, WarehouseIsTheOneIntersectionOfTheOneJunctionLoader) {
  const Network n = LoadNetwork(WarehouseNetwork().string());
  const SumoIntersection one = LoadSumoIntersection(WarehouseNetwork().string());
  EXPECT_EQ(n.net_file, WarehouseNetwork().string());
  ASSERT_EQ(n.junctions.size(), 1u);
  const SumoIntersection& j = n.junctions.front();
  EXPECT_EQ(j.junction_id, one.junction_id);
  ASSERT_EQ(j.paths.size(), one.paths.size());
  for (size_t k = 0; k < j.paths.size(); ++k) {
    EXPECT_EQ(j.paths[k].incoming_lane, one.paths[k].incoming_lane);
    EXPECT_EQ(j.paths[k].internal_lanes, one.paths[k].internal_lanes);
    EXPECT_EQ(j.paths[k].outgoing_lane, one.paths[k].outgoing_lane);
    ASSERT_EQ(j.paths[k].shape.size(), one.paths[k].shape.size());
    for (size_t i = 0; i < j.paths[k].shape.size(); ++i) {
      EXPECT_EQ(j.paths[k].shape[i].x, one.paths[k].shape[i].x);
      EXPECT_EQ(j.paths[k].shape[i].y, one.paths[k].shape[i].y);
    }
    EXPECT_EQ(j.geometry.lane(j.paths[k].id).conflicts,
              one.geometry.lane(one.paths[k].id).conflicts);
  }
  EXPECT_EQ(n.Find("c"), &j);
  EXPECT_EQ(n.Find("n"), nullptr);  // a dead end is no managed junction
  EXPECT_EQ(n.Entered("n_in"), &j);
  EXPECT_EQ(n.Entered("s_out"), nullptr);
  EXPECT_EQ(n.PathOf({"c", 1}).incoming_lane, "n_in_0");
  EXPECT_THROW(n.PathOf({"c", 9}), std::out_of_range);
  EXPECT_THROW(n.PathOf({"x", 1}), std::out_of_range);
  EXPECT_EQ(RouteEdges(n, {{"c", 1}}), (std::vector<std::string>{"n_in", "s_out"}));
}

// The padding the run gives its intersection (run/prepared_run.cpp), junction
// by junction.
TEST(Network, ApplyRobotFootprintPadsEachJunctionAsTheRunPadsItsOne) {
  const double length = 0.75, width = 0.69, b = 0.04;
  SumoIntersection one = LoadSumoIntersection(WarehouseNetwork().string());
  FootprintClearances clearances = ComputeFootprintClearances(one, length, width);
  for (LaneClearance& c : clearances.lanes) {
    c.entry_padding_m += b;
    c.exit_padding_m += b;
    c.rear_end_clearance_m += 2 * b;
  }
  ApplyFootprintClearances(one, clearances);
  Network n = LoadNetwork(WarehouseNetwork().string());
  ApplyRobotFootprint(n, length, width, b);
  const Geometry& g = n.junctions.front().geometry;
  bool padded = false;
  for (const LaneGeometry& lane : one.geometry.lanes()) {
    const LaneGeometry& other = g.lane(lane.id);
    EXPECT_EQ(other.approach_length_m, lane.approach_length_m) << lane.id;
    EXPECT_EQ(other.intersection_length_m, lane.intersection_length_m) << lane.id;
    EXPECT_EQ(other.exit_length_m, lane.exit_length_m) << lane.id;
    EXPECT_EQ(other.zone_entry_offset_m, lane.zone_entry_offset_m) << lane.id;
    EXPECT_EQ(other.rear_end_clearance_m, lane.rear_end_clearance_m) << lane.id;
    padded = padded || lane.zone_entry_offset_m > 0;
  }
  EXPECT_TRUE(padded);
  // Both junctions of a chain get theirs.
  Network chain = LoadNetwork(TwoJunctionChain().string(), {.several_junctions = true});
  ApplyRobotFootprint(chain, length, width, b);
  for (const SumoIntersection& j : chain.junctions)
    for (const LaneGeometry& lane : j.geometry.lanes())
      EXPECT_GE(lane.rear_end_clearance_m, 2 * b) << j.junction_id << " lane " << lane.id;
  EXPECT_THROW(ApplyRobotFootprint(chain, -1.0, width, b), std::invalid_argument);
}

TEST(Network, SeveralJunctionsAreRefusedWithTheOneJunctionLoadersMessage) {
  const fs::path net = TwoJunctionChain();
  const std::string message = ErrorOf(net);
  EXPECT_EQ(message, net.string() +
                         ": several junctions that incoming lanes cross ('A', 'B'); expected "
                         "exactly one");
  try {
    LoadSumoIntersection(net.string());
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(e.what(), message);
  }
}

TEST(Network, EachManagedJunctionIsItsOwnIntersection) {
  const Network n = LoadNetwork(TwoJunctionChain().string(), {.several_junctions = true});
  ASSERT_EQ(n.junctions.size(), 2u);
  const SumoIntersection& a = n.junctions[0];
  const SumoIntersection& b = n.junctions[1];
  EXPECT_EQ(a.junction_id, "A");
  EXPECT_EQ(b.junction_id, "B");
  EXPECT_DOUBLE_EQ(b.centre.x, 30.0);
  // Lane ids per junction, clockwise from north: the crossing road, then the
  // west-east one; the link A -> B is A's exit and B's approach.
  ASSERT_EQ(a.geometry.num_lanes(), 2);
  ASSERT_EQ(b.geometry.num_lanes(), 2);
  EXPECT_EQ(a.paths[0].incoming_lane, "na_0");
  EXPECT_EQ(a.paths[1].incoming_lane, "wa_0");
  EXPECT_EQ(a.paths[1].outgoing_lane, "ab_0");
  EXPECT_EQ(b.paths[1].incoming_lane, "ab_0");
  EXPECT_EQ(b.paths[1].outgoing_lane, "be_0");
  EXPECT_EQ(a.geometry.lane(1).conflicts, std::vector<int>{2});
  EXPECT_EQ(b.geometry.lane(2).conflicts, std::vector<int>{1});
  EXPECT_EQ(n.Entered("ab"), &b);
  EXPECT_EQ(n.Entered("wa"), &a);
  EXPECT_EQ(n.Entered("be"), nullptr);
}

TEST(Network, RouteEdgesChainTheLegsLaneToLane) {
  const Network n = LoadNetwork(TwoJunctionChain().string(), {.several_junctions = true});
  EXPECT_EQ(RouteEdges(n, {{"A", 2}, {"B", 2}}), (std::vector<std::string>{"wa", "ab", "be"}));
  EXPECT_EQ(RouteEdges(n, {{"B", 1}}), (std::vector<std::string>{"nb", "bs"}));
  EXPECT_THROW(RouteEdges(n, {}), std::invalid_argument);
  // A's lane 1 ends on as_0, which B's lane 2 does not start on.
  EXPECT_THROW(RouteEdges(n, {{"A", 1}, {"B", 2}}), std::invalid_argument);
  EXPECT_THROW(RouteEdges(n, {{"A", 2}, {"C", 1}}), std::out_of_range);
}

TEST(Network, EdgeOfSumoLane) {
  EXPECT_EQ(EdgeOfSumoLane("n_in_0"), "n_in");
  EXPECT_EQ(EdgeOfSumoLane("e_12"), "e");
  EXPECT_EQ(EdgeOfSumoLane("plain"), "plain");
  EXPECT_EQ(EdgeOfSumoLane("edge_x"), "edge_x");
  EXPECT_EQ(EdgeOfSumoLane("edge_"), "edge_");
}

// A junction's own problems are named as the one-junction loader names
// them, for the junction where they are.
TEST(Network, AJunctionsProblemIsNamedAsBefore) {
  const fs::path chain = TwoJunctionChain();
  std::ifstream in(chain);
  std::stringstream text;
  text << in.rdbuf();
  const std::string broken =
      std::regex_replace(text.str(), std::regex("<connection from=\"nb\" [^>]*/>"), "");
  const fs::path net = FreshTempDir("network_broken") / "broken.net.xml";
  std::ofstream(net) << broken;
  EXPECT_EQ(ErrorOf(net, {.several_junctions = true}),
            net.string() + ": incoming lane 'nb_0' has no connection through junction 'B'");
}

}  // namespace
}  // namespace intman
