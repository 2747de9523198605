#include "intman/intersection_controller.hpp"

#include <gtest/gtest.h>

#include "fixtures.hpp"
#include "intman/policy_registry.hpp"
#include "intman/trajectory_problem.hpp"

namespace intman {
namespace {

using testing::PaperGeometry;
using testing::PaperRobot;

// Every controller test runs on both solvers.
class ControllerTest : public ::testing::TestWithParam<std::string> {
 protected:
  ControllerConfig Config(double horizon = 30.0) {
    ControllerConfig c;
    c.plan_step_s = 1.0;
    c.coordination_period_s = 6.0;
    c.horizon_s = horizon;
    c.rear_end_check_interval_s = 0.1;
    return c;
  }
  // The plan a robot executes from t0 checked against (6) w.r.t. its leader's plan.
  double RearEndViolation(const IntersectionController& ctl, int id) {
    const RobotRecord& r = ctl.robot(id);
    if (!r.leader) return 0.0;
    TrajectoryProblem p;
    p.kind = ProblemKind::kCoordinated;
    p.robot = r.params;
    p.start = r.plan.At(r.plan.start_time());
    p.node_times = r.plan.node_times();
    p.leaders = {LeaderConstraint{ctl.robot(*r.leader).plan, ctl.robot(*r.leader).params.length_m}};
    p.rear_end_check_interval_s = 0.1;
    return EvaluateConstraints(p, r.plan).rear_end;
  }
  Geometry geometry_ = PaperGeometry();
  std::unique_ptr<TrajectorySolver> solver_ = MakeSolver(GetParam());
};

TEST_P(ControllerTest, ProvisionalPlanStopsBeforeTheIntersectionAndEndsAtTheNextInstant) {
  auto policy = MakePolicy("ttr", 1);
  IntersectionController ctl(geometry_, Config(), *solver_, *policy);
  ctl.Admit(PaperRobot(1, 1), 0.3, 0.3, {-7.0, 1.5});
  const RobotRecord& r = ctl.robot(1);
  EXPECT_EQ(r.phase, Phase::kProvisional);
  EXPECT_DOUBLE_EQ(r.plan.start_time(), 0.3);
  EXPECT_DOUBLE_EQ(r.plan.end_time(), 6.0);
  EXPECT_DOUBLE_EQ(r.plan.node_times()[1], 1.0);  // then on the global plan grid
  for (size_t k = 0; k < r.plan.x().size(); ++k) {
    const double x = r.plan.x()[k], v = r.plan.v()[k];
    EXPECT_LE(v * v, 2.0 * 2.0 * (-x) + 1e-9) << "(9) at node " << k;
  }
  // Maximal progress: it ends close to the stop line.
  EXPECT_GT(r.plan.x().back(), -0.5);
}

TEST_P(ControllerTest, HeadOnConflictCrossesInPrecedenceOrderWithoutOverlap) {
  auto policy = MakePolicy("ttr", 1);
  IntersectionController ctl(geometry_, Config(), *solver_, *policy);
  // Lanes 1 and 3 conflict. Robot 1 arrives later and slower, so at kT_c it is
  // farther from the stop line at a lower speed: ttr (-d/v) lets robot 2 go first.
  ctl.Admit(PaperRobot(1, 1), 4.0, 4.0, {-7.0, 0.2});
  ctl.Admit(PaperRobot(2, 3), 1.0, 1.0, {-7.0, 1.5});
  CoordinationSnapshot snap;
  snap.pending = {{ctl.robot(1).params, ctl.robot(1).plan.At(6.0), 4.0, 1},
                  {ctl.robot(2).params, ctl.robot(2).plan.At(6.0), 1.0, 1}};
  const auto p = policy->Indices(snap);
  ASSERT_LT(p[0], p[1]);
  const auto stats = ctl.Coordinate(1, 6.0);
  EXPECT_EQ(stats.n_provisional, 2);
  EXPECT_EQ(stats.n_scheduled, 2);
  const RobotRecord& a = ctl.robot(1);
  const RobotRecord& b = ctl.robot(2);
  ASSERT_TRUE(a.t_enter && a.t_exit && b.t_enter && b.t_exit);
  EXPECT_LE(*b.t_exit, *a.t_enter + 1e-9) << "(4): robot 1 enters after robot 2 exits";
  // Robot 1 waits for exactly that exit: x(τ) <= 0 at τ, and it is already
  // moving into the intersection within one plan step after it.
  EXPECT_LE(a.plan.At(*b.t_exit).x, 1e-9);
  EXPECT_LT(*a.t_enter - *b.t_exit, 1.0);
}

TEST_P(ControllerTest, SaturatedLaneKeepsRearEndSafety) {
  auto policy = MakePolicy("cfifo", 1);
  IntersectionController ctl(geometry_, Config(), *solver_, *policy);
  // Robots enter one after another as soon as (6) allows: 1 m apart at rest.
  for (int i = 0; i < 4; ++i) {
    const double t = 0.5 + 1.5 * i;
    ctl.Admit(PaperRobot(i + 1, 2, 1.0, 1.0), t, t, {-7.0, 0.0});
    if (i > 0) EXPECT_LE(RearEndViolation(ctl, i + 1), 1e-9);
  }
  ctl.Coordinate(1, 6.0);
  ctl.Coordinate(2, 12.0);
  for (int id = 1; id <= 4; ++id) EXPECT_LE(RearEndViolation(ctl, id), 1e-9) << "robot " << id;
}

TEST_P(ControllerTest, RobotThatCannotCrossInTheHorizonIsDeferredWithAProvisionalPlan) {
  auto policy = MakePolicy("cfifo", 1);
  IntersectionController ctl(geometry_, Config(6.0), *solver_, *policy);
  // With T_h = 6 s, a robot 7 m away at rest cannot cross 2.8 + 0.75 m.
  ctl.Admit(PaperRobot(1, 1), 5.9, 5.9, {-7.0, 0.0});
  const int solves_before = ctl.counters().solves;
  const auto stats = ctl.Coordinate(1, 6.0);
  EXPECT_EQ(stats.n_scheduled, 0);
  EXPECT_EQ(stats.n_deferred, 1);
  // ReachBound already refuses (12), without a solve: only the new (10) is solved.
  EXPECT_EQ(ctl.counters().skipped, 1);
  EXPECT_EQ(ctl.counters().solves, solves_before + 1);
  EXPECT_EQ(ctl.counters().max_deferral_streak, 1);
  EXPECT_EQ(ctl.counters().max_deferral_streak_causes,
            (std::map<std::string, int>{{"reach_bound", 1}}));
  EXPECT_EQ(ctl.counters().max_deferral_streak_robot, 1);
  const RobotRecord& r = ctl.robot(1);
  EXPECT_EQ(r.phase, Phase::kProvisional);
  EXPECT_EQ(r.provisional_phases, 2);
  EXPECT_DOUBLE_EQ(r.plan.start_time(), 6.0);
  EXPECT_DOUBLE_EQ(r.plan.end_time(), 12.0);
  EXPECT_LE(r.plan.x().back(), 0.0);
}

// A solver that fails on every problem, as ipm once did on a few (issue 17).
class AlwaysFailingSolver final : public TrajectorySolver {
 public:
  AlwaysFailingSolver() : TrajectorySolver(SolverOptions{}) {}
  std::string name() const override { return "always-failing"; }

