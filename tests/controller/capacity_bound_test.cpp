// The capacity bound (capacity_bound.hpp, docs/design.md §11.4) on geometries
// whose answer is computed by hand: the clique LP, its certificate, the
// maximal cliques and the bound for equal flows.
#include "intman/capacity_bound.hpp"

#include <gtest/gtest.h>

#include <stdexcept>

namespace intman {
namespace {

// A lane of intersection length w, clearance c and the given conflicts.
LaneGeometry Lane(int id, std::vector<int> conflicts, double w = 2.0, double c = 0.0) {
  LaneGeometry l;
  l.id = id;
  l.approach_length_m = 7.0;
  l.intersection_length_m = w;
  l.exit_length_m = 7.0;
  l.width_m = 0.7;
  l.rear_end_clearance_m = c;
  l.conflicts = std::move(conflicts);
  return l;
}

// Robots of length 1 m on every lane, at the speeds given per lane.
std::vector<LaneRobots> Robots(const std::vector<double>& vmax) {
  std::vector<LaneRobots> out;
  for (size_t q = 0; q < vmax.size(); ++q) out.push_back({static_cast<int>(q) + 1, 1.0, vmax[q]});
  return out;
}

// The certificates reach the LPs' primal values: the bound is the LP's optimum.
void ExpectOptimal(const CapacityBound& b, double expected, double clique_expected) {
  EXPECT_NEAR(b.capacity, expected, 1e-7);
  EXPECT_NEAR(b.lp_value, expected, 1e-7);
  EXPECT_GE(b.capacity, b.lp_value - 1e-9);
  EXPECT_NEAR(b.clique_capacity, clique_expected, 1e-7);
  for (const LaneSet& c : b.cliques) EXPECT_LE(c.load, 1.0 + 1e-7);
  double share = 0.0;
  for (const LaneSet& s : b.schedule) share += s.weight;
  EXPECT_LE(share, 1.0 + 1e-7);
}

TEST(CapacityBound, TwoConflictingLanesShareTheZone) {
  // h = (L + c)/v: 0.5 s on lane 1 (2 m/s), 1 s on lane 2; w = 2 m > c, so τ = h.
  // 0.5 λ1 + λ2 <= 1, λ1 <= 2, λ2 <= 1: all to lane 1, 2 robots/s.
  const Geometry g({Lane(1, {2}), Lane(2, {1})});
  const CapacityBound b = ComputeCapacityBound(g, Robots({2.0, 1.0}));
  ASSERT_EQ(b.lanes.size(), 2u);
  EXPECT_DOUBLE_EQ(b.lanes[0].headway_s, 0.5);
  EXPECT_DOUBLE_EQ(b.lanes[1].headway_s, 1.0);
  EXPECT_DOUBLE_EQ(b.lanes[1].occupancy_s, 1.0);
  ExpectOptimal(b, 2.0, 2.0);
  EXPECT_NEAR(b.lanes[0].flow, 2.0, 1e-7);
  ASSERT_EQ(b.schedule.size(), 1u);  // lane 1 occupied all the time
  EXPECT_EQ(b.schedule[0].lanes, (std::vector<int>{1}));
  ASSERT_EQ(b.cliques.size(), 1u);
  EXPECT_EQ(b.cliques[0].lanes, (std::vector<int>{1, 2}));
  EXPECT_GT(b.cliques[0].weight, 0.0);
  // Equal flows: λ (0.5 + 1) <= 1, two lanes of 2/3 robots/s.
  EXPECT_NEAR(b.equal_flow_capacity, 4.0 / 3.0, 1e-7);
  EXPECT_NEAR(b.equal_flow_clique_capacity, 4.0 / 3.0, 1e-7);
}

TEST(CapacityBound, FourLaneCrossGoesToTheFasterRoad) {
  // Straight lanes only: 1, 3 north-south, 2, 4 east-west; each crosses the
  // other road's two. h = 1 s north-south, 0.5 s east-west.
  // λ_ns + 0.5 λ_ew <= 1 on each of the four cliques: λ_ew = 2, λ_ns = 0, 4 robots/s.
  const Geometry g({Lane(1, {2, 4}), Lane(2, {1, 3}), Lane(3, {2, 4}), Lane(4, {1, 3})});
  EXPECT_EQ(MaximalIndependentLaneSets(g), (std::vector<std::vector<int>>{{1, 3}, {2, 4}}));
  const CapacityBound b = ComputeCapacityBound(g, Robots({1.0, 2.0, 1.0, 2.0}));
  ExpectOptimal(b, 4.0, 4.0);
  EXPECT_EQ(b.cliques.size(), 4u);
  EXPECT_NEAR(b.lanes[1].flow + b.lanes[3].flow, 4.0, 1e-7);
  // Equal flows: the roads take turns, λ (1 + 0.5) <= 1: 4 lanes of 2/3.
  EXPECT_NEAR(b.equal_flow_capacity, 8.0 / 3.0, 1e-7);
  EXPECT_NEAR(b.equal_flow_clique_capacity, 8.0 / 3.0, 1e-7);
}

TEST(CapacityBound, WithoutConflictsEachLaneRunsAtItsHeadway) {
  // Σ 1/h_q = 1 + 2 + 4 robots/s; each lane its own clique, all one independent set.
  const Geometry g({Lane(1, {}), Lane(2, {}), Lane(3, {})});
  const CapacityBound b = ComputeCapacityBound(g, Robots({1.0, 2.0, 4.0}));
  ExpectOptimal(b, 7.0, 7.0);
  EXPECT_EQ(b.cliques.size(), 3u);
  EXPECT_EQ(MaximalIndependentLaneSets(g), (std::vector<std::vector<int>>{{1, 2, 3}}));
  for (const LaneSet& c : b.cliques) EXPECT_NEAR(c.weight, 0.0, 1e-9) << c.lanes[0];
  EXPECT_NEAR(b.equal_flow_capacity, 3.0, 1e-7);  // the slowest lane: 1 robot/s each
}

TEST(CapacityBound, FiveCycleIsBoundByItsIndependentSetsNotItsEdges) {
  // Conflicts 1-2-3-4-5-1, every h = τ = 1 s: the clique rows λ_i + λ_{i+1}
  // <= 1 allow 5/2 (all 1/2), but at most two lanes are ever occupied at once
  // (the largest independent sets), so Σ λ_q τ_q <= 2.
  std::vector<LaneGeometry> lanes;
  for (int q = 1; q <= 5; ++q) lanes.push_back(Lane(q, {q % 5 + 1, (q + 3) % 5 + 1}));
  const Geometry g(lanes);
  EXPECT_EQ(MaximalIndependentLaneSets(g).size(), 5u);
  const CapacityBound b = ComputeCapacityBound(g, Robots({1, 1, 1, 1, 1}));
  ExpectOptimal(b, 2.0, 2.5);
  EXPECT_EQ(b.cliques.size(), 5u);
  for (const LaneSet& c : b.cliques) EXPECT_EQ(c.lanes.size(), 2u);
  EXPECT_NEAR(b.equal_flow_capacity, 2.0, 1e-7);
  EXPECT_NEAR(b.equal_flow_clique_capacity, 2.5, 1e-7);
}

TEST(CapacityBound, AShortZoneOccupiesLessThanTheHeadway) {
  // w = 0.1 m < c = 0.5 m: h = 1.5 s, but a robot is inside only (w + L)/v = 1.1 s.
  const Geometry g({Lane(1, {2}, 0.1, 0.5), Lane(2, {1}, 0.1, 0.5)});
  const CapacityBound b = ComputeCapacityBound(g, Robots({1.0, 1.0}));
  EXPECT_DOUBLE_EQ(b.lanes[0].headway_s, 1.5);
  EXPECT_DOUBLE_EQ(b.lanes[0].occupancy_s, 1.1);
  ExpectOptimal(b, 1.0 / 1.1, 1.0 / 1.1);
}

TEST(CapacityBound, MaximalSetsOfATriangleWithATail) {
  // 1, 2, 3 pairwise, 3-4, and 5 alone.
  const Geometry g(
      {Lane(1, {2, 3}), Lane(2, {1, 3}), Lane(3, {1, 2, 4}), Lane(4, {3}), Lane(5, {})});
  EXPECT_EQ(MaximalConflictCliques(g), (std::vector<std::vector<int>>{{1, 2, 3}, {3, 4}, {5}}));
  EXPECT_EQ(MaximalIndependentLaneSets(g),
            (std::vector<std::vector<int>>{{1, 4, 5}, {2, 4, 5}, {3, 5}}));
  // h = 1 s everywhere: λ1 + λ2 + λ3 <= 1, λ3 + λ4 <= 1, λ5 <= 1: 3 robots/s.
  const CapacityBound b = ComputeCapacityBound(g, Robots({1, 1, 1, 1, 1}));
  ExpectOptimal(b, 3.0, 3.0);
  EXPECT_NEAR(b.equal_flow_capacity, 5.0 / 3.0, 1e-7);  // 1, 2, 3 take turns
}

TEST(CapacityBound, RefusesMissingOrNonPositiveRobots) {
  const Geometry g({Lane(1, {2}), Lane(2, {1})});
  EXPECT_THROW(ComputeCapacityBound(g, Robots({1.0})), std::invalid_argument);
  EXPECT_THROW(ComputeCapacityBound(g, Robots({1.0, 0.0})), std::invalid_argument);
}

}  // namespace
}  // namespace intman
