// The controller's online safety monitor: each kind of violation is counted
// once it happens, and not before (the tests verify runs with the independent
// checker too; this is the monitor behind summary.json's safety_violations).
#include "intman/safety_monitor.hpp"

#include <gtest/gtest.h>

#include "fixtures.hpp"

namespace intman {
namespace {

using testing::PaperGeometry;
using testing::PaperRobot;

MonitoredRobot At(int id, int lane, double x, double v, double u = 0.0) {
  return {PaperRobot(id, lane), {x, v}, u};
}

TEST(SafetyMonitor, CountsNothingWhileEveryConstraintHolds) {
  const Geometry g = PaperGeometry();
  SafetyMonitor m(g);
  // A follower 2 m behind its leader at the same speed, both before the stop
  // line, and a robot inside the intersection on lane 2.
  m.Check(1.0, {At(1, 1, -1.0, 1.0), At(2, 1, -3.0, 1.0), At(3, 2, 1.0, 1.5)});
  EXPECT_EQ(m.counts().total(), 0) << m.counts().first_violation;
}

TEST(SafetyMonitor, CountsAFootprintOverlapOnALane) {
  const Geometry g = PaperGeometry();
  SafetyMonitor m(g);
  m.Check(2.5, {At(1, 1, -1.0, 0.0), At(2, 1, -1.5, 0.0)});  // 0.5 m apart, L = 0.75 m
  EXPECT_EQ(m.counts().overlap, 1);
  EXPECT_EQ(m.counts().total(), 1);
  EXPECT_NE(m.counts().first_violation.find("robots 1/2 overlap"), std::string::npos)
      << m.counts().first_violation;
}

TEST(SafetyMonitor, CountsRearEndSafetyWhenTheFollowerCannotStopInTime) {
  const Geometry g = PaperGeometry();
  SafetyMonitor m(g);
  // 1 m gap (0.25 m beyond L), leader at rest, follower at 1.5 m/s: it needs
  // 1.5^2 / 4 = 0.5625 m to stop, so (6) fails, without an overlap.
  m.Check(3.0, {At(1, 1, -1.0, 0.0), At(2, 1, -2.0, 1.5)});
  EXPECT_EQ(m.counts().rear_end, 1);
  EXPECT_EQ(m.counts().overlap, 0);
  // 1.5 m gap: 0.75 m beyond L, more than the stopping distance.
  SafetyMonitor ok(g);
  ok.Check(3.0, {At(1, 1, -1.0, 0.0), At(2, 1, -2.5, 1.5)});
  EXPECT_EQ(ok.counts().total(), 0);
}

TEST(SafetyMonitor, CountsTwoConflictingLanesInsideTogether) {
  const Geometry g = PaperGeometry();
  ASSERT_TRUE(g.Conflict(1, 3));
  ASSERT_FALSE(g.Conflict(1, 2));
  SafetyMonitor m(g);
  m.Check(4.0, {At(1, 1, 1.0, 1.5), At(2, 3, 0.5, 1.5)});
  EXPECT_EQ(m.counts().intersection, 1);
  // Inside while 0 < x < w + L: a robot whose rear has left (x = 2.8 + 0.75)
  // no longer counts, nor one still at the stop line (x = 0).
  SafetyMonitor left(g);
  left.Check(4.0, {At(1, 1, 3.55, 1.5), At(2, 3, 0.5, 1.5), At(3, 6, 0.0, 0.0)});
  EXPECT_EQ(left.counts().total(), 0) << left.counts().first_violation;
  SafetyMonitor parallel(g);
  parallel.Check(4.0, {At(1, 1, 1.0, 1.5), At(2, 2, 1.0, 1.5)});
  EXPECT_EQ(parallel.counts().total(), 0);
}

TEST(SafetyMonitor, CountsBoundsOnSpeedAndAcceleration) {
  const Geometry g = PaperGeometry();
  SafetyMonitor m(g);
  m.Check(5.0, {At(1, 1, -5.0, 1.6)});        // v above 1.5 m/s
  m.Check(5.1, {At(1, 1, -5.0, -0.1)});       // v below 0
  m.Check(5.2, {At(1, 1, -5.0, 1.0, -2.5)});  // u below -2 m/s^2
  m.Check(5.3, {At(1, 1, -5.0, 1.0, 2.0)});   // at the bound: fine
  EXPECT_EQ(m.counts().bounds, 3);
  EXPECT_NE(m.counts().first_violation.find("t=5.0"), std::string::npos)
      << m.counts().first_violation;
}

}  // namespace
}  // namespace intman