 protected:
  void DoSolve(const TrajectoryProblem&, SolveResult& r, std::vector<double>&) const override {
    r.status = SolveStatus::kNumericalError;
    r.message = "always-failing: gap is nan at iteration 1";
  }
};

TEST_P(ControllerTest, FailedSolvesAreRetriedByTheFallbackSolverBeforeTheRobotIsDeferred) {
  const AlwaysFailingSolver failing;
  for (const bool with_fallback : {false, true}) {
    SCOPED_TRACE(with_fallback ? "with the fallback solver" : "without");
    auto policy = MakePolicy("cfifo", 1);
    IntersectionController ctl(geometry_, Config(), failing, *policy);
    if (with_fallback) ctl.SetFallbackSolver(solver_.get());
    ctl.Admit(PaperRobot(1, 1), 0.3, 0.3, {-7.0, 1.5});
    const auto stats = ctl.Coordinate(1, 6.0);
    const SolverCounters& c = ctl.counters();
    // (10) on admission, (12) at kT_c, and without the fallback solver the
    // deferred robot's new (10).
    EXPECT_EQ(c.solves, with_fallback ? 2 : 3);
    EXPECT_EQ(c.failures, c.solves);
    const RobotRecord& r = ctl.robot(1);
    if (with_fallback) {
      // Ipopt's plans are used: no grid braking, and the robot is scheduled.
      EXPECT_EQ(c.fallback_solver_solves, 2);
      EXPECT_EQ(c.fallback_solver_successes, 2);
      EXPECT_EQ(c.fallbacks, 0);
      EXPECT_EQ(stats.n_scheduled, 1);
      EXPECT_EQ(stats.n_deferred, 0);
      EXPECT_EQ(r.phase, Phase::kCoordinated);
      ASSERT_TRUE(r.t_exit.has_value());
    } else {
      EXPECT_EQ(c.fallback_solver_solves, 0);
      EXPECT_GE(c.fallbacks, 1);
      EXPECT_EQ(stats.n_scheduled, 0);
      EXPECT_EQ(stats.n_deferred, 1);
      EXPECT_EQ(r.phase, Phase::kProvisional);
      EXPECT_EQ(c.max_deferral_streak, 1);
      EXPECT_EQ(c.max_deferral_streak_robot, 1);
      EXPECT_EQ(c.max_deferral_streak_causes, (std::map<std::string, int>{{"solver_failure", 1}}));
    }
  }
}

TEST_P(ControllerTest, FcfsSchedulesOnArrival) {
  auto policy = MakePolicy("fcfs", 1);
  IntersectionController ctl(geometry_, Config(), *solver_, *policy);
  ctl.Admit(PaperRobot(1, 1), 0.2, 0.2, {-7.0, 1.0});
  ctl.Admit(PaperRobot(2, 3), 0.4, 0.4, {-7.0, 1.5});
  EXPECT_EQ(ctl.robot(1).phase, Phase::kCoordinated);
  EXPECT_EQ(ctl.robot(2).phase, Phase::kCoordinated);
  EXPECT_LE(*ctl.robot(1).t_exit, *ctl.robot(2).t_enter + 1e-9);
  EXPECT_EQ(ctl.robot(2).provisional_phases, 0);
}

// A policy that keeps what it was shown (and orders like cfifo).
class RecordingPolicy final : public PrecedencePolicy {
 public:
  std::string name() const override { return "recording"; }
  std::vector<double> Indices(const CoordinationSnapshot& s) override {
    seen.push_back(s);
    std::vector<double> p;
    for (const auto& r : s.pending) p.push_back(-r.t_arrival);
    return p;
  }
  std::vector<CoordinationSnapshot> seen;
};

TEST_P(ControllerTest, PolicySeesPendingAndScheduledRobotsAndTheSolver) {
  RecordingPolicy policy;
  IntersectionController ctl(geometry_, Config(), *solver_, policy);
  ctl.Admit(PaperRobot(1, 1), 1.0, 1.0, {-7.0, 1.0});
  ctl.Coordinate(1, 6.0);  // robot 1 is scheduled
  ctl.Admit(PaperRobot(2, 3), 7.0, 7.0, {-7.0, 1.0});
  ctl.Admit(PaperRobot(3, 3), 9.0, 9.0, {-7.0, 0.5});
  ctl.Coordinate(2, 12.0);
  ASSERT_EQ(policy.seen.size(), 2u);
  const CoordinationSnapshot& s = policy.seen[1];
  EXPECT_EQ(s.k, 2);
  EXPECT_DOUBLE_EQ(s.t, 12.0);
  ASSERT_EQ(s.pending.size(), 2u);
  EXPECT_EQ(s.pending[0].params.id, 2);  // lane order, front first
  EXPECT_EQ(s.pending[1].params.id, 3);
  EXPECT_GT(s.pending[0].state.x, s.pending[1].state.x);
  ASSERT_EQ(s.scheduled.size(), 1u);
  EXPECT_EQ(s.scheduled[0].params.id, 1);
  EXPECT_EQ(s.scheduled[0].t_exit, ctl.robot(1).t_exit);
  EXPECT_DOUBLE_EQ(s.horizon_s, 30.0);
}

TEST_P(ControllerTest, SequentialOptimizerEvaluatesAnOrderWithoutCommittingIt) {
  // Three robots on conflicting lanes 1 and 3 (lane 1: a leader and its follower).
  auto policy = MakePolicy("cfifo", 1);
  IntersectionController ctl(geometry_, Config(), *solver_, *policy);
  ctl.Admit(PaperRobot(1, 1), 0.3, 0.3, {-7.0, 1.5});
  ctl.Admit(PaperRobot(2, 3), 1.0, 1.0, {-7.0, 1.5});
  ctl.Admit(PaperRobot(3, 1), 2.5, 2.5, {-7.0, 1.0});
  const double t = 6.0;
  auto entry = [&](int id) { return OrderEntry{id, ctl.robot(id).plan.At(t)}; };
  const std::vector<OrderEntry> cfifo = {entry(1), entry(2), entry(3)};
  const std::vector<OrderEntry> other = {entry(2), entry(1), entry(3)};
  const std::vector<double> u2 = ctl.robot(2).plan.u();
  const SequentialOptimizer optimizer = ctl.Optimizer();
  const SequenceOutcome a = optimizer.Evaluate(ctl.World(), t, cfifo);
  const SequenceOutcome b = optimizer.Evaluate(ctl.World(), t, other);
  const SequenceOutcome again = optimizer.Evaluate(ctl.World(), t, cfifo);
  ASSERT_EQ(a.scheduled.size(), 3u) << a.refusal;
  ASSERT_EQ(b.scheduled.size(), 3u) << b.refusal;
  EXPECT_TRUE(a.deferred.empty());
  // Nothing was committed: every robot is still provisional, on its old plan,
  // and the same order evaluates to the same plans.
  for (int id : {1, 2, 3}) EXPECT_EQ(ctl.robot(id).phase, Phase::kProvisional);
  EXPECT_EQ(ctl.robot(2).plan.u(), u2);
  EXPECT_EQ(ctl.counters().solves, 3);  // the three (10) of admission
  for (size_t i = 0; i < 3; ++i) EXPECT_EQ(again.scheduled[i].plan.u(), a.scheduled[i].plan.u());
  // The orders differ: robot 2 first leaves earlier and delays robot 1, and
  // the sum of J tells them apart.
  ASSERT_EQ(a.scheduled[1].id, 2);
  ASSERT_EQ(b.scheduled[0].id, 2);
  EXPECT_LT(b.scheduled[0].t_exit, a.scheduled[1].t_exit);
  EXPECT_GT(b.scheduled[1].t_exit, a.scheduled[0].t_exit);
  EXPECT_NE(a.objective, b.objective);
  // The follower may not cross before its leader.
  EXPECT_THROW(optimizer.Evaluate(ctl.World(), t, {entry(3), entry(1), entry(2)}),
               std::invalid_argument);
  // Coordinate commits exactly what Evaluate gave for cfifo's order.
  const CoordinationStats stats = ctl.Coordinate(1, t);
  EXPECT_EQ(stats.n_scheduled, 3);
  for (const CoordinatedPlan& c : a.scheduled) {
    EXPECT_EQ(ctl.robot(c.id).phase, Phase::kCoordinated);
    EXPECT_EQ(ctl.robot(c.id).plan.u(), c.plan.u()) << "robot " << c.id;
    EXPECT_EQ(ctl.robot(c.id).t_exit, c.t_exit);
  }
}

// A strategy that proposes joint plans: those of Algorithm 2 on its crossing
// order (ids), with robot `swap_from_other`'s plan taken from the order
// `other` instead (a plan made for another order: it must not pass).
class JointPlansStrategy final : public CoordinationStrategy {
 public:
  JointPlansStrategy(std::vector<int> order, std::vector<int> other, int swap_from_other)
      : order_(std::move(order)), other_(std::move(other)), swap_(swap_from_other) {}
  std::string name() const override { return "joint"; }
  CoordinationDecision Decide(const CoordinationSnapshot& s, const SequentialOptimizer& optimizer,
                              const PlanningWorld& world) override {
    auto entries = [&](const std::vector<int>& ids) {
      std::vector<OrderEntry> e;
      for (int id : ids)
        for (const PendingRobot& r : s.pending)
          if (r.params.id == id) e.push_back({id, r.state});
      return e;
    };
    const SequenceOutcome a = optimizer.Evaluate(world, s.t, entries(order_));
    const SequenceOutcome b = optimizer.Evaluate(world, s.t, entries(other_));
    CoordinationDecision d;
    d.joint_plans.emplace();
    for (const CoordinatedPlan& c : a.scheduled) {
      const SequenceOutcome& from = c.id == swap_ ? b : a;
      for (const CoordinatedPlan& f : from.scheduled)
        if (f.id == c.id) d.joint_plans->push_back({c.id, f.plan});
    }
    d.upper_bound = a.objective + 1.0;
    return d;
  }

