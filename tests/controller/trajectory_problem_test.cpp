// TrajectoryProblem (docs/design.md §4.5): validation, the instants of (6), the exact
// objective, and the solver-independent constraint evaluation.
#include "intman/trajectory_problem.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "intman/constraints.hpp"

namespace intman {
namespace {

TrajectoryProblem BaseProblem() {
  TrajectoryProblem p;
  p.kind = ProblemKind::kCoordinated;
  p.start = {-6.0, 1.0};
  p.node_times = PlanNodeTimes(0.0, 4.0, 1.0);
  return p;
}

std::string ValidationError(const TrajectoryProblem& p) {
  try {
    p.Validate();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(TrajectoryProblemTest, ToString) {
  EXPECT_EQ(to_string(ProblemKind::kProvisional), "provisional");
  EXPECT_EQ(to_string(ProblemKind::kCoordinated), "coordinated");
}

TEST(TrajectoryProblemTest, ValidProblemPasses) {
  TrajectoryProblem p = BaseProblem();
  EXPECT_NO_THROW(p.Validate());
  p.leaders = {LeaderConstraint{Trajectory::ConstantSpeed(-1.0, {-3.0, 1.0}), 0.75}};
  p.min_wait_time = 2.5;
  p.rear_end_check_interval_s = 0.1;
  EXPECT_NO_THROW(p.Validate());
}

TEST(TrajectoryProblemTest, ValidateNamesTheProblem) {
  TrajectoryProblem p = BaseProblem();
  p.node_times = {0.0};
  EXPECT_NE(ValidationError(p).find("two plan nodes"), std::string::npos);
  p = BaseProblem();
  p.node_times = {0.0, 1.0, 1.0};
  EXPECT_NE(ValidationError(p).find("increase"), std::string::npos);
  p = BaseProblem();
  p.node_times[2] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(ValidationError(p).find("not finite"), std::string::npos);
  p = BaseProblem();
  p.robot.umin_mps2 = 0.5;
  EXPECT_NE(ValidationError(p).find("umin"), std::string::npos);
  p = BaseProblem();
  p.robot.umax_mps2 = 0.0;
  EXPECT_NE(ValidationError(p).find("umax"), std::string::npos);
  p = BaseProblem();
  p.robot.vmax_mps = -1.0;
  EXPECT_NE(ValidationError(p).find("vmax"), std::string::npos);
  p = BaseProblem();
  p.start.v = 1.6;
  EXPECT_NE(ValidationError(p).find("start speed"), std::string::npos);
  p = BaseProblem();
  p.start.v = -0.1;
  EXPECT_NE(ValidationError(p).find("start speed"), std::string::npos);
  p = BaseProblem();
  p.start.x = std::numeric_limits<double>::infinity();
  EXPECT_NE(ValidationError(p).find("start position"), std::string::npos);
  p = BaseProblem();
  p.min_wait_time = std::numeric_limits<double>::infinity();
  EXPECT_NE(ValidationError(p).find("minimum wait"), std::string::npos);
  p = BaseProblem();
  p.rear_end_check_interval_s = -0.1;
  EXPECT_NE(ValidationError(p).find("check interval"), std::string::npos);
  p = BaseProblem();
  p.safety_margin_m = -1.0;
  EXPECT_NE(ValidationError(p).find("safety margin"), std::string::npos);
  p = BaseProblem();
  p.leaders = {LeaderConstraint{Trajectory{}, 0.75}};
  EXPECT_NE(ValidationError(p).find("leader trajectory is empty"), std::string::npos);
  p = BaseProblem();
  p.leaders = {LeaderConstraint{Trajectory::ConstantSpeed(0.5, {-3.0, 1.0}), 0.75}};
  EXPECT_NE(ValidationError(p).find("after the plan start"), std::string::npos);
}

TEST(TrajectoryProblemTest, RearEndCheckTimesAreNodesAndMultiples) {
  TrajectoryProblem p = BaseProblem();
  p.node_times = PlanNodeTimes(0.25, 2.0, 1.0);  // 0.25, 1, 2
  std::vector<double> times = RearEndCheckTimes(p);
  ASSERT_EQ(times.size(), 2u);
  EXPECT_DOUBLE_EQ(times[0], 1.0);
  EXPECT_DOUBLE_EQ(times[1], 2.0);
  p.rear_end_check_interval_s = 0.5;  // adds 0.5 and 1.5 (1.0, 2.0 are nodes)
  times = RearEndCheckTimes(p);
  const std::vector<double> expected{0.5, 1.0, 1.5, 2.0};
  ASSERT_EQ(times.size(), expected.size());
  for (size_t i = 0; i < times.size(); ++i) EXPECT_NEAR(times[i], expected[i], 1e-12);
  // A 0.1 s interval on a 0.1 s grid: nothing but the nodes (within 1e-9).
  p.node_times = PlanNodeTimes(0.0, 1.0, 0.1);
  p.rear_end_check_interval_s = 0.1;
  times = RearEndCheckTimes(p);
  ASSERT_EQ(times.size(), 10u);
  for (size_t i = 0; i < times.size(); ++i) EXPECT_DOUBLE_EQ(times[i], p.node_times[i + 1]);
}

TEST(TrajectoryProblemTest, LocatePlanPoint) {
  const std::vector<double> nodes{0.25, 1.0, 2.0};
  PlanPoint pt = LocatePlanPoint(nodes, 0.5);
  EXPECT_EQ(pt.step, 0);
  EXPECT_NEAR(pt.offset_s, 0.25, 1e-15);
  pt = LocatePlanPoint(nodes, 1.0 + 1e-12);
  EXPECT_EQ(pt.step, 1);
  EXPECT_TRUE(pt.at_node());
  pt = LocatePlanPoint(nodes, 2.0);
  EXPECT_EQ(pt.step, 2);
  EXPECT_TRUE(pt.at_node());
  pt = LocatePlanPoint(nodes, 1.9);
  EXPECT_EQ(pt.step, 1);
  EXPECT_NEAR(pt.offset_s, 0.9, 1e-15);
  EXPECT_THROW(LocatePlanPoint(nodes, 2.5), std::invalid_argument);
}

TEST(TrajectoryProblemTest, PlanObjectiveIsTheExactIntegral) {
  TrajectoryProblem p = BaseProblem();
  p.node_times = {0.5, 1.0, 2.0, 3.0};
  p.start = {-2.0, 0.3};
  p.tie_break_weight = 0.7;
  const Trajectory tr = Trajectory::FromControls(p.node_times, p.start, {1.0, 0.4, -0.6});
  // Reference: the integral of x - x_0 by a fine composite Simpson rule (x is a
  // piecewise quadratic, so Simpson with nodes on the breakpoints is exact).
  double area = 0.0;
  for (size_t k = 0; k + 1 < p.node_times.size(); ++k) {
    const double a = p.node_times[k], b = p.node_times[k + 1];
    area += (b - a) / 6 * (tr.At(a).x + 4 * tr.At((a + b) / 2).x + tr.At(b).x - 6 * p.start.x);
  }
  const double expected = (tr.x().back() - p.start.x) + 0.7 / 2.5 * area;
  EXPECT_NEAR(PlanObjective(p, tr), expected, 1e-12);
}

TEST(TrajectoryProblemTest, EvaluateConstraintsOfAFeasiblePlanIsZero) {
  TrajectoryProblem p = BaseProblem();
  p.leaders = {LeaderConstraint{Trajectory::ConstantSpeed(0.0, {0.0, 1.0}), 0.75}};
  p.min_wait_time = 3.5;
  p.stop_before_intersection = true;
  p.start = {-6.0, 1.0};
  const Trajectory tr = Trajectory::FromControls(p.node_times, p.start, {0.0, 0.0, -0.5, -0.5});
  const ConstraintViolation viol = EvaluateConstraints(p, tr);
  EXPECT_EQ(viol.max(), 0.0) << viol.Describe();
  EXPECT_EQ(viol.Describe(), "no constraint");
}

TEST(TrajectoryProblemTest, EvaluateConstraintsFindsEachViolation) {
  TrajectoryProblem p = BaseProblem();
  // Bounds (3): speed above vmax.
  Trajectory tr = Trajectory::FromControls(p.node_times, p.start, {1.0, 0.0, 0.0, 0.0});
  ConstraintViolation viol = EvaluateConstraints(p, tr);
  EXPECT_NEAR(viol.bounds, 0.5, 1e-12);
  EXPECT_NE(viol.Describe().find("bounds (3)"), std::string::npos);
  // Control outside [umin, umax].
  tr = Trajectory::FromControls(p.node_times, p.start, {-2.5, 0.0, 0.0, 0.0});
  viol = EvaluateConstraints(p, tr);
  EXPECT_GE(viol.bounds, 0.5 - 1e-12);

  // Rear-end (6): a leader 1 m ahead, standing; follower cruising at 1 m/s.
  p = BaseProblem();
  p.leaders = {LeaderConstraint{Trajectory::ConstantSpeed(0.0, {-4.0, 0.0}), 0.75}};
  tr = Trajectory::FromControls(p.node_times, p.start, {0.0, 0.0, 0.0, 0.0});
  viol = EvaluateConstraints(p, tr);
  // At t = 4: x_i = -2, first inequality: -2 - (-4.75) = 2.75; second adds 1/4.
  EXPECT_NEAR(viol.rear_end, 3.0, 1e-12);
  EXPECT_NE(viol.Describe().find("rear-end (6)"), std::string::npos);
  // Off the nodes: the follower brakes gently (x concave in t) behind a leader
  // creeping at 0.25 m/s (x linear), so the gap is smallest inside the step, at
  // t = 1.5 s; the single node t = 2 s satisfies (6).
  p.node_times = {0.0, 2.0};
  p.leaders = {LeaderConstraint{Trajectory::ConstantSpeed(0.0, {-4.72, 0.25}), 0.75}};
  tr = Trajectory::FromControls(p.node_times, p.start, {-0.5});  // stops at t = 2, x = -5
  p.rear_end_check_interval_s = 0.0;
  EXPECT_EQ(EvaluateConstraints(p, tr).rear_end, 0.0);
  p.rear_end_check_interval_s = 0.5;
  // At t = 1.5: x_i = -5.0625, x_j - L = -5.095 (both inequalities by 0.0325).
  EXPECT_NEAR(EvaluateConstraints(p, tr).rear_end, 0.0325, 1e-12);

  // (9): only with stop_before_intersection, at nodes k >= 1.
  p = BaseProblem();
  p.start = {-0.5, 1.0};  // v^2 = 1 <= 2 * 2 * 0.5 = 2 holds at the start
  tr = Trajectory::FromControls(p.node_times, p.start, {-1.0, 0.0, 0.0, 0.0});
  EXPECT_EQ(EvaluateConstraints(p, tr).stop_line, 0.0);
  p.stop_before_intersection = true;
  // x_1 = -0.5 + 1 - 0.5 = 0, v_1 = 0: fine; all later nodes at rest at 0: fine.
  EXPECT_EQ(EvaluateConstraints(p, tr).stop_line, 0.0);
  tr = Trajectory::FromControls(p.node_times, p.start, {-0.5, -0.5, 0.0, 0.0});
  // x_1 = 0.25, v_1 = 0.5: 0.25 + 4 * 0.25 = 1.25; then at rest at x = 0.5: 2.
  EXPECT_NEAR(EvaluateConstraints(p, tr).stop_line, 2.0, 1e-12);
  EXPECT_NE(EvaluateConstraints(p, tr).Describe().find("(9)"), std::string::npos);

  // Minimum wait of (12): exactly at τ inside its step.
  p = BaseProblem();
  p.start = {-1.0, 1.0};
  tr = Trajectory::FromControls(p.node_times, p.start, {0.0, 0.0, 0.0, 0.0});
  p.min_wait_time = 0.9;
  EXPECT_EQ(EvaluateConstraints(p, tr).min_wait, 0.0);
  p.min_wait_time = 1.25;
  EXPECT_NEAR(EvaluateConstraints(p, tr).min_wait, 0.25, 1e-12);
  p.min_wait_time = 0.0;  // τ <= t_0: ignored
  EXPECT_EQ(EvaluateConstraints(p, tr).min_wait, 0.0);

  // Dynamics and initial state: a trajectory on other nodes, or from another start.
  p = BaseProblem();
  tr = Trajectory::FromControls({0.0, 1.0}, p.start, {0.0});
  EXPECT_TRUE(std::isinf(EvaluateConstraints(p, tr).dynamics));
  tr = Trajectory::FromControls(p.node_times, {-5.0, 1.0}, {0.0, 0.0, 0.0, 0.0});
  EXPECT_NEAR(EvaluateConstraints(p, tr).initial_state, 1.0, 1e-12);
  EXPECT_NE(EvaluateConstraints(p, tr).Describe().find("initial state"), std::string::npos);
}

TEST(TrajectoryProblemTest, NaNCountsAsViolated) {
  ConstraintViolation viol;
  viol.rear_end = std::numeric_limits<double>::quiet_NaN();
  EXPECT_TRUE(std::isinf(viol.max()));
  EXPECT_NE(viol.Describe().find("rear-end"), std::string::npos);
}

TEST(TrajectoryProblemTest, RearEndPointsCarryTheLeaderData) {
  TrajectoryProblem p = BaseProblem();
  p.leaders = {LeaderConstraint{Trajectory::ConstantSpeed(0.0, {-2.0, 1.0}), 0.75}};
  p.rear_end_check_interval_s = 0.5;
  const std::vector<RearEndPoint> pts = RearEndPoints(p);
  ASSERT_EQ(pts.size(), 8u);
  EXPECT_NEAR(pts[0].t, 0.5, 1e-12);
  EXPECT_EQ(pts[0].point.step, 0);
  EXPECT_NEAR(pts[0].point.offset_s, 0.5, 1e-12);
  EXPECT_NEAR(pts[0].x_limit_m, -1.5 - 0.75, 1e-12);
  EXPECT_NEAR(pts[0].stop_limit_m, -1.5 + 0.25 - 0.75, 1e-12);
  EXPECT_TRUE(pts[1].point.at_node());
  EXPECT_EQ(pts[1].point.step, 1);
  p.min_wait_time = 2.5;
  EXPECT_EQ(MinWaitPoint(p)->step, 2);
  p.min_wait_time = 4.5;
  EXPECT_FALSE(MinWaitPoint(p).has_value());
  EXPECT_TRUE(MinWaitBeyondHorizon(p));
}

}  // namespace
}  // namespace intman

namespace intman {
namespace {

// UpperEnvelopeAt must bound every plan that meets the bounds (3) and the
// minimum wait, at every instant (ipm leaves out the rows it already meets).
TEST(TrajectoryProblemTest, ReachEnvelopeBoundsEveryPlanWithinTheBoundsAndTheWait) {
  std::mt19937 rng(1213);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  int checked = 0, with_wait = 0;
  double closest = std::numeric_limits<double>::infinity();
  for (int i = 0; i < 4000; ++i) {
    TrajectoryProblem p;
    p.kind = ProblemKind::kCoordinated;
    p.robot.vmax_mps = 1.0 + uni(rng);
    p.robot.umax_mps2 = 0.5 + 2 * uni(rng);
    p.robot.umin_mps2 = -0.5 - 2 * uni(rng);
    p.start = {-8.0 + 4.0 * uni(rng), p.robot.vmax_mps * uni(rng)};
    const double h = uni(rng) < 0.5 ? 1.0 : 0.25;
    p.node_times = PlanNodeTimes(0.3, 12.0, h);
    if (uni(rng) < 0.7) p.min_wait_time = 0.3 + 11.7 * uni(rng);
    // A random plan within (3): mostly extreme controls, clipped to the speeds.
    std::vector<double> u;
    double v = p.start.v;
    for (size_t k = 0; k + 1 < p.node_times.size(); ++k) {
      const double hk = p.node_times[k + 1] - p.node_times[k];
      const double r = uni(rng);
      double uk = r < 0.4 ? p.robot.umax_mps2 : r < 0.7 ? p.robot.umin_mps2 : 0.0;
      uk = std::clamp(uk, std::max(p.robot.umin_mps2, -v / hk),
                      std::min(p.robot.umax_mps2, (p.robot.vmax_mps - v) / hk));
      u.push_back(uk);
      v = std::clamp(v + hk * uk, 0.0, p.robot.vmax_mps);
    }
    const Trajectory plan = Trajectory::FromControls(p.node_times, p.start, u);
    if (EvaluateConstraints(p, plan).max() > 1e-12) continue;  // breaks the wait
    ++checked;
    if (MinWaitPoint(p)) ++with_wait;
    const double brake = 1.0 / (2 * -p.robot.umin_mps2);
    for (double t = p.node_times.front(); t <= p.node_times.back(); t += 0.05) {
      const RobotState s = plan.At(t);
      const ReachEnvelope e = UpperEnvelopeAt(p, t);
      EXPECT_LE(s.x, e.x_max + 1e-12) << "t " << t;
      EXPECT_LE(s.v, e.v_max + 1e-12) << "t " << t;
      EXPECT_LE(s.x + s.v * s.v * brake, e.stop_max + 1e-12) << "t " << t;
      if (t > p.node_times.front() + 1.0) closest = std::min(closest, e.x_max - s.x);
    }
  }
  EXPECT_GE(checked, 1000);
  EXPECT_GE(with_wait, 300);
  EXPECT_LT(closest, 1e-9);  // and it is tight: some plans reach it after t_0
}

}  // namespace
}  // namespace intman
