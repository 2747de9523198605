// The real-time solver (ipm) beyond the cases every solver passes
// (ipopt_solver_test.cpp runs those for both): bitwise determinism, and the
// instances of real streams on which the two solvers once disagreed.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <random>
#include <string>

#include <nlohmann/json.hpp>

#include "fixtures.hpp"
#include "instances/problem_io.hpp"
#include "instances/solver_comparison.hpp"
#include "intman/trajectory_problem.hpp"
#include "intman/trajectory_solver.hpp"

namespace intman {
namespace {

std::vector<TrajectoryProblem> LoadProblems(const std::string& path) {
  std::ifstream in(path);
  EXPECT_TRUE(in) << path;
  std::vector<TrajectoryProblem> out;
  std::string line;
  while (std::getline(in, line))
    out.push_back(ProblemFromJson(nlohmann::json::parse(line).at("problem"), path));
  return out;
}

// (12) behind a leader that waits and then leaves (the fixture's).
TrajectoryProblem Coordinated(double h) { return testing::BehindAWaitingLeader(h); }

TEST(InteriorPointSolver, SameProblemGivesBitwiseTheSamePlan) {
  for (double h : {1.0, 0.1}) {
    const TrajectoryProblem p = Coordinated(h);
    const SolveResult first = MakeInteriorPointSolver()->Solve(p);
    ASSERT_TRUE(first.ok()) << first.Report();
    const auto solver = MakeInteriorPointSolver();
    for (int i = 0; i < 3; ++i) {
      const SolveResult again = solver->Solve(p);
      ASSERT_TRUE(again.ok());
      ASSERT_EQ(again.trajectory.u().size(), first.trajectory.u().size());
      EXPECT_EQ(std::memcmp(again.trajectory.u().data(), first.trajectory.u().data(),
                            first.trajectory.u().size() * sizeof(double)),
                0)
          << "h = " << h;
      EXPECT_EQ(again.iterations, first.iterations);
    }
  }
}

TEST(InteriorPointSolver, HonoursTheOptimalityTolerance) {
  // A looser optimality_tolerance stops the iteration earlier, near the same
  // optimum (it once was ignored).
  for (double h : {1.0, 0.1}) {
    SCOPED_TRACE(::testing::Message() << "h " << h);
    const TrajectoryProblem p = Coordinated(h);
    SolverOptions loose;
    loose.optimality_tolerance = 1e-4;
    const SolveResult tight = MakeInteriorPointSolver()->Solve(p);
    const SolveResult rough = MakeInteriorPointSolver(loose)->Solve(p);
    ASSERT_TRUE(tight.ok()) << tight.Report();
    ASSERT_TRUE(rough.ok()) << rough.Report();
    EXPECT_LT(rough.iterations, tight.iterations);
    EXPECT_NEAR(rough.objective, tight.objective, 1e-3 * std::abs(tight.objective));
  }
}

TEST(InteriorPointSolver, AgreesWithIpoptBehindAWaitingLeaderAndAtTheStopLine) {
  // 17 instances from real streams: robots at rest (up to 3e-11 m/s) right behind
  // a waiting leader or at the stop line, where the feasible set has no interior
  // in the first steps. Before such steps were taken out of the problem, Ipopt
  // failed or stopped short on all of them and ipm failed on some.
  const auto problems =
      LoadProblems(std::string(INTMAN_SOURCE_DIR) + "/tests/data/pinned_instances.jsonl");
  ASSERT_EQ(problems.size(), 17u);
  const auto ipopt = MakeIpoptSolver();
  const auto ipm = MakeInteriorPointSolver();
  for (size_t i = 0; i < problems.size(); ++i) {
    SCOPED_TRACE("instance " + std::to_string(i + 1));
    const SolverComparison c = CompareSolvers(problems[i], *ipopt, *ipm);
    ASSERT_TRUE(c.both_optimal()) << c.reference.Report() << " | " << c.candidate.Report();
    EXPECT_LE(c.objective_rel_diff, 1e-6);
    EXPECT_LE(c.candidate_violation, 1e-9);
    EXPECT_TRUE(c.Agrees());
  }
}

// ReachBound (trajectory_problem.hpp) lets the controller skip problems whose
// robot cannot leave the intersection in time, so it must bound x_N of every
// optimal plan; on a free lane it is the optimum itself.
TEST(InteriorPointSolver, ReachBoundHoldsForEveryOptimalPlan) {
  const auto solver = MakeInteriorPointSolver();
  std::mt19937 rng(20261213);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  int solved = 0, kept_out = 0, bound_by_leader = 0;
  for (int i = 0; i < 300; ++i) {
    SCOPED_TRACE("instance " + std::to_string(i));
    TrajectoryProblem p = Coordinated(1.0);
    p.start = {-7.0 + 6.5 * uni(rng), 1.5 * uni(rng)};
    const double t0 = p.node_times.front(), tn = p.node_times.back();
    const double which = uni(rng);  // no wait, an early one or one close to t_N
    p.min_wait_time.reset();
    if (which > 1.0 / 3)
      p.min_wait_time = which < 2.0 / 3 ? t0 + 5.0 * uni(rng) : tn - 4.0 * uni(rng);
    if (uni(rng) < 0.3) p.leaders.clear();
    if (!p.leaders.empty()) {
      // Shift the leader's plan back in time (it must still start by t_0).
      const Trajectory& lead = p.leaders[0].trajectory;
      const double shift = -10.0 * uni(rng);
      std::vector<double> nodes = lead.node_times();
      for (double& t : nodes) t += shift;
      p.leaders[0].trajectory =
          Trajectory::FromControls(nodes, {lead.x().front(), lead.v().front()}, lead.u());
      if (p.leaders[0].trajectory.At(t0).x - p.leaders[0].length_m < p.start.x + 0.5) continue;
    }
    const SolveResult r = solver->Solve(p);
    if (!r.ok()) continue;
    ++solved;
    const double bound = ReachBound(p);
    EXPECT_LE(r.trajectory.x().back(), bound + 1e-9);
    if (bound < 2.8 + p.robot.length_m) ++kept_out;  // cannot leave an intersection 2.8 m long
    if (!p.leaders.empty() && bound == p.leaders[0].trajectory.At(tn).x - p.leaders[0].length_m)
      ++bound_by_leader;
  }
  EXPECT_GE(solved, 150);
  EXPECT_GE(kept_out, 10);
  EXPECT_GE(bound_by_leader, 10);

  // Free lane, no wait: the optimum accelerates to vmax and cruises. The bound
  // reaches vmax after (vmax - v0) / umax in continuous time; the plan, with one
  // acceleration per step, only by the end of its first step, and covers
  // (vmax - v0) (h - (vmax - v0) / umax) / 2 less.
  TrajectoryProblem free = Coordinated(1.0);
  free.leaders.clear();
  free.min_wait_time.reset();
  const SolveResult r = solver->Solve(free);
  ASSERT_TRUE(r.ok()) << r.Report();
  const double dv = free.robot.vmax_mps - free.start.v;
  EXPECT_NEAR(r.trajectory.x().back(),
              ReachBound(free) - dv * (1.0 - dv / free.robot.umax_mps2) / 2, 1e-6);
}

// Past its last row a plan has only the bounds (3) and the terminal speed bound
// left; ipm solves up to the point where the tail no longer depends on the head
// and follows the greatest speeds after it (FindFreeTail). The plan must be the
// one Ipopt finds on the whole problem, ending at the terminal speed bound.
TEST(InteriorPointSolver, FreeTailIsTheOptimumOfTheWholeProblem) {
  const auto ipopt = MakeIpoptSolver();
  const auto ipm = MakeInteriorPointSolver();
  for (double h : {1.0, 0.1}) {
    SCOPED_TRACE(::testing::Message() << "h " << h);
    TrajectoryProblem p = Coordinated(h);
    p.leaders.clear();  // no rows of (6): only the wait near the start
    p.min_wait_time = p.node_times.front() + 3.25;
    p.terminal_speed_max_mps = 0.4;  // the tail ends braking to it
    const SolverComparison c = CompareSolvers(p, *ipopt, *ipm);
    ASSERT_TRUE(c.both_optimal()) << c.reference.Report() << " | " << c.candidate.Report();
    EXPECT_LE(c.objective_rel_diff, 1e-8);
    EXPECT_LE(c.candidate_violation, 1e-9);
    EXPECT_LE(c.max_x_diff_m, 1e-5);
    EXPECT_NEAR(c.candidate.trajectory.v().back(), 0.4 - p.safety_margin_m, 1e-7);
    EXPECT_NEAR(c.candidate.trajectory.v()[c.candidate.trajectory.v().size() / 2], p.robot.vmax_mps,
                1e-7);  // cruising in the middle of the tail
  }
}

TEST(InteriorPointSolver, ConvergesWhereTheReducedGradientOnceHovered) {
  // From a real stream (sim-2, h = 1 s, 117 steps): past a gap of 1e-14 the
  // reduced gradient of this instance hovered between 1e-8 and 3e-6 instead of
  // vanishing. With the barrier floor the gap stays where the Newton systems
  // are well conditioned, and the iteration converges on the plain tests.
  const auto problems =
      LoadProblems(std::string(INTMAN_SOURCE_DIR) + "/tests/data/stalled_reduced_gradient.jsonl");
  ASSERT_EQ(problems.size(), 1u);
  const SolverComparison c =
      CompareSolvers(problems[0], *MakeIpoptSolver(), *MakeInteriorPointSolver());
  ASSERT_TRUE(c.both_optimal()) << c.reference.Report() << " | " << c.candidate.Report();
  EXPECT_LE(c.objective_rel_diff, 1e-6);
  EXPECT_LE(c.candidate_violation, 1e-9);
}

TEST(InteriorPointSolver, ConvergesWhereTheGapOnceRanBelowTheBarrierFloor) {
  // Four coordinated problems from streams never used for tuning (issue 17:
  // cdt 0.3 seed 108, fcfs 0.3 seed 120 and random 0.3 seed 116 of the
  // 900-stream campaign; the held-out set's seed 5000s). The centring let the
  // gap fall to 1e-20 while the reduced gradient was at 1e-8 .. 1e-4; the
  // Newton systems were then too ill-conditioned to shrink it, and ipm ran to
  // its iteration limit (on one it wandered from f = -1.54 to +1.56) where
  // Ipopt is optimal. With the floor on the barrier target each converges in a
  // few dozen iterations and agrees with Ipopt.
  const auto problems =
      LoadProblems(std::string(INTMAN_SOURCE_DIR) + "/tests/data/barrier_floor_instances.jsonl");
  ASSERT_EQ(problems.size(), 4u);
  const auto ipopt = MakeIpoptSolver();
  const auto ipm = MakeInteriorPointSolver();
  for (const auto& p : problems) {
    const SolverComparison c = CompareSolvers(p, *ipopt, *ipm);
    ASSERT_TRUE(c.both_optimal()) << "robot " << p.robot.id << ": " << c.reference.Report() << " | "
                                  << c.candidate.Report();
    EXPECT_LE(c.objective_rel_diff, 1e-6) << "robot " << p.robot.id;
    EXPECT_LE(c.candidate_violation, 1e-9) << "robot " << p.robot.id;
    EXPECT_LT(c.candidate.iterations, 200) << "robot " << p.robot.id;
  }
}

TEST(InteriorPointSolver, SolvesARobotAtRestAtItsMinimumWait) {
  // From a stream never used for tuning (sim-2, cfifo, 0.3 robots/lane/s, seed
  // 101): robot 73 at rest 4.1e-11 m past its tightened minimum-wait point
  // (x = -9.9958e-8 m, margin 1e-7 m), its leader gone, in 7 coordinated phases
  // in a row. x never decreases, so the tightened row x(τ) <= -margin alone
  // was infeasible by that rounding: ipm's multipliers grew without bound until
  // the gap overflowed (NaN), Ipopt called 2 infeasible and failed on 2. The
  // robot waits at rest until τ (PinnedSteps), and what is left has no row but
  // the bounds, whose optimum is the greatest speeds.
  const auto problems =
      LoadProblems(std::string(INTMAN_SOURCE_DIR) + "/tests/data/at_rest_at_the_min_wait.jsonl");
  ASSERT_EQ(problems.size(), 7u);
  const auto ipopt = MakeIpoptSolver();
  const auto ipm = MakeInteriorPointSolver();
  for (size_t i = 0; i < problems.size(); ++i) {
    SCOPED_TRACE("instance " + std::to_string(i + 1));
    const SolverComparison c = CompareSolvers(problems[i], *ipopt, *ipm);
    ASSERT_TRUE(c.both_optimal()) << c.reference.Report() << " | " << c.candidate.Report();
    EXPECT_LE(c.objective_rel_diff, 1e-6);
    EXPECT_LE(c.candidate_violation, 1e-9);
    EXPECT_TRUE(c.Agrees());
    // It does not move before τ, and leaves at full speed after it.
    const Trajectory& plan = c.candidate.trajectory;
    EXPECT_LE(plan.At(*problems[i].min_wait_time).x, 0.0);
    EXPECT_GT(c.candidate.objective, 3.0);
  }
}

TEST(InteriorPointSolver, ReportsInfeasibleOnlyWithAProof) {
  // 0.1 m before the line at 1.5 m/s: braking at umin stops 0.46 m past it, so
  // no plan waits there until τ. ipm's iteration cannot converge; its diverging
  // multipliers give a dual certificate (grid braking from the start, the least
  // x(t) of every plan, would prove it too), and the message says which.
  TrajectoryProblem p = Coordinated(1.0);
  p.leaders.clear();
  p.start = {-0.1, 1.5};
  p.min_wait_time = p.node_times.front() + 2.0;
  const SolveResult r = MakeInteriorPointSolver()->Solve(p);
  EXPECT_EQ(r.status, SolveStatus::kInfeasible) << r.Report();
  EXPECT_NE(r.message.find("dual certificate"), std::string::npos) << r.message;
  EXPECT_TRUE(r.trajectory.empty());
  // Robot 73's problems (above) are infeasible by 4.1e-11 m once tightened, but
  // the robot is held at rest there (PinnedSteps, within the margin) before any
  // iteration runs, and what is left is solved.
}

TEST(InteriorPointSolver, ProvesInfeasibilityWhereIpoptDetectsIt) {
  // Four problems from the streams of the solver before issue 17 (cfifo 0.3
  // seeds 106 and 111, random 0.3 seed 117, ttr 0.3 seed 122) that Ipopt calls
  // infeasible and on which ipm once ended in a NaN or the iteration limit. Once
  // tightened they are infeasible by 1e-12 to 1e-9 m: the dual certificate and
  // grid braking, both evaluated in extended precision against a bound on
  // their own rounding, prove it.
  const auto problems =
      LoadProblems(std::string(INTMAN_SOURCE_DIR) + "/tests/data/barely_infeasible.jsonl");
  ASSERT_EQ(problems.size(), 4u);
  const auto ipopt = MakeIpoptSolver();
  const auto ipm = MakeInteriorPointSolver();
  for (const auto& p : problems) {
    SCOPED_TRACE(::testing::Message() << "robot " << p.robot.id << " at " << p.node_times.front());
    const SolveResult r = ipm->Solve(p);
    EXPECT_EQ(r.status, SolveStatus::kInfeasible) << r.Report();
    EXPECT_TRUE(r.message.find("dual certificate") != std::string::npos ||
                r.message.find("braking at umin") != std::string::npos)
        << r.message;
    EXPECT_TRUE(r.trajectory.empty());
    EXPECT_EQ(ipopt->Solve(p).status, SolveStatus::kInfeasible);
    // The proofs are not vacuous: with the margin eased by 1e-9 m both solvers
    // find the same optimum, and ipm's plan meets every constraint.
    TrajectoryProblem eased = p;
    eased.safety_margin_m -= 1e-9;
    const SolverComparison c = CompareSolvers(eased, *ipopt, *ipm);
    ASSERT_TRUE(c.both_optimal()) << c.reference.Report() << " | " << c.candidate.Report();
    EXPECT_TRUE(c.Agrees());
  }
}

TEST(InteriorPointSolver, DecidesFeasibilityToItsPrimalTolerance) {
  // At 1.5 m/s with h = 1 s, grid braking (u_0 = -1.5 m/s^2, the least x(t) of
  // every plan) stops 0.75 m on; the minimum wait wants x <= -margin until τ.
  // Started 2e-10 m too close, the problem has no plan: proven. 1e-10 m
  // farther, it has exactly one, braking, and ipm finds it. 1e-11 m too close,
  // braking meets the row to within ipm's primal tolerance (1e-10 m): optimal,
  // as any plan that meets the rows to that tolerance is, and safe untightened.
  for (const double gap_m : {2e-10, -1e-10, 1e-11}) {
    SCOPED_TRACE(::testing::Message() << "start " << gap_m << " m past the last feasible one");
    TrajectoryProblem p = Coordinated(1.0);
    p.leaders.clear();
    p.start = {-0.75 - p.safety_margin_m + gap_m, 1.5};
    p.min_wait_time = p.node_times.front() + 5.5;
    const SolveResult r = MakeInteriorPointSolver()->Solve(p);
    if (gap_m > 1e-10) {
      EXPECT_EQ(r.status, SolveStatus::kInfeasible) << r.Report();
      EXPECT_TRUE(r.trajectory.empty());
    } else {
      ASSERT_TRUE(r.ok()) << r.Report();
      EXPECT_LE(r.trajectory.At(*p.min_wait_time).x, -p.safety_margin_m + 1e-10);
      EXPECT_EQ(EvaluateConstraints(p, r.trajectory).max(), 0.0);
    }
  }
}

TEST(InteriorPointSolver, ProvesInfeasibilityWithADualCertificate) {
  // Six problems from the streams of the solver before issue 17 (cdt 0.1 seed
  // 114, cfifo 0.05 seed 112 (two), ttr 0.05 seed 105, 0.1 seed 114, 0.2 seed
  // 107): infeasible by 1e-11 to 7e-11 m, far too little for grid braking to
  // show. ipm's multipliers then grow without bound (the gap overflowed to NaN
  // after 250 to 740 iterations); their direction is a Farkas certificate,
  // checked once the gap passes 1e6, whose bound over the box of u proves that
  // every plan breaks the rows. Ipopt calls 3 of them infeasible and fails on
  // the other 3; neither solver may return a plan.
  const auto problems =
      LoadProblems(std::string(INTMAN_SOURCE_DIR) + "/tests/data/certified_infeasible.jsonl");
  ASSERT_EQ(problems.size(), 6u);
  const auto ipopt = MakeIpoptSolver();
  for (const auto& p : problems) {
    SCOPED_TRACE(::testing::Message() << "robot " << p.robot.id << " at " << p.node_times.front());
    const SolveResult r = MakeInteriorPointSolver()->Solve(p);
    EXPECT_EQ(r.status, SolveStatus::kInfeasible) << r.Report();
    EXPECT_NE(r.message.find("dual certificate"), std::string::npos) << r.message;
    EXPECT_LT(r.iterations, 100);
    EXPECT_TRUE(r.trajectory.empty());
    EXPECT_FALSE(ipopt->Solve(p).ok());
  }
}

TEST(InteriorPointSolver, WithNoRowButTheBoundsGivesTheGreatestSpeeds) {
  // Free lane, no wait, a terminal speed bound: nothing but the bounds (3) is
  // left, solved without an iteration. The plan accelerates to vmax, cruises,
  // and brakes at umin onto the terminal bound; it matches Ipopt.
  for (double h : {1.0, 0.1}) {
    SCOPED_TRACE(::testing::Message() << "h " << h);
    TrajectoryProblem p = Coordinated(h);
    p.leaders.clear();
    p.min_wait_time.reset();
    p.terminal_speed_max_mps = 0.2;
    const SolverComparison c = CompareSolvers(p, *MakeIpoptSolver(), *MakeInteriorPointSolver());
    ASSERT_TRUE(c.both_optimal()) << c.reference.Report() << " | " << c.candidate.Report();
    EXPECT_EQ(c.candidate.iterations, 0);
    EXPECT_LE(c.objective_rel_diff, 1e-8);
    EXPECT_LE(c.candidate_violation, 1e-9);
    EXPECT_NEAR(c.candidate.trajectory.v().back(), 0.2 - p.safety_margin_m, 1e-9);
    // A terminal bound that braking at umin from the start cannot reach:
    // infeasible, with the proof in the message.
    TrajectoryProblem q = p;
    q.start.v = 1.5;
    q.node_times = {12.0, 12.5};  // 0.75 s are needed to stop from 1.5 m/s
    q.terminal_speed_max_mps = 0.0;
    const SolveResult r = MakeInteriorPointSolver()->Solve(q);
    EXPECT_EQ(r.status, SolveStatus::kInfeasible) << r.Report();
    EXPECT_NE(r.message.find("terminal speed bound"), std::string::npos);
  }
}
}  // namespace
}  // namespace intman

namespace intman {
namespace {

TEST(InteriorPointSolver, SolvesTheInstanceIpoptCallsInfeasible) {
  // From a real stream (sim-2, seed 11): a follower creeping at 9e-10 m/s, 8e-9 m
  // inside its tightened rear-end limit behind a leader creeping at 9e-9 m/s.
  // Ipopt reports Infeasible_Problem_Detected; a feasible plan exists, and ipm's
  // meets every constraint (checked by EvaluateConstraints, which shares no code
  // with either solver's rows).
  const auto problems =
      LoadProblems(std::string(INTMAN_SOURCE_DIR) + "/tests/data/ipopt_false_infeasible.jsonl");
  ASSERT_EQ(problems.size(), 1u);
  const SolveResult r = MakeInteriorPointSolver()->Solve(problems[0]);
  ASSERT_TRUE(r.ok()) << r.Report();
  EXPECT_LE(EvaluateConstraints(problems[0], r.trajectory).max(), 1e-9);
  EXPECT_GT(r.objective, 1.0);  // it does get going once its leader does
}

}  // namespace
}  // namespace intman
