// The lab circuit (network/lab_circuit.hpp) on the lab network: every leg
// runs from its lane's RoI entry through the RoI and round the ring to the
// next lane's RoI entry, continuously, and the ring is a square spur_m
// outside the lane ends.
#include "network/lab_circuit.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "run_helpers.hpp"

namespace intman {
namespace {

SumoIntersection Lab() {
  return LoadSumoIntersection((testing::BinaryDir() / "sumo_net" / "lab.net.xml").string());
}

double Distance(const PlanePose& a, const PlanePose& b) {
  return std::hypot(a.x_m - b.x_m, a.y_m - b.y_m);
}

TEST(LabCircuit, EveryLegJoinsTheNextLanesEntryAlongTheRing) {
  const SumoIntersection net = Lab();
  const LabCircuit c(net, 0.55);
  EXPECT_NEAR(c.ring_half_size_m(), 1.065 + 0.55, 1e-6);
  ASSERT_EQ(c.lanes().size(), 4u);
  for (int l : c.lanes())
    for (int m : c.lanes()) {
      const LanePathShape& leg = c.Leg(l, m);
      EXPECT_NEAR(leg.x_min(), c.RoiStart(l), 1e-12);
      EXPECT_NEAR(c.RoiStart(l), -0.8, 1e-6);
      EXPECT_NEAR(c.RoiEnd(l), 0.53 + 0.8, 1e-6);
      EXPECT_GT(c.LegEnd(l, m), c.RoiEnd(l));
      // The leg ends where the next lane's leg starts.
      const Point2 end = leg.At(c.LegEnd(l, m)).p;
      const Point2 next = c.Leg(m, m).At(c.RoiStart(m)).p;
      EXPECT_NEAR(std::hypot(end.x - next.x, end.y - next.y), 0.0, 1e-9) << l << " -> " << m;
      // No jumps: consecutive fronts 1 cm apart along the leg are 1 cm apart
      // or less in the plane (less round the ring's corners).
      for (double x = leg.x_min(); x + 0.01 <= leg.x_max(); x += 0.01) {
        const double d = Distance(leg.PoseAt(x, 0.0), leg.PoseAt(x + 0.01, 0.0));
        ASSERT_LE(d, 0.01 + 1e-9) << l << " -> " << m << " at " << x;
      }
      // Outside the RoI the leg stays on the spurs and the ring: never
      // nearer the junction than the lane ends.
      for (double x = c.RoiEnd(l); x <= c.LegEnd(l, m); x += 0.05) {
        const Point2 p = leg.At(x).p;
        EXPECT_GE(std::max(std::abs(p.x), std::abs(p.y)), 1.065 - 1e-6) << l << " -> " << m;
      }
    }
  // Right-hand traffic, counter-clockwise: out of lane 1 (north to south) the
  // first branch is lane 3's entry beside it, two spurs and 0.1 m of ring on.
  EXPECT_NEAR(c.LegEnd(1, 3) - c.RoiEnd(1), 2 * 0.55 + 0.1, 1e-6);
  // Then, counter-clockwise, the entries of lanes 2 (east), 1 (north, its
  // own) and 4 (west), a side of the ring apart each (the order the 3pi+
  // sketch's branch table has).
  const double side = 2 * c.ring_half_size_m();
  EXPECT_NEAR(c.LegEnd(1, 2) - c.LegEnd(1, 3), side, 1e-6);
  EXPECT_NEAR(c.LegEnd(1, 1) - c.LegEnd(1, 2), side, 1e-6);
  EXPECT_NEAR(c.LegEnd(1, 4) - c.LegEnd(1, 1), side, 1e-6);
}

TEST(LabCircuit, APlaceBeforeAnEntryIsOnTheRingOrRefused) {
  const LabCircuit c(Lab(), 0.55);
  const auto place = c.BeforeEntry(2, 1.0);
  EXPECT_NEAR(c.LegEnd(place.lane, 2) - place.x, 1.0, 1e-12);
  EXPECT_GT(place.x, c.RoiEnd(place.lane));
  EXPECT_THROW(c.BeforeEntry(2, 50.0), std::invalid_argument);
  EXPECT_THROW(c.BeforeEntry(7, 1.0), std::invalid_argument);
  EXPECT_THROW(LabCircuit(Lab(), 0.0), std::invalid_argument);
}

TEST(LabCircuit, TheProjectionNearALastPositionTellsALegsEndFromItsStart) {
  // A leg from a lane back to its own entry ends where it began: a robot
  // just before the entry must not be taken for one just past the start.
  const LabCircuit c(Lab(), 0.55);
  const LanePathShape& leg = c.Leg(1, 1);
  const double x = c.LegEnd(1, 1) - 0.002;
  const Point2 p = leg.At(x).p;
  const auto near_end = leg.Project(p, x - 0.1, x + 0.1);
  EXPECT_NEAR(near_end.x, x, 1e-9);
  EXPECT_LT(near_end.distance_m, 1e-9);
  const auto anywhere = leg.Project(leg.At(c.RoiStart(1) + 0.001).p);
  EXPECT_NEAR(anywhere.x, c.RoiStart(1) + 0.001, 1e-9);
}

}  // namespace
}  // namespace intman
