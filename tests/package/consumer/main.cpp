// Solves problem (12) for a robot alone on a free lane with the installed library.
#include <intman/trajectory_problem.hpp>
#include <intman/trajectory_solver.hpp>

#include <cmath>
#include <cstdio>

int main() {
  intman::TrajectoryProblem p;
  p.kind = intman::ProblemKind::kCoordinated;
  p.robot.id = 1;
  p.robot.lane = 1;
  p.start = {-7.0, 0.0};
  p.node_times = intman::PlanNodeTimes(0.0, 10.0, 1.0);
  const auto result = intman::MakeIpoptSolver()->Solve(p);
  // On a 1 s grid the fastest start is u_0 = 1.5 m/s^2 (vmax after one step, 0.75 m),
  // then cruising for 9 s: x(10) = -7 + 0.75 + 13.5.
  const double expected = -7.0 + 0.75 + 13.5;
  std::printf("%s x_N = %.9f (expected %.9f)\n", result.Report().c_str(),
              result.trajectory.x().back(), expected);
  return result.ok() && std::abs(result.trajectory.x().back() - expected) < 1e-6 ? 0 : 1;
}