 private:
  std::vector<int> order_, other_;
  int swap_;
};

TEST_P(ControllerTest, JointPlansAreCommittedOnlyWhenEachPassesItsOwnProblem) {
  // The three robots of the test above: 1 and 3 on lane 1 (3 behind 1), 2 on
  // the conflicting lane 3.
  auto admit = [](IntersectionController& ctl) {
    ctl.Admit(PaperRobot(1, 1), 0.3, 0.3, {-7.0, 1.5});
    ctl.Admit(PaperRobot(2, 3), 1.0, 1.0, {-7.0, 1.5});
    ctl.Admit(PaperRobot(3, 1), 2.5, 2.5, {-7.0, 1.0});
  };
  auto policy = MakePolicy("cfifo", 1);
  IntersectionController reference(geometry_, Config(), *solver_, *policy);
  admit(reference);
  reference.Coordinate(1, 6.0);
  // Algorithm 2's own plans, proposed jointly: committed as they are.
  JointPlansStrategy same({1, 2, 3}, {1, 2, 3}, -1);
  IntersectionController joint(geometry_, Config(), *solver_, same);
  admit(joint);
  const CoordinationStats s = joint.Coordinate(1, 6.0);
  EXPECT_EQ(s.n_scheduled, 3);
  ASSERT_TRUE(s.upper_bound);
  EXPECT_NEAR(*s.upper_bound, s.objective + 1.0, 1e-9);
  for (int id : {1, 2, 3}) {
    EXPECT_EQ(joint.robot(id).phase, Phase::kCoordinated) << id;
    EXPECT_EQ(joint.robot(id).plan.u(), reference.robot(id).plan.u()) << id;
  }
  // Robot 2's plan made for crossing first, beside robot 1's made for crossing
  // first too: both would be inside together. The first to enter passes; the
  // other breaks its minimum wait and is refused, and robot 3 behind it waits.
  JointPlansStrategy clash({1, 2, 3}, {2, 1, 3}, 2);
  IntersectionController bad(geometry_, Config(), *solver_, clash);
  admit(bad);
  const CoordinationStats c = bad.Coordinate(1, 6.0);
  EXPECT_EQ(c.n_scheduled, 1);
  EXPECT_EQ(c.n_deferred, 2);
  int coordinated = 0;
  for (int id : {1, 2}) coordinated += bad.robot(id).phase == Phase::kCoordinated;
  EXPECT_EQ(coordinated, 1);
  const int refused = bad.robot(1).phase == Phase::kProvisional ? 1 : 2;
  EXPECT_EQ(bad.robot(refused).deferral_streak_causes,
            (std::map<std::string, int>{{"joint_plan", 1}}));
  EXPECT_EQ(bad.robot(3).phase, Phase::kProvisional);
  EXPECT_EQ(bad.robot(3).deferral_streak_causes, (std::map<std::string, int>{{"queued", 1}}));
}

INSTANTIATE_TEST_SUITE_P(Solvers, ControllerTest, ::testing::Values("ipopt", "ipm"),
                         [](const auto& info) { return info.param; });

}  // namespace
}  // namespace intman
