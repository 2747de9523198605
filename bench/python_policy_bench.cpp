// The overhead of a policy written in Python per coordinated phase
// (docs/design.md §16): Indices() on one prepared snapshot of |V_p| = 10
// robots (and 3 of V_s), ttr in C++ against the same index computed by a
// Python function through the python: policy, the interpreter embedded as in
// the intman program. Also a Python policy that only returns the speeds (the
// snapshot's cost and the call's, without NumPy arithmetic).
//   ./build/python/python_policy_bench
#include <pybind11/embed.h>

#include <benchmark/benchmark.h>

#include <memory>
#include <vector>

#include "intman/policy_registry.hpp"
#include "intman/precedence_policy.hpp"
#include "python_policy.hpp"

namespace py = pybind11;

namespace intman {
namespace {

constexpr const char* kPolicies = R"(
import numpy as np

def ttr(snapshot):
    p = snapshot.pending
    return -(-p["x"]) / np.maximum(p["v"], 1e-6)

def speeds(snapshot):
    return snapshot.pending["v"]
)";

// The interpreter, started once for the program, its GIL released as the
// intman program leaves it; the module bench_policies made from kPolicies.
void StartInterpreter() {
  static bool started = [] {
    py::initialize_interpreter(false);
    py::module_ m = py::module_::import("types").attr("ModuleType")("bench_policies");
    py::exec(kPolicies, m.attr("__dict__"));
    py::module_::import("sys").attr("modules")["bench_policies"] = m;
    PyEval_SaveThread();
    return true;
  }();
  (void)started;
}

// Four lanes, 1 and 3 and 2 and 4 conflicting; ten robots of V_p, three of V_s.
struct Phase {
  Geometry geometry;
  CoordinationSnapshot snapshot;
  Phase() {
    std::vector<LaneGeometry> lanes;
    for (int id = 1; id <= 4; ++id) {
      LaneGeometry l;
      l.id = id;
      l.approach_length_m = 12.0;
      l.intersection_length_m = 3.0;
      l.exit_length_m = 6.0;
      l.width_m = 1.0;
      l.conflicts = {id % 2 == 1 ? id + 1 : id - 1};
      lanes.push_back(l);
    }
    geometry = Geometry(lanes);
    snapshot.k = 40;
    snapshot.t = 80.0;
    snapshot.geometry = &geometry;
    snapshot.plan_step_s = 0.2;
    snapshot.horizon_s = 20.0;
    for (int i = 0; i < 10; ++i) {
      PendingRobot r;
      r.params.id = 100 + i;
      r.params.lane = 1 + i % 4;
      r.state = {-11.0 + 1.5 * (i / 4), 0.3 + 0.1 * i};
      r.t_arrival = 70.0 + i;
      snapshot.pending.push_back(r);
    }
    for (int i = 0; i < 3; ++i) {
      ScheduledRobot r;
      r.params.id = 90 + i;
      r.params.lane = 1 + i;
      r.t_exit = 82.0 + i;
      snapshot.scheduled.push_back(r);
    }
  }
};

void Run(benchmark::State& state, PrecedencePolicy& policy, const CoordinationSnapshot& s) {
  for (auto _ : state) benchmark::DoNotOptimize(policy.Indices(s));
  state.SetLabel("|V_p| = 10");
}

void BM_CppTtr(benchmark::State& state) {
  const Phase phase;
  auto policy = MakePolicy("ttr");
  Run(state, *policy, phase.snapshot);
}
BENCHMARK(BM_CppTtr);

void BM_PythonPolicy(benchmark::State& state, const char* spec) {
  StartInterpreter();
  const Phase phase;
  auto policy = python::PythonPolicyEntry().make(PolicySpec::Parse(spec), {});
  Run(state, *policy, phase.snapshot);
}
BENCHMARK_CAPTURE(BM_PythonPolicy, ttr, "python:bench_policies.ttr");
BENCHMARK_CAPTURE(BM_PythonPolicy, speeds, "python:bench_policies.speeds");

}  // namespace
}  // namespace intman

BENCHMARK_MAIN();
