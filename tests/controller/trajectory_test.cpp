// Trajectory (docs/design.md §4.1): exact double-integrator forward simulation (2), state
// inside steps and past the end, exact crossing times, plan node times.
#include "intman/trajectory.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <vector>

namespace intman {
namespace {

TEST(TrajectoryTest, FromControlsFollowsTheDynamics) {
  // Steps of different lengths (the first one shorter, as off-grid starts give).
  const std::vector<double> t{0.25, 1.0, 2.0, 3.0};
  const std::vector<double> u{2.0, -1.0, 0.5};
  const Trajectory tr = Trajectory::FromControls(t, {-5.0, 0.5}, u);
  ASSERT_EQ(tr.num_steps(), 3);
  double x = -5.0, v = 0.5;
  for (size_t k = 0; k < u.size(); ++k) {
    EXPECT_DOUBLE_EQ(tr.x()[k], x);
    EXPECT_DOUBLE_EQ(tr.v()[k], v);
    const double h = t[k + 1] - t[k];
    x += h * v + h * h * u[k] / 2;  // (2)
    v += h * u[k];
  }
  EXPECT_DOUBLE_EQ(tr.x().back(), x);
  EXPECT_DOUBLE_EQ(tr.v().back(), v);
  EXPECT_DOUBLE_EQ(tr.start_time(), 0.25);
  EXPECT_DOUBLE_EQ(tr.end_time(), 3.0);
}

TEST(TrajectoryTest, FromControlsRejectsBadInput) {
  EXPECT_THROW(Trajectory::FromControls({}, {}, {}), std::invalid_argument);
  EXPECT_THROW(Trajectory::FromControls({0.0, 1.0}, {}, {}), std::invalid_argument);
  EXPECT_THROW(Trajectory::FromControls({0.0, 0.0}, {}, {1.0}), std::invalid_argument);
  EXPECT_THROW(Trajectory::FromControls({1.0, 0.5}, {}, {1.0}), std::invalid_argument);
}

TEST(TrajectoryTest, AssignFromControlsRebuildsInPlaceAsFromControlsBuilds) {
  // A longer trajectory first, then a shorter one in its storage: the same
  // nodes, states and controls as FromControls gives, the same refusals.
  Trajectory tr =
      Trajectory::FromControls({0.0, 1.0, 2.0, 3.0, 4.0}, {-9.0, 1.0}, {1.0, 0.5, -0.25, 0.0});
  const std::vector<double> t{0.25, 1.0, 2.0, 3.0}, u{2.0, -1.0, 0.5};
  const Trajectory fresh = Trajectory::FromControls(t, {-5.0, 0.5}, u);
  const double* storage = tr.x().data();
  tr.AssignFromControls(t, {-5.0, 0.5}, u);
  EXPECT_EQ(tr.x().data(), storage);  // no new array
  EXPECT_EQ(tr.node_times(), fresh.node_times());
  EXPECT_EQ(tr.x(), fresh.x());
  EXPECT_EQ(tr.v(), fresh.v());
  EXPECT_EQ(tr.u(), fresh.u());
  EXPECT_THROW(tr.AssignFromControls(std::vector<double>{0.0, 1.0}, {}, std::vector<double>{}),
               std::invalid_argument);
  EXPECT_THROW(tr.AssignFromControls(std::vector<double>{1.0, 0.5}, {}, std::vector<double>{1.0}),
               std::invalid_argument);
  tr.Clear();
  EXPECT_TRUE(tr.empty());
  EXPECT_EQ(tr.num_steps(), 0);
}

TEST(TrajectoryTest, SampleAtIntoAVectorGivesTheSameStates) {
  const Trajectory tr = Trajectory::FromControls({0.0, 1.0, 2.0}, {-3.0, 1.0}, {0.5, -1.0});
  const std::vector<double> times{0.0, 0.5, 1.0, 1.7, 2.0, 3.5};
  std::vector<RobotState> into(10, RobotState{99.0, 99.0});  // leftovers are dropped
  tr.SampleAt(times, into);
  const std::vector<RobotState> returned = tr.SampleAt(times);
  ASSERT_EQ(into.size(), times.size());
  for (size_t i = 0; i < times.size(); ++i) {
    EXPECT_EQ(into[i].x, returned[i].x);
    EXPECT_EQ(into[i].v, returned[i].v);
    EXPECT_EQ(into[i].x, tr.At(times[i]).x);
  }
}

TEST(TrajectoryTest, AtIsExactInsideStepsAndConstantSpeedPastTheEnd) {
  const Trajectory tr = Trajectory::FromControls({0.0, 1.0, 2.0}, {1.0, 0.2}, {1.0, -0.1});
  // Inside step 0 at s = 0.3.
  RobotState s = tr.At(0.3);
  EXPECT_NEAR(s.x, 1.0 + 0.2 * 0.3 + 0.5 * 0.09, 1e-15);
  EXPECT_NEAR(s.v, 0.2 + 0.3, 1e-15);
  EXPECT_DOUBLE_EQ(tr.AccelAt(0.3), 1.0);
  // Inside step 1 at s = 0.75.
  s = tr.At(1.75);
  EXPECT_NEAR(s.x, tr.x()[1] + tr.v()[1] * 0.75 - 0.05 * 0.75 * 0.75, 1e-14);
  EXPECT_NEAR(s.v, tr.v()[1] - 0.075, 1e-15);
  // At nodes.
  EXPECT_DOUBLE_EQ(tr.At(1.0).x, tr.x()[1]);
  EXPECT_DOUBLE_EQ(tr.At(2.0).x, tr.x()[2]);
  // Past the end: constant speed, zero acceleration.
  s = tr.At(5.0);
  EXPECT_NEAR(s.v, tr.v()[2], 1e-15);
  EXPECT_NEAR(s.x, tr.x()[2] + 3.0 * tr.v()[2], 1e-14);
  EXPECT_DOUBLE_EQ(tr.AccelAt(5.0), 0.0);
}

TEST(TrajectoryTest, ConstantSpeedExtension) {
  const Trajectory tr = Trajectory::ConstantSpeed(2.0, {-1.0, 0.5});
  EXPECT_EQ(tr.num_steps(), 0);
  EXPECT_NEAR(tr.At(4.0).x, 0.0, 1e-15);
  EXPECT_NEAR(*tr.FirstTimeAtOrBeyond(0.0), 4.0, 1e-15);
  const Trajectory stopped = Trajectory::ConstantSpeed(0.0, {-1.0, 0.0});
  EXPECT_FALSE(stopped.FirstTimeAtOrBeyond(0.0).has_value());
}

TEST(TrajectoryTest, FirstTimeAtOrBeyondIsTheExactRoot) {
  // Accelerating from rest: x = -1 + t^2 (u = 2) reaches 0 at t = 1 exactly.
  const Trajectory accel = Trajectory::FromControls({0.0, 0.5, 1.5}, {-1.0, 0.0}, {2.0, 2.0});
  EXPECT_NEAR(*accel.FirstTimeAtOrBeyond(0.0), 1.0, 1e-14);
  // -0.75 is reached at t = 0.5, a node.
  EXPECT_NEAR(*accel.FirstTimeAtOrBeyond(-0.75), 0.5, 1e-14);
  // Already beyond at the start.
  EXPECT_DOUBLE_EQ(*accel.FirstTimeAtOrBeyond(-2.0), 0.0);
  // Braking: x = v0 t - t^2 (u = -2, v0 = 1.5), root of t^2 - 1.5 t + 0.5 = 0 is 0.5.
  const Trajectory brake = Trajectory::FromControls({0.0, 0.75}, {0.0, 1.5}, {-2.0});
  EXPECT_NEAR(*brake.FirstTimeAtOrBeyond(0.5), 0.5, 1e-14);
  // Stops at 0.5625 and never reaches 0.6.
  EXPECT_FALSE(brake.FirstTimeAtOrBeyond(0.6).has_value());
  // Root in the constant-speed extension.
  const Trajectory cruise = Trajectory::FromControls({0.0, 1.0}, {-3.0, 1.0}, {0.0});
  EXPECT_NEAR(*cruise.FirstTimeAtOrBeyond(0.0), 3.0, 1e-14);
}

TEST(TrajectoryTest, PlanNodeTimesOnTheGrid) {
  std::vector<double> nodes = PlanNodeTimes(0.0, 6.0, 1.0);
  ASSERT_EQ(nodes.size(), 7u);
  for (size_t k = 0; k < nodes.size(); ++k) EXPECT_DOUBLE_EQ(nodes[k], static_cast<double>(k));
  nodes = PlanNodeTimes(12.0, 18.0, 0.1);
  ASSERT_EQ(nodes.size(), 61u);
  EXPECT_DOUBLE_EQ(nodes.front(), 12.0);
  EXPECT_NEAR(nodes[1], 12.1, 1e-12);
  EXPECT_NEAR(nodes.back(), 18.0, 1e-12);
  for (size_t k = 1; k < nodes.size(); ++k) EXPECT_NEAR(nodes[k] - nodes[k - 1], 0.1, 1e-12);
}

TEST(TrajectoryTest, PlanNodeTimesWithAnOffGridStart) {
  // h = 1.0: start at 2.3, first step 0.7 s long.
  std::vector<double> nodes = PlanNodeTimes(2.3, 6.0, 1.0);
  ASSERT_EQ(nodes.size(), 5u);
  EXPECT_DOUBLE_EQ(nodes[0], 2.3);
  EXPECT_DOUBLE_EQ(nodes[1], 3.0);
  EXPECT_DOUBLE_EQ(nodes[4], 6.0);
  // h = 0.1: start at 0.234, first step 0.066 s long.
  nodes = PlanNodeTimes(0.234, 1.0, 0.1);
  ASSERT_EQ(nodes.size(), 9u);
  EXPECT_NEAR(nodes[1] - nodes[0], 0.066, 1e-12);
  EXPECT_NEAR(nodes[1], 0.3, 1e-12);
  EXPECT_NEAR(nodes.back(), 1.0, 1e-12);
  // A start within 1e-9 s of a node is that node (no sliver step).
  nodes = PlanNodeTimes(3.0 - 1e-12, 5.0, 1.0);
  ASSERT_EQ(nodes.size(), 3u);
  EXPECT_DOUBLE_EQ(nodes[1], 4.0);
  // A horizon end off the grid, or empty, is rejected.
  EXPECT_THROW(PlanNodeTimes(0.0, 5.5, 1.0), std::invalid_argument);
  EXPECT_THROW(PlanNodeTimes(1.0, 1.0, 1.0), std::invalid_argument);
  EXPECT_THROW(PlanNodeTimes(0.0, 1.0, 0.0), std::invalid_argument);
}

TEST(TrajectoryTest, TruncateAndConcatenateKeepTheMotion) {
  const Trajectory tr =
      Trajectory::FromControls({0.0, 1.0, 2.0, 3.0}, {-4.0, 1.0}, {0.5, -0.5, 0.0});
  const Trajectory head = tr.TruncatedAt(1.5);
  EXPECT_DOUBLE_EQ(head.end_time(), 1.5);
  EXPECT_NEAR(head.At(1.5).x, tr.At(1.5).x, 1e-14);
  EXPECT_NEAR(head.At(1.5).v, tr.At(1.5).v, 1e-14);
  const Trajectory tail = Trajectory::FromControls({1.5, 2.0, 3.0}, tr.At(1.5), {-0.5, 0.0});
  const Trajectory joined = Trajectory::Concatenate(head, tail);
  for (double t : {0.2, 1.0, 1.7, 2.5, 3.0, 4.0}) {
    EXPECT_NEAR(joined.At(t).x, tr.At(t).x, 1e-13) << t;
    EXPECT_NEAR(joined.At(t).v, tr.At(t).v, 1e-13) << t;
  }
}

}  // namespace
}  // namespace intman
