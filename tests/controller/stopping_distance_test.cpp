// The grid stopping distance D_h(v) and the recursive feasibility it buys for
// the provisional problem (10) on a coarse plan grid.
#include "intman/stopping_distance.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "intman/trajectory_problem.hpp"
#include "intman/trajectory_solver.hpp"

namespace intman {
namespace {

// Grid braking u = max(umin, -v/h) simulated step by step until rest.
double SimulatedGridBraking(double v, double h, double umin) {
  double x = 0.0;
  while (v > 0) {
    const double u = std::max(umin, -v / h);
    x += v * h + 0.5 * u * h * h;
    v += u * h;
    if (v < 1e-15) v = 0.0;
  }
  return x;
}

TEST(StoppingDistance, GridDistanceIsTheSimulatedGridBrakingDistance) {
  for (double h : {1.0, 0.5, 0.1}) {
    for (int i = 0; i <= 300; ++i) {
      const double v = 3.0 * i / 300.0;
      EXPECT_NEAR(GridStoppingDistance(v, h, -2.0), SimulatedGridBraking(v, h, -2.0), 1e-12)
          << "v = " << v << " h = " << h;
      // Never shorter than the continuous stop, longer by at most |umin| h^2 / 8.
      EXPECT_GE(GridStoppingDistance(v, h, -2.0), StoppingDistance(v, -2.0) - 1e-15);
      EXPECT_LE(GridStoppingDistance(v, h, -2.0),
                StoppingDistance(v, -2.0) + 2.0 * h * h / 8 + 1e-15);
    }
  }
  // At h = 1 s and 1.5 m/s: 0.75 m against 0.5625 m in continuous time.
  EXPECT_DOUBLE_EQ(GridStoppingDistance(1.5, 1.0, -2.0), 0.75);
}

TEST(StoppingDistance, AffinePiecesReproduceTheDistanceUpToVmax) {
  for (double h : {1.0, 0.3, 0.1}) {
    const auto pieces = GridStoppingPieces(1.5, h, -2.0);
    for (int i = 0; i <= 150; ++i) {
      const double v = 1.5 * i / 150.0;
      double best = -1e300;
      for (const auto& p : pieces) best = std::max(best, p.slope * v + p.offset);
      EXPECT_NEAR(best, GridStoppingDistance(v, h, -2.0), 1e-12) << "v = " << v << " h = " << h;
    }
  }
  EXPECT_EQ(GridStoppingPieces(1.5, 1.0, -2.0).size(), 1u);  // linear: D = v h / 2
}

TEST(StoppingDistance, ShortFirstStepThenGrid) {
  // Braking over a 0.3 s step first, then 1 s steps, from 1.2 m/s.
  const double d = GridBrakingDistance(1.2, {0.3}, 1.0, -2.0);
  // First step at umin: v 1.2 -> 0.6, x += 0.36 - 0.09 = 0.27; then D_1(0.6) = 0.3.
  EXPECT_NEAR(d, 0.27 + 0.3, 1e-12);
}

TrajectoryProblem Provisional(RobotState start, double t0, double t_end, double h) {
  TrajectoryProblem p;
  p.kind = ProblemKind::kProvisional;
  p.robot.id = 1;
  p.robot.lane = 1;
  p.start = start;
  p.node_times = PlanNodeTimes(t0, t_end, h);
  p.stop_before_intersection = true;
  p.grid_stopping_step_s = h;
  return p;
}

TEST(StoppingDistance, ContinuousStopLineCanBeInfeasibleOnACoarseGrid) {
  // x = -0.6 m at 1.5 m/s satisfies v^2/(2|umin|) = 0.5625 <= 0.6, but no plan on
  // a 1 s grid stops before x = 0; with D_h the state is simply not reachable.
  auto solver = MakeIpoptSolver();
  TrajectoryProblem p = Provisional({-0.6, 1.5}, 0.0, 6.0, 1.0);
  p.grid_stopping_step_s = 0.0;
  EXPECT_FALSE(solver->Solve(p).ok());
}

TEST(StoppingDistance, ChainedProvisionalPlansStayFeasibleAtCoarseSteps) {
  // Recursive feasibility: each provisional plan starts from the previous
  // plan's end state, with random arrival states satisfying x + D_h(v) <= 0.
  auto solver = MakeIpoptSolver();
  std::mt19937_64 rng(20261213);
  auto uniform = [&](double a, double b) {
    return a + (b - a) * static_cast<double>(rng() >> 11) * 0x1.0p-53;
  };
  for (double h : {1.0, 0.5}) {
    for (int trial = 0; trial < 8; ++trial) {
      const double v0 = uniform(0.0, 1.5);
      const double x0 = -uniform(GridStoppingDistance(v0, h, -2.0), 7.0);
      double t = uniform(0.0, 5.9);
      RobotState s{x0, v0};
      for (int phase = 0; phase < 4; ++phase) {
        const double t_end = (std::floor(t / 6.0 + 1e-9) + 1.0) * 6.0;
        const auto r = solver->Solve(Provisional(s, t, t_end, h));
        ASSERT_TRUE(r.ok()) << "h " << h << " trial " << trial << " phase " << phase << ": "
                            << r.Report();
        s = r.trajectory.At(t_end);
        EXPECT_LE(s.x + GridStoppingDistance(s.v, h, -2.0), 1e-9);
        t = t_end;
      }
    }
  }
}

}  // namespace
}  // namespace intman
