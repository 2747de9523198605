// Where the constraints of (10) and (12) are imposed (constraints.hpp): the plan
// points of check instants, the limits of (6) from the leader's plan, and the
// instant of the minimum wait of (12).
#include "intman/constraints.hpp"

#include <gtest/gtest.h>

#include "intman/stopping_distance.hpp"
#include "intman/trajectory_problem.hpp"

namespace intman {
namespace {

TEST(Constraints, LocatesAnInstantInItsStepAndSnapsToNodes) {
  const std::vector<double> nodes = {0.5, 1.0, 2.0, 3.0};
  PlanPoint p = LocatePlanPoint(nodes, 1.25);
  EXPECT_EQ(p.step, 1);
  EXPECT_DOUBLE_EQ(p.offset_s, 0.25);
  EXPECT_FALSE(p.at_node());
  p = LocatePlanPoint(nodes, 2.0 + 5e-10);  // within 1e-9 s of node 2
  EXPECT_EQ(p.step, 2);
  EXPECT_TRUE(p.at_node());
  p = LocatePlanPoint(nodes, 3.0);  // the last node, N
  EXPECT_EQ(p.step, 3);
  EXPECT_TRUE(p.at_node());
  EXPECT_THROW(LocatePlanPoint(nodes, 0.4), std::invalid_argument);
  EXPECT_THROW(LocatePlanPoint(nodes, 3.1), std::invalid_argument);
}

TEST(Constraints, RearEndLimitsComeFromTheLeadersPlan) {
  TrajectoryProblem p;
  p.kind = ProblemKind::kCoordinated;
  p.start = {-6.0, 1.0};
  p.node_times = {0.0, 1.0, 2.0};
  p.rear_end_check_interval_s = 0.5;
  // The leader starts at -2 m at 1 m/s and brakes at 0.5 m/s^2.
  const Trajectory lead = Trajectory::FromControls({0.0, 2.0}, {-2.0, 1.0}, {-0.5});
  p.leaders = {LeaderConstraint{lead, 0.75}};
  const std::vector<RearEndPoint> points = RearEndPoints(p);
  ASSERT_EQ(points.size(), 4u);  // 0.5, 1, 1.5, 2 s
  for (const RearEndPoint& q : points) {
    SCOPED_TRACE(q.t);
    const RobotState j = lead.At(q.t);
    EXPECT_NEAR(q.x_limit_m, j.x - 0.75, 1e-12);
    EXPECT_NEAR(q.stop_limit_m, j.x + StoppingDistance(j.v, p.robot.umin_mps2) - 0.75, 1e-12);
    EXPECT_NEAR(p.node_times[static_cast<size_t>(q.point.step)] + q.point.offset_s, q.t, 1e-12);
  }
  p.leaders.clear();
  EXPECT_TRUE(RearEndPoints(p).empty());
}

// Several leaders: at each instant the smallest limits of those whose window
// holds it; an instant in no window has no row (docs/design.md §18.6).
TEST(Constraints, SeveralLeadersGiveTheSmallestLimitsOfThoseBoundThen) {
  TrajectoryProblem p;
  p.kind = ProblemKind::kCoordinated;
  p.start = {-9.0, 1.0};
  p.node_times = {0.0, 1.0, 2.0, 3.0};
  p.rear_end_check_interval_s = 0.5;
  // a, close ahead and slow, binds until 1.2 s; b, farther and faster, binds
  // from 1.5 s on; c, far ahead, binds from 2.5 s on and is never the smaller.
  const Trajectory a = Trajectory::ConstantSpeed(0.0, {-4.0, 0.2});
  const Trajectory b = Trajectory::ConstantSpeed(0.0, {-3.0, 1.5});
  const Trajectory c = Trajectory::ConstantSpeed(0.0, {20.0, 1.5});
  LeaderConstraint la{a, 0.75}, lb{b, 0.9}, lc{c, 0.75};
  la.active_until_s = 1.2;
  lb.active_from_s = 1.5;
  lc.active_from_s = 2.5;
  p.leaders = {la, lb, lc};
  const std::vector<RearEndPoint> points = RearEndPoints(p);
  std::vector<double> times;
  for (const RearEndPoint& q : points) {
    SCOPED_TRACE(q.t);
    times.push_back(q.t);
    const LeaderConstraint& binding = q.t <= 1.2 ? la : lb;
    const RobotState j = binding.trajectory.At(q.t);
    EXPECT_NEAR(q.x_limit_m, j.x - binding.length_m, 1e-12);
    EXPECT_NEAR(q.stop_limit_m, j.x + StoppingDistance(j.v, p.robot.umin_mps2) - binding.length_m,
                1e-12);
  }
  EXPECT_EQ(times, (std::vector<double>{0.5, 1.0, 1.5, 2.0, 2.5, 3.0}));
  // Only a's window, which ends at 1.2 s: no row after it.
  p.leaders = {la};
  ASSERT_EQ(RearEndPoints(p).size(), 2u);
  // The independent re-check judges each leader in its window only: a plan
  // that passes a after its window is not in violation of it.
  const Trajectory past = Trajectory::FromControls(p.node_times, {-9.0, 2.5}, {0.0, 0.0, 0.0});
  EXPECT_GT(past.At(3.0).x, a.At(3.0).x);
  p.robot.vmax_mps = 3.0;
  EXPECT_EQ(EvaluateConstraints(p, past).rear_end, 0.0);
  p.leaders[0].active_until_s = 3.0;
  EXPECT_GT(EvaluateConstraints(p, past).rear_end, 0.0);
  p.leaders[0].active_from_s = 4.0;  // not an interval
  EXPECT_THROW(p.Validate(), std::invalid_argument);
}

TEST(Constraints, MinimumWaitIsImposedAtTauInsideItsStep) {
  TrajectoryProblem p;
  p.kind = ProblemKind::kCoordinated;
  p.node_times = {10.0, 11.0, 12.0, 13.0};
  EXPECT_FALSE(MinWaitPoint(p));  // no τ
  p.min_wait_time = 9.0;          // τ <= t_0: nothing to impose
  EXPECT_FALSE(MinWaitPoint(p));
  EXPECT_FALSE(MinWaitBeyondHorizon(p));
  p.min_wait_time = 11.4;
  ASSERT_TRUE(MinWaitPoint(p));
  EXPECT_EQ(MinWaitPoint(p)->step, 1);
  EXPECT_NEAR(MinWaitPoint(p)->offset_s, 0.4, 1e-12);
  p.min_wait_time = 13.0 + 5e-10;  // within 1e-9 s of t_N: t_N
  ASSERT_TRUE(MinWaitPoint(p));
  EXPECT_EQ(MinWaitPoint(p)->step, 3);
  EXPECT_FALSE(MinWaitBeyondHorizon(p));
  p.min_wait_time = 13.5;
  EXPECT_TRUE(MinWaitBeyondHorizon(p));
}

}  // namespace
}  // namespace intman
