// Sim-2 streams run one after the other in one process through the prepared
// run (prepared_run.hpp), as a harness of many streams would: seeds 1, 2, ...,
// kinematic backend, the scenario's own policy, rate and duration. With the
// run's files (the work of `intman run`) and with no observer at all. Compare
// with the time of one `intman run` process for the same stream.
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <filesystem>

#include "app/builtin_worlds.hpp"
#include "run/prepared_run.hpp"
#include "run/run_outputs.hpp"
#include "util/data_paths.hpp"
#include "util/output_directory.hpp"

namespace intman {
namespace {

void BM_Sim2Stream(benchmark::State& state) {
  const bool files = state.range(0) != 0;
  const ScenarioConfig base = LoadScenario(ResolveScenarioPath("sim-2"));
  NetworkCache networks;
  const WorldRegistry worlds = BuiltinWorlds();
  const std::filesystem::path scratch = std::filesystem::temp_directory_path() /
                                        ("intman_in_process_bench_" + std::to_string(::getpid()));
  uint64_t seed = 0;
  for (auto _ : state) {
    ScenarioConfig sc = base;
    sc.seed = ++seed;
    RunConfig config;
    config.world = "kinematic";
    PreparedRun run = PrepareRun(sc, config, worlds, networks);
    RunResult r;
    if (files) {
      OutputDirectory out((scratch / std::to_string(seed)).string(), OutputKind::kRun);
      const auto outputs = RunFileOutputs(out, run.spec);
      std::vector<RunObserver*> observers;
      for (const auto& o : outputs) observers.push_back(o.get());
      r = Execute(run, observers);
    } else {
      r = Execute(run, {});
    }
    benchmark::DoNotOptimize(r.metrics.objective);
    state.counters["robots"] = r.robots_admitted;
  }
  std::error_code ec;
  std::filesystem::remove_all(scratch, ec);  // made above: only this program's files
  state.counters["streams"] = static_cast<double>(seed);
}
BENCHMARK(BM_Sim2Stream)->Arg(1)->Arg(0)->Iterations(100)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace intman

BENCHMARK_MAIN();
