// One per-robot solve of the trajectory problems (docs/design.md §4.5) with Ipopt:
//   (12) coordinated, T_h = 60 s, behind a leader, with a minimum wait τ inside a step;
//   (10) provisional, T_c = 6 s plus two plan steps, behind a braking leader.
// Run: solver_bench --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "intman/trajectory_problem.hpp"
#include "intman/trajectory_solver.hpp"

namespace intman {
namespace {

// A leader on the 0.1 s grid from t_start: brakes, waits, then accelerates to
// vmax and cruises (a robot that stopped at the line and was then scheduled).
Trajectory MakeLeader(double t_start, double horizon_s, RobotState start, double stop_s,
                      double go_s) {
  const double h = 0.1;
  const int n = static_cast<int>(std::lround(horizon_s / h));
  std::vector<double> t{t_start}, u;
  double v = start.v;
  for (int k = 0; k < n; ++k) {
    const double tk = t_start + h * k;
    double uk = tk < stop_s ? std::max(-1.0, -v / h) : (tk < go_s ? -v / h : 1.0);
    uk = std::clamp(uk, -2.0, std::min(2.0, (1.5 - v) / h));
    u.push_back(uk);
    v = std::clamp(v + h * uk, 0.0, 1.5);
    t.push_back(t_start + h * (k + 1));
  }
  return Trajectory::FromControls(t, start, u);
}

TrajectoryProblem Coordinated(double h) {
  TrajectoryProblem p;
  p.kind = ProblemKind::kCoordinated;
  p.start = {-6.8, 1.2};
  p.node_times = PlanNodeTimes(12.0, 72.0, h);  // T_h = 60 s from kT_c = 12 s
  p.leaders = {LeaderConstraint{MakeLeader(11.0, 70.0, {-4.5, 1.3}, 13.0, 15.0), 0.75}};
  p.min_wait_time = 19.37;            // strictly inside a plan step for h = 0.1 and 1.0
  p.rear_end_check_interval_s = 0.1;  // the simulation step
  return p;
}

TrajectoryProblem Provisional(double h) {
  TrajectoryProblem p;
  p.kind = ProblemKind::kProvisional;
  p.stop_before_intersection = true;
  p.grid_stopping_step_s = h;  // as the controller poses (10)
  p.start = {-7.0, 1.0};
  // From arrival (off-grid) to the next coordination instant plus two plan steps.
  p.node_times = PlanNodeTimes(6.05, 12.0 + 2 * h, h);
  p.leaders = {LeaderConstraint{MakeLeader(5.0, 12.0, {-4.0, 1.2}, 30.0, 30.0), 0.75}};
  p.rear_end_check_interval_s = 0.1;
  return p;
}

void RunSolve(benchmark::State& state, const TrajectoryProblem& problem,
              const std::string& solver_name = "ipopt") {
  const std::unique_ptr<TrajectorySolver> solver = MakeSolver(solver_name);
  int iterations = 0;
  for (auto _ : state) {
    const SolveResult r = solver->Solve(problem);
    if (!r.ok()) {
      state.SkipWithError(r.Report().c_str());
      break;
    }
    iterations = r.iterations;
    benchmark::DoNotOptimize(r.objective);
  }
  state.counters["steps"] = problem.num_steps();
  state.counters["iters"] = iterations;
}

void BM_Coordinated12(benchmark::State& state) {
  RunSolve(state, Coordinated(static_cast<double>(state.range(0)) / 10.0));
}
// (12) with (6) at the plan nodes only: the size of the problem without the
// simulation-step checks (which a coarse plan step needs, see the tests).
void BM_Coordinated12NodesOnly(benchmark::State& state) {
  TrajectoryProblem p = Coordinated(static_cast<double>(state.range(0)) / 10.0);
  p.rear_end_check_interval_s = 0.0;
  RunSolve(state, p);
}
void BM_Provisional10(benchmark::State& state) {
  RunSolve(state, Provisional(static_cast<double>(state.range(0)) / 10.0));
}

void BM_Coordinated12Ipm(benchmark::State& state) {
  RunSolve(state, Coordinated(static_cast<double>(state.range(0)) / 10.0), "ipm");
}
void BM_Provisional10Ipm(benchmark::State& state) {
  RunSolve(state, Provisional(static_cast<double>(state.range(0)) / 10.0), "ipm");
}
BENCHMARK(BM_Coordinated12Ipm)->ArgName("h_ds")->Arg(10)->Arg(1)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Provisional10Ipm)->ArgName("h_ds")->Arg(10)->Arg(1)->Unit(benchmark::kMicrosecond);

// The argument is the plan step h in tenths of a second.
BENCHMARK(BM_Coordinated12)->ArgName("h_ds")->Arg(10)->Arg(1)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Coordinated12NodesOnly)->ArgName("h_ds")->Arg(10)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Provisional10)->ArgName("h_ds")->Arg(10)->Arg(1)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace intman

BENCHMARK_MAIN();
