// (9) at a stop line other than the intersection's (TrajectoryProblem::stop_line_m,
// N1 of docs/design.md §18.2), on random instances and both solvers: a
// provisional problem moved along its lane by s (start, leader and stop line
// together) has the same plan moved by s; a coordinated problem that also
// stops before the next junction's line, with (6) in grid form and a minimum
// wait, gets from ipm the plan Ipopt (the reference) gets, and that plan
// keeps x_k + D_h(v_k) <= the line at every node, checked here on its own;
// problems.jsonl keeps the line.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <random>
#include <vector>

#include "instances/problem_io.hpp"
#include "intman/stopping_distance.hpp"
#include "intman/trajectory_problem.hpp"
#include "intman/trajectory_solver.hpp"

namespace intman {
namespace {

struct Rng {
  std::mt19937 engine;
  double operator()(double lo, double hi) {
    return std::uniform_real_distribution<>(lo, hi)(engine);
  }
  unsigned Pick(unsigned n) { return engine() % n; }
};

// A leader of random admissible controls on its own grid from tl, its front
// at xl when the follower's plan starts.
Trajectory RandomLeader(Rng& rng, double tl, double t0, double t_end, double xl_at_t0) {
  const double hl = rng.Pick(2) ? 1.0 : 0.5;
  const int nl = static_cast<int>((t_end - tl) / hl) + 2;
  std::vector<double> times{tl}, u;
  double v = rng(0.0, 1.5);
  const double v0 = v;
  for (int k = 0; k < nl; ++k) {
    const double lo = std::max(-2.0, -v / hl), hi = std::min(2.0, (1.5 - v) / hl);
    u.push_back(rng(lo, hi));
    v = std::clamp(v + hl * u.back(), 0.0, 1.5);
    times.push_back(tl + hl * (k + 1));
  }
  const Trajectory shape = Trajectory::FromControls(times, {0.0, v0}, u);
  return Trajectory::FromControls(times, {xl_at_t0 - shape.At(t0).x, v0}, u);
}

Trajectory Shifted(const Trajectory& t, double s) {
  return Trajectory::FromControls(t.node_times(), {t.x().front() + s, t.v().front()}, t.u());
}

// A leader standing at xl from tl on.
Trajectory StandingLeader(double tl, double t_end, double xl) {
  return Trajectory::FromControls({tl, t_end + 1.0}, {xl, 0.0}, {0.0});
}

// A problem whose start keeps (9) at `line` and (6) behind a leader with
// slack: a quarter of them at rest (a quarter of those right at the line,
// where every step is pinned), a sixth of the leaders standing just before
// the line (the robot's own bound is then the leader's).
TrajectoryProblem RandomProblem(Rng& rng, ProblemKind kind, double line, double x_max = 1e9) {
  TrajectoryProblem p;
  p.kind = kind;
  const double h = rng.Pick(2) ? 1.0 : 0.5;
  const double t0 = h * static_cast<double>(rng.Pick(20)) + (rng.Pick(2) ? rng(0.05, 0.9) : 0.0);
  const double t_end = h * (std::floor(t0 / h + 1e-9) + 4 + rng.Pick(10));
  p.node_times = PlanNodeTimes(t0, t_end, h);
  p.robot.vmax_mps = rng.Pick(2) ? 1.5 : 1.0;
  const bool at_rest = rng.Pick(4) == 0;
  const double v0 = at_rest ? 0.0 : rng(0.0, p.robot.vmax_mps);
  const double room = GridStoppingDistance(v0, h, p.robot.umin_mps2);
  const double gap = at_rest && rng.Pick(4) == 0 ? 0.0 : rng(0.0, 6.0);
  p.start = {std::min(line - room - gap, x_max), v0};
  p.stop_before_intersection = true;
  p.stop_line_m = line;
  p.grid_stopping_step_s = h;
  p.rear_end_check_interval_s = rng.Pick(2) ? 0.1 : 0.0;
  const unsigned leader = rng.Pick(6);
  if (leader == 0) {
    // Standing before the line, the robot behind it with room to move.
    const double xl = std::min(line - 0.05, p.start.x + 0.75 + room + rng(0.3, 2.0));
    if (xl - 0.75 - room >= p.start.x + 0.3)
      p.leaders = {LeaderConstraint{StandingLeader(t0 - 0.5, t_end, xl), 0.75}};
  } else if (leader <= 4) {
    const double need = std::max(0.0, (v0 * v0) / 4.0);
    p.leaders = {LeaderConstraint{
        RandomLeader(rng, t0 - rng(0.0, 1.0), t0, t_end, p.start.x + 0.75 + need + rng(0.3, 4.0)),
        0.75}};
  }
  return p;
}

TEST(StopLine, AProvisionalProblemMovedAlongItsLaneHasThePlanMovedAlong) {
  Rng rng{std::mt19937(20261224)};
  int compared = 0, at_rest = 0;
  for (const char* name : {"ipm", "ipopt"}) {
    const auto solver = MakeSolver(name);
    for (int trial = 0; trial < 60; ++trial) {
      SCOPED_TRACE(testing::Message() << name << " trial " << trial);
      const TrajectoryProblem p = RandomProblem(rng, ProblemKind::kProvisional, 0.0);
      TrajectoryProblem moved = p;
      const double s = rng(1.0, 30.0);
      moved.start.x += s;
      moved.stop_line_m = s;
      if (!p.leaders.empty()) moved.leaders[0].trajectory = Shifted(p.leaders[0].trajectory, s);
      ASSERT_NO_THROW(moved.Validate());
      const SolveResult a = solver->Solve(p), b = solver->Solve(moved);
      ASSERT_EQ(a.ok(), b.ok()) << a.Report() << " / " << b.Report();
      if (!a.ok()) continue;
      ++compared;
      at_rest += p.start.v == 0.0;
      EXPECT_LE(EvaluateConstraints(moved, b.trajectory).max(), 1e-9);
      // J does not change along the lane; the plans agree to the solvers'
      // tolerance (a line misplaced by the offset moves them by centimetres).
      EXPECT_NEAR(b.objective, a.objective, 1e-6 * std::max(1.0, std::abs(a.objective)));
      ASSERT_EQ(a.trajectory.num_steps(), b.trajectory.num_steps());
      for (size_t k = 0; k < a.trajectory.x().size(); ++k) {
        EXPECT_NEAR(b.trajectory.x()[k], a.trajectory.x()[k] + s, 1e-4) << k;
        EXPECT_NEAR(b.trajectory.v()[k], a.trajectory.v()[k], 1e-4) << k;
      }
    }
  }
  EXPECT_GE(compared, 100);
  EXPECT_GE(at_rest, 20);
}

TEST(StopLine, ACoordinatedPlanThatGoesOnStopsBeforeTheNextLineAsIpoptPlansIt) {
  Rng rng{std::mt19937(18022026)};
  const auto ipm = MakeSolver("ipm"), ipopt = MakeSolver("ipopt");
  int compared = 0, crossed = 0, bound = 0;
  for (int trial = 0; trial < 160; ++trial) {
    SCOPED_TRACE(testing::Message() << "trial " << trial);
    // Before this junction's zone (x <= 0), the next junction's stop line
    // 2.5 ... 20 m past this one's.
    TrajectoryProblem p =
        RandomProblem(rng, ProblemKind::kCoordinated, rng(2.5, 20.0), -rng(0.0, 3.0));
    if (rng.Pick(3) != 0) p.min_wait_time = rng(p.node_times.front(), p.node_times.back());
    ASSERT_NO_THROW(p.Validate());
    const SolveResult a = ipm->Solve(p), r = ipopt->Solve(p);
    if (!r.ok() || !a.ok()) {
      EXPECT_EQ(a.ok(), r.ok()) << a.Report() << " / " << r.Report();
      continue;
    }
    ++compared;
    EXPECT_NEAR(a.objective, r.objective, 1e-6 * std::max(1.0, std::abs(r.objective)));
    EXPECT_LE(EvaluateConstraints(p, a.trajectory).max(), 1e-9);
    const Trajectory& plan = a.trajectory;
    double closest = -1e9;
    for (size_t k = 1; k < plan.x().size(); ++k) {
      const double stop = plan.x()[k] + GridStoppingDistance(plan.v()[k], p.grid_stopping_step_s,
                                                             p.robot.umin_mps2);
      EXPECT_LE(stop, p.stop_line_m + 1e-9) << k;
      closest = std::max(closest, stop);
    }
    crossed += plan.x().back() > 0.0;
    bound += closest > p.stop_line_m - 1e-3;
  }
  EXPECT_GE(compared, 100);
  EXPECT_GE(crossed, 20);  // plans that do cross this junction, then stop
  EXPECT_GE(bound, 10);    // plans that the next line holds back
}

TEST(StopLine, ProblemFilesKeepTheLineAndOldFilesHaveNone) {
  Rng rng{std::mt19937(7)};
  const TrajectoryProblem p = RandomProblem(rng, ProblemKind::kCoordinated, 12.5);
  const nlohmann::json j = ProblemToJson(p);
  EXPECT_DOUBLE_EQ(j.at("stop_line_m").get<double>(), 12.5);
  EXPECT_DOUBLE_EQ(ProblemFromJson(j, "test").stop_line_m, 12.5);
  nlohmann::json old = ProblemToJson(RandomProblem(rng, ProblemKind::kProvisional, 0.0));
  EXPECT_FALSE(old.contains("stop_line_m"));
  EXPECT_DOUBLE_EQ(ProblemFromJson(old, "test").stop_line_m, 0.0);
}

}  // namespace
}  // namespace intman
