// Both solvers on the same saved instances of problems (10) and (12) from real
// streams (tests/data/solver_instances.tar.xz, see tests/data/README.md).
// Each benchmark solves its instance set once per iteration and reports the
// median per-instance (per-robot) solve time over all solves as median_us.
// Run:
//   tar -xJf tests/data/solver_instances.tar.xz -C build
//   INTMAN_INSTANCES=build/solver_instances.jsonl build/bench/instances_bench
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "instances/problem_io.hpp"
#include "intman/trajectory_problem.hpp"
#include "intman/trajectory_solver.hpp"

namespace intman {
namespace {

struct InstanceSet {
  std::vector<TrajectoryProblem> coordinated[2];  // [h = 1.0, h = 0.1], T_h = 60 s
  std::vector<TrajectoryProblem> provisional[2];
};

const InstanceSet& Instances() {
  static const InstanceSet set = [] {
    InstanceSet s;
    const char* path = std::getenv("INTMAN_INSTANCES");
    std::ifstream in(path ? path : "build/solver_instances.jsonl");
    if (!in) {
      std::cerr << "instances_bench: set INTMAN_INSTANCES to an extracted solver_instances.jsonl\n";
      return s;
    }
    std::string line;
    int n = 0;
    while (std::getline(in, line)) {
      const auto j = nlohmann::json::parse(line);
      TrajectoryProblem p = ProblemFromJson(j.at("problem"), "line " + std::to_string(++n));
      const auto& t = p.node_times;
      const double h = t[t.size() - 1] - t[t.size() - 2];
      const int which = std::abs(h - 1.0) < 1e-9 ? 0 : std::abs(h - 0.1) < 1e-9 ? 1 : -1;
      if (which < 0) continue;
      if (p.kind == ProblemKind::kCoordinated) {
        // (12) with T_h = 60 s: FCFS's extended horizons are left out.
        if (p.horizon_s() > 60.0 + 1e-9 || p.horizon_s() < 60.0 - h - 1e-9) continue;
        s.coordinated[which].push_back(std::move(p));
      } else {
        s.provisional[which].push_back(std::move(p));
      }
    }
    return s;
  }();
  return set;
}

// Every `stride`-th instance up to `count`, the same for both solvers.
std::vector<const TrajectoryProblem*> Pick(const std::vector<TrajectoryProblem>& all,
                                           size_t count) {
  std::vector<const TrajectoryProblem*> out;
  if (all.empty()) return out;
  const size_t stride = std::max<size_t>(1, all.size() / count);
  for (size_t i = 0; i < all.size() && out.size() < count; i += stride) out.push_back(&all[i]);
  return out;
}

void SolveSet(benchmark::State& state, const std::string& solver_name, bool coordinated, int which,
              size_t count) {
  const InstanceSet& set = Instances();
  const auto picked = Pick(coordinated ? set.coordinated[which] : set.provisional[which], count);
  if (picked.empty()) {
    state.SkipWithError("no instances (set INTMAN_INSTANCES)");
    return;
  }
  const auto solver = MakeSolver(solver_name);
  std::vector<double> times_us;
  size_t failed = 0, steps = 0;
  for (auto _ : state) {
    for (const TrajectoryProblem* p : picked) {
      const auto begin = std::chrono::steady_clock::now();
      const SolveResult r = solver->Solve(*p);
      const auto end = std::chrono::steady_clock::now();
      times_us.push_back(std::chrono::duration<double, std::micro>(end - begin).count());
      benchmark::DoNotOptimize(r.objective);
      failed += r.ok() ? 0 : 1;
      steps += static_cast<size_t>(p->num_steps());
    }
  }
  std::sort(times_us.begin(), times_us.end());
  state.counters["instances"] = static_cast<double>(picked.size());
  state.counters["median_us"] = times_us[times_us.size() / 2];
  state.counters["p90_us"] = times_us[times_us.size() * 9 / 10];
  state.counters["mean_steps"] = static_cast<double>(steps) / static_cast<double>(times_us.size());
  state.counters["not_optimal"] = static_cast<double>(failed);
}

// Arguments: solver (0 ipm, 1 ipopt), kind (0 (12), 1 (10)), plan step (0 1.0 s, 1 0.1 s).
void BM_SavedInstances(benchmark::State& state) {
  const std::string solver = state.range(0) == 0 ? "ipm" : "ipopt";
  const int which = static_cast<int>(state.range(2));
  SolveSet(state, solver, state.range(1) == 0, which, which == 0 ? 200 : 40);
}
BENCHMARK(BM_SavedInstances)
    ->ArgNames({"ipopt", "provisional", "h01"})
    ->ArgsProduct({{0, 1}, {0, 1}, {0, 1}})
    ->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace intman

BENCHMARK_MAIN();
