// NetworkCoordinator (docs/design.md §18.3) on square grids of 1, 4, 9, 25 and
// 100 junctions at one demand per entry lane, every robot executing its plan
// (tests/support/network_grid.hpp): each junction sees four streams whatever
// the grid's size, so a coordinator whose junctions look only at their own
// robots and their approaches' leaders costs the same per junction-step on
// every grid. Counters: wall time per simulated second and per junction-step
// (a step is 0.1 s), robots admitted and the most in the network at once.
#include <benchmark/benchmark.h>

#include <chrono>

#include "network_grid.hpp"

namespace intman {
namespace {

using namespace intman::testing;

void BM_GridRun(benchmark::State& state) {
  const GridShape shape{static_cast<int>(state.range(0)), static_cast<int>(state.range(0))};
  Demand demand;
  const double rate = state.range(1) / 1000.0;  // per entry lane [1/s]
  demand.east_per_s = demand.west_per_s = demand.north_per_s = demand.south_per_s = rate;
  demand.until_s = 240.0;
  const double simulated_s = demand.until_s;
  const std::vector<Arrival> arrivals = Arrivals(shape, demand, 1);
  RunResult run;
  double wall_s = 0.0;
  for (auto _ : state) {
    Grid grid(shape, "ttr");
    const auto start = std::chrono::steady_clock::now();
    run = grid.Run(arrivals, simulated_s, /*keep_samples=*/false);
    wall_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    benchmark::DoNotOptimize(run.max_in_network);
  }
  const double runs = static_cast<double>(state.iterations());
  const double steps = simulated_s / kDt;
  state.counters["junctions"] = shape.junctions();
  state.counters["robots"] = static_cast<double>(run.entered.size());
  state.counters["still_in"] = run.still_in;
  state.counters["most_in_network"] = run.max_in_network;
  state.counters["wall_ms_per_sim_s"] = 1e3 * wall_s / runs / simulated_s;
  state.counters["us_per_junction_step"] = 1e6 * wall_s / runs / (steps * shape.junctions());
  state.counters["x_real_time"] = simulated_s * runs / wall_s;
}
// Grid side (1, 2, 3, 5, 10) x demand per entry lane in 1/1000 s (0.08: light;
// 0.2: with 10 x 10, more than 1,000 robots in the network at once).
BENCHMARK(BM_GridRun)
    ->ArgsProduct({{1, 2, 3, 5, 10}, {80, 200}})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);

}  // namespace
}  // namespace intman

BENCHMARK_MAIN();
