// A robot off its plan and the safe reaction (docs/design.md §17.4): the
// margins of fault tolerance, the plan that holds a robot, and the
// controller's reaction: a robot stalled in the intersection is held, the
// robot of a conflicting lane scheduled after it keeps clear and is not
// scheduled across while it is held, and the stalled robot leaves first once
// released; a closed zone keeps its lane's robots out until it ends.
#include <gtest/gtest.h>

#include <cmath>

#include "fixtures.hpp"
#include "intman/fault_tolerance.hpp"
#include "intman/intersection_controller.hpp"
#include "intman/policy_registry.hpp"
#include "intman/stopping_distance.hpp"

namespace intman {
namespace {

using testing::PaperGeometry;
using testing::PaperRobot;

constexpr double kDt = 0.1;

TEST(FaultTolerance, MarginsAreTheDetectionDelaysBoundsAtTheRobotsLimits) {
  const RobotParams r = PaperRobot(1, 1);  // vmax 1.5, ±2 m/s^2
  const FaultTolerance on{true, kDt, 1e-6};
  // θ + vmax (1 + umax/|umin|) dt + |umin| dt^2 / 8
  EXPECT_NEAR(RearEndMargin(r, r, on), 1e-6 + 1.5 * 2.0 * 0.1 + 2.0 * 0.01 / 8, 1e-12);
  // (2 + ceil(1.5 / (2 * 0.1))) dt = 10 dt
  EXPECT_NEAR(CrossingMargin(r, on), 1.0, 1e-12);
  const FaultTolerance off{false, kDt, 1e-6};
  EXPECT_EQ(RearEndMargin(r, r, off), 0.0);
  EXPECT_EQ(CrossingMargin(r, off), 0.0);
}

TEST(FaultTolerance, AHoldPlanBrakesOnTheSampleGridToAStandstill) {
  const RobotState s{-1.0, 1.05};
  const Trajectory hold = HoldPlan(12.3, s, -2.0, kDt);
  const auto& nodes = hold.node_times();
  for (size_t k = 0; k < nodes.size(); ++k)
    EXPECT_EQ(nodes[k], (123.0 + static_cast<double>(k)) * kDt) << "node " << k;
  EXPECT_EQ(hold.v().back(), 0.0);
  EXPECT_NEAR(hold.x().back(), s.x + GridStoppingDistance(s.v, kDt, -2.0), 1e-12);
  EXPECT_NEAR(hold.At(100.0).x, hold.x().back(), 1e-12);  // and stands
}

TEST(FaultTolerance, OffPlanIsAPositionOrAStoppingPointBeyondTheThreshold) {
  EXPECT_FALSE(IsOffPlan({1.0, 1.0}, {1.0 + 5e-7, 1.0}, -2.0, 1e-6));
  EXPECT_TRUE(IsOffPlan({1.0, 1.0}, {1.0 + 2e-6, 1.0}, -2.0, 1e-6));
  EXPECT_TRUE(IsOffPlan({1.0, 0.99}, {1.0, 1.0}, -2.0, 1e-6));  // slower: stops 5 mm short
}

TEST(FaultTolerance, KeepsRearEndJudgesAFollowerAgainstAStandingLeader) {
  const Trajectory leader = Trajectory::ConstantSpeed(0.0, {0.0, 0.0});
  const double gap = 0.75;
  // 1.5 m/s at 1.5 m behind: it stops 0.5625 m on, inside the leader.
  EXPECT_FALSE(
      KeepsRearEnd(Trajectory::ConstantSpeed(0.0, {-1.5, 1.5}), leader, gap, -2.0, 0.0, kDt));
  const Trajectory stopping = HoldPlan(0.0, {-2.0, 1.0}, -2.0, kDt);  // stops by -1.75
  EXPECT_TRUE(KeepsRearEnd(stopping, leader, gap, -2.0, 0.0, kDt));
}

class SupervisionTest : public ::testing::Test {
 protected:
  ControllerConfig Config() const {
    ControllerConfig c;
    c.plan_step_s = 1.0;
    c.coordination_period_s = 6.0;
    c.horizon_s = 30.0;
    c.rear_end_check_interval_s = kDt;
    c.fault_tolerance = {true, kDt, 1e-6};
    return c;
  }
  static double OnGrid(double t) { return std::ceil(t / kDt - 1e-9) * kDt; }
  Geometry geometry_ = PaperGeometry();
  std::unique_ptr<TrajectorySolver> solver_ = MakeSolver("ipm");
};

TEST_F(SupervisionTest, ARobotStalledInTheIntersectionIsHeldAndNobodyCrossesItsZone) {
  auto policy = MakePolicy("cfifo", 1);
  IntersectionController ctl(geometry_, Config(), *solver_, *policy);
  // Lanes 1 and 3 conflict; robot 1 arrives first and crosses first.
  ctl.Admit(PaperRobot(1, 1), 0.3, 0.3, {-7.0, 1.5});
  ctl.Admit(PaperRobot(2, 3), 2.0, 2.0, {-7.0, 1.5});
  ctl.Coordinate(1, 6.0);
  const RobotRecord& a = ctl.robot(1);
  const RobotRecord& b = ctl.robot(2);
  ASSERT_EQ(a.phase, Phase::kCoordinated);
  ASSERT_EQ(b.phase, Phase::kCoordinated);
  ASSERT_TRUE(a.t_enter && a.t_exit && b.t_enter);
  // (4) with the crossing margin: robot 2 enters no earlier than t_X(1) + 1 s.
  EXPECT_GE(*b.t_enter, *a.t_exit + 1.0 - 1e-9);
  // Robot 1 stalls in the intersection: found standing where its plan moves.
  const double t = OnGrid(*a.t_enter + 0.2);
  const RobotState stalled{a.plan.At(t).x, 0.0};
  ASSERT_GT(stalled.x, 0.0);
  const Supervision s = ctl.Supervise(t, {{1, stalled}, {2, b.plan.At(t)}}, {});
  EXPECT_EQ(s.off_plan, std::vector<int>{1});
  EXPECT_TRUE(a.held);
  EXPECT_NEAR(a.plan.At(t + 30.0).x, stalled.x, 1e-12) << "held where it stands";
  // Robot 2 had not entered and could still stop: it keeps clear, before the zone.
  EXPECT_FALSE(b.held);
  EXPECT_EQ(b.phase, Phase::kProvisional);
  EXPECT_LE(b.plan.At(b.plan.end_time()).x, 0.0);
  // Robot 2 is found where its new plan has it: nothing more happens.
  const double t2 = t + kDt;
  EXPECT_TRUE(ctl.Supervise(t2, {{1, stalled}, {2, b.plan.At(t2)}}, {}).empty());
  // At 12 s robot 1 stands: it is released to leave, and robot 2 is scheduled after it.
  ctl.Coordinate(2, 12.0, [&](int id) -> std::optional<RobotState> {
    return id == 1 ? stalled : b.plan.At(12.0);
  });
  EXPECT_EQ(ctl.last_release().released, std::vector<int>{1});
  EXPECT_FALSE(a.held);
  ASSERT_TRUE(a.t_exit && b.t_enter);
  EXPECT_EQ(b.phase, Phase::kCoordinated);
  EXPECT_GE(*b.t_enter, *a.t_exit + 1.0 - 1e-9);
}

TEST_F(SupervisionTest, AClosedZoneKeepsItsLanesRobotsOutUntilItEnds) {
  auto policy = MakePolicy("cfifo", 1);
  IntersectionController ctl(geometry_, Config(), *solver_, *policy);
  ctl.Admit(PaperRobot(1, 1), 0.3, 0.3, {-7.0, 1.5});
  ctl.Admit(PaperRobot(2, 3), 2.0, 2.0, {-7.0, 1.5});
  ctl.Coordinate(1, 6.0);
  const RobotRecord& b = ctl.robot(2);
  ASSERT_EQ(b.phase, Phase::kCoordinated);
  ASSERT_TRUE(b.t_enter);
  // Lane 3's zone closed from 8 s to 20 s, announced at 6.5 s: robot 2,
  // scheduled to cross in it and still able to stop, waits before it.
  const double w = geometry_.lane(3).intersection_length_m;
  const std::vector<ClosedStretch> closed{{3, 0.0, w, 8.0, 20.0}};
  ASSERT_GT(*b.t_enter, 7.0);
  const auto on_plan = [&](double t) { return std::map<int, RobotState>{{2, b.plan.At(t)}}; };
  const Supervision s = ctl.Supervise(6.5, on_plan(6.5), closed);
  EXPECT_EQ(s.replanned, std::vector<int>{2});
  EXPECT_EQ(b.phase, Phase::kProvisional);
  EXPECT_LE(b.plan.At(b.plan.end_time()).x, 0.0);
  // It is scheduled again only to enter after the closure's end.
  for (int k = 2; k <= 3; ++k) {
    ctl.Supervise(6.0 * k, on_plan(6.0 * k), closed);
    ctl.Coordinate(k, 6.0 * k);
  }
  ASSERT_EQ(b.phase, Phase::kCoordinated);
  ASSERT_TRUE(b.t_enter);
  EXPECT_GE(*b.t_enter, 20.0);
  // A closure of another lane changes nothing.
  EXPECT_TRUE(ctl.Supervise(18.1, on_plan(18.1), {{5, 0.0, w, 18.0, 30.0}}).empty());
}

}  // namespace
}  // namespace intman
