// The compiled part of the Python module intman (_intman, docs/design.md §16):
// scenarios, runs and comparisons in-process, the registries. A run goes
// through the same RunConfig, PrepareRun and file outputs as `intman run`
// (src/cli/main.cpp), with the GIL released; the package's Python part
// (python/intman/__init__.py) checks argument types and wraps the results.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <signal.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstring>
#include <exception>
#include <filesystem>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "app/builtin_worlds.hpp"
#include "compare/compare_jobs.hpp"
#include "compare/compare_runner.hpp"
#include "env.hpp"
#include "intman/policy_registry.hpp"
#include "python_policy.hpp"
#include "records.hpp"
#include "run/prepared_run.hpp"
#include "run/run_config.hpp"
#include "run/run_outputs.hpp"
#include "run/world_registry.hpp"
#include "scenario/scenario.hpp"
#include "util/data_paths.hpp"
#include "util/input_error.hpp"
#include "util/interrupt.hpp"
#include "util/output_directory.hpp"

namespace py = pybind11;

namespace intman::python {
namespace {

// A scenario name that is no file, scenario directory or preset.
class ScenarioNotFound : public InputError {
 public:
  using InputError::InputError;
};

// The composition root's worlds, made once.
const WorldRegistry& Worlds() {
  static const WorldRegistry worlds = BuiltinWorlds();
  return worlds;
}

// A scenario as loaded (a preset, a TOML file, a generated scenario
// directory), with the fields Python changed: each change is a `--set
// KEY=VALUE` of the loaded scenario, read and checked as a scenario file is.
class Scenario {
 public:
  static Scenario Load(const std::string& name) {
    std::string path;
    try {
      path = ResolveScenarioPath(name);
    } catch (const InputError& e) {
      std::error_code ec;
      if (!std::filesystem::exists(name, ec)) throw ScenarioNotFound(e.what());
      throw;
    }
    Scenario s;
    s.base_ = LoadScenario(path);
    s.current_ = s.base_;
    return s;
  }
  // Sets the keys together (each replacing an earlier change of it); throws
  // InputError naming the key, and nothing changes.
  void Set(const std::vector<std::pair<std::string, std::string>>& changes) {
    std::vector<ScenarioOverride> sets;
    for (const ScenarioOverride& o : sets_)
      if (std::none_of(changes.begin(), changes.end(),
                       [&](const auto& change) { return change.first == o.key; }))
        sets.push_back(o);
    for (const auto& [key, value] : changes) sets.push_back({key, value});
    current_ = ApplyOverrides(base_, sets);
    sets_ = std::move(sets);
  }
  std::string Json() const { return ScenarioToJson(current_).dump(); }
  std::string Toml() const { return ScenarioToToml(current_); }
  const ScenarioConfig& config() const { return current_; }
  bool operator==(const Scenario& other) const { return current_ == other.current_; }

 private:
  ScenarioConfig base_, current_;
  std::vector<ScenarioOverride> sets_;
};

// A Python error taken out of the interpreter when a signal handler raised
// it, to be raised again once the C++ below has unwound; released if it never
// is. Used, made and destroyed with the GIL held.
class FetchedError {
 public:
  FetchedError() = default;
  FetchedError(const FetchedError&) = delete;
  FetchedError& operator=(const FetchedError&) = delete;
  ~FetchedError() { Clear(); }
  bool empty() const { return type_ == nullptr; }
  // Runs Python's signal handlers; true when one raised (the error is taken).
  bool CheckSignals() {
    if (!empty() || PyErr_CheckSignals() == 0) return false;
    PyErr_Fetch(&type_, &value_, &traceback_);
    return true;
  }
  bool IsKeyboardInterrupt() const {
    return !empty() && PyErr_GivenExceptionMatches(type_, PyExc_KeyboardInterrupt);
  }
  // The error set again as Python's current one.
  void Restore() {
    PyErr_Restore(type_, value_, traceback_);
    type_ = value_ = traceback_ = nullptr;
  }
  void Clear() {
    Py_CLEAR(type_);
    Py_CLEAR(value_);
    Py_CLEAR(traceback_);
  }

 private:
  PyObject *type_ = nullptr, *value_ = nullptr, *traceback_ = nullptr;
};

// Polls Python's signals between the run's steps (a few times a second): a
// KeyboardInterrupt raised by Python's handler stops the run as SIGINT stops
// `intman run`, and is raised again once the run has unwound. Not polled
// while the world starts (the lab's connect): a Ctrl-C then is seen at the
// first step. Made and destroyed with the GIL held.
class PythonSignals final : public RunObserver {
 public:
  explicit PythonSignals(volatile std::sig_atomic_t& flag) : flag_(flag) {}
  PythonSignals(const PythonSignals&) = delete;
  PythonSignals& operator=(const PythonSignals&) = delete;
  void OnStep(const StepSample&) override { Poll(); }
  void OnCoordination(double, const CoordinationStats&) override { Poll(); }
  void Poll() {
    const auto now = std::chrono::steady_clock::now();
    if (now < next_ || flag_) return;
    next_ = now + std::chrono::milliseconds(50);
    py::gil_scoped_acquire gil;
    if (raised_.CheckSignals()) flag_ = SIGINT;
  }
  // With the GIL: the error Python's handler raised, set again (true), or false.
  bool Restore() {
    if (raised_.empty()) return false;
    raised_.Restore();
    return true;
  }
  // With the GIL: as Restore, but a KeyboardInterrupt is raised with `message`.
  bool Restore(const std::string& message) {
    if (!raised_.IsKeyboardInterrupt()) return Restore();
    raised_.Clear();
    PyErr_SetString(PyExc_KeyboardInterrupt, message.c_str());
    return true;
  }

 private:
  volatile std::sig_atomic_t& flag_;
  std::chrono::steady_clock::time_point next_{};
  FetchedError raised_;
};

// SIGINT's and SIGTERM's handlers, put back when it goes out of scope after
// a world's start, which returned or threw (libsumo installs its own over
// Python's).
class SavedHandlers {
 public:
  SavedHandlers() {
    sigaction(SIGINT, nullptr, &int_);
    sigaction(SIGTERM, nullptr, &term_);
  }
  SavedHandlers(const SavedHandlers&) = delete;
  SavedHandlers& operator=(const SavedHandlers&) = delete;
  ~SavedHandlers() {
    sigaction(SIGINT, &int_, nullptr);
    sigaction(SIGTERM, &term_, nullptr);
  }

 private:
  struct sigaction int_ {};
  struct sigaction term_ {};
};

struct RunOutcome {
  RunResult result;
  std::unique_ptr<RunRecords> records;
  std::string target;  // the run directory written, or ""
};

// `intman run` in-process (src/cli/main.cpp: Run): the run directory only
// when config.out names one, the records always.
RunOutcome RunInProcess(const ScenarioConfig& scenario, const RunConfig& config,
                        PythonSignals& signals) {
  NetworkCache networks;
  PreparedRun run =
      PrepareRun(ApplyOverrides(scenario, config.overrides), config, Worlds(), networks);
  const RunConfig& c = run.config;
  if (c.out.empty() && c.save_problems != "none")
    throw InputError(
        "save_problems: only with out= (problems.jsonl is a file of the run directory)");
  std::optional<OutputDirectory> out;
  if (!c.out.empty()) {
    run.world->CheckOutput(c.out);
    out.emplace(c.out, OutputKind::kRun);
  }
  WorldContext context;
  if (out) context.output_dir = out->File("x").parent_path();
  auto records = std::make_unique<RunRecords>();
  std::unique_ptr<Backend> backend;
  {
    const SavedHandlers handlers;
    backend = StartBackend(run, context);
  }
  ScopedShutdown shutdown(*backend);
  ThrowIfInterrupted(c.interrupted);
  std::vector<std::unique_ptr<RunObserver>> outputs;
  if (out) outputs = RunFileOutputs(*out, run.spec);
  std::vector<RunObserver*> observers;
  for (const auto& output : outputs) observers.push_back(output.get());
  observers.push_back(records.get());
  observers.push_back(&signals);
  RunResult result = RunPrepared(run, *backend, observers);
  shutdown.Now();
  if (out) out->Commit();
  return {std::move(result), std::move(records), out ? out->target().string() : ""};
}

// UTF-8 text (a junction id of the network, a lane name) as the code points
// NumPy's str fields hold; a byte that is no UTF-8 is taken as Latin-1.
std::u32string CodePoints(const std::string& text) {
  std::u32string out;
  for (size_t i = 0; i < text.size();) {
    const auto b = static_cast<unsigned char>(text[i]);
    const size_t n = b >= 0xF0 ? 4 : b >= 0xE0 ? 3 : b >= 0xC0 ? 2 : 1;
    char32_t c = n == 1 ? b : b & (0x7F >> n);
    bool ok = n == 1 || i + n <= text.size();
    for (size_t k = 1; ok && k < n; ++k) {
      const auto next = static_cast<unsigned char>(text[i + k]);
      ok = (next & 0xC0) == 0x80;
      c = (c << 6) | (next & 0x3F);
    }
    out.push_back(ok ? c : b);
    i += ok ? n : 1;
  }
  return out;
}

// A table as a NumPy structured array: int64, float64 and str columns.
py::array ToArray(const Table& table) {
  py::list fields;
  for (const Column& c : table.columns) {
    std::string format = c.kind == ColumnKind::kInteger ? "<i8" : "<f8";
    if (c.kind == ColumnKind::kText) {
      size_t width = 1;
      for (const std::string& s : c.texts) width = std::max(width, CodePoints(s).size());
      format = fmt::format("<U{}", width);
    }
    fields.append(py::make_tuple(c.name, format));
  }
  const py::dtype dtype = py::dtype::from_args(fields);
  const size_t rows = table.rows();
  py::array array(dtype, std::vector<py::ssize_t>{static_cast<py::ssize_t>(rows)});
  const auto itemsize = static_cast<size_t>(dtype.itemsize());
  auto* data = static_cast<char*>(array.mutable_data());
  std::memset(data, 0, rows * itemsize);
  const py::dict offsets = dtype.attr("fields");
  for (const Column& c : table.columns) {
    const auto offset = offsets[py::str(c.name)].cast<py::tuple>()[1].cast<size_t>();
    for (size_t i = 0; i < rows; ++i) {
      char* field = data + i * itemsize + offset;
      if (c.kind == ColumnKind::kInteger) {
        std::memcpy(field, &c.integers[i], sizeof(int64_t));
      } else if (c.kind == ColumnKind::kNumber) {
        std::memcpy(field, &c.numbers[i], sizeof(double));
      } else {
        const std::u32string text = CodePoints(c.texts[i]);
        std::memcpy(field, text.data(), 4 * text.size());
      }
    }
  }
  return array;
}

// The worlds' options given as a dict: text (str), number (float) or flag (bool).
WorldOptionValues WorldOptionsOf(const py::dict& given, const std::vector<std::string>& args) {
  const std::vector<WorldOption> known = Worlds().Options();
  WorldOptionValues values;
  for (const WorldOption& o : known)
    if (o.kind == WorldOptionKind::kNumber) values.number[o.name] = o.default_number;
  for (const auto& [key, value] : given) {
    const auto name = py::str(key).cast<std::string>();
    const auto it = std::find_if(known.begin(), known.end(),
                                 [&](const WorldOption& o) { return o.name == name; });
    if (it == known.end()) {
      std::vector<std::string> names;
      for (const WorldOption& o : known) names.push_back(o.name);
      throw InputError(fmt::format("world_options: unknown option '{}' (known: {})", name,
                                   fmt::join(names, ", ")));
    }
    if (it->kind == WorldOptionKind::kText) {
      values.text[name] = value.cast<std::string>();
    } else if (it->kind == WorldOptionKind::kNumber) {
      values.number[name] = value.cast<double>();
    } else if (value.cast<bool>()) {
      values.flags.insert(name);
    }
  }
  values.args = args;
  return values;
}

// Where a run that ended before its end is: "is written to DIR", or, without
// out=, that nothing is.
std::string WrittenTo(const std::string& target) {
  return target.empty() ? "is not written (no out=)" : "is written to " + target;
}

// A run that returned but did not end at its end raises, as `intman run`
// exits non-zero (src/cli/main.cpp: Report): the lab's run ended early
// (docs/design.md §9.6) by an interrupt, KeyboardInterrupt, or by a failure,
// the failure's error, its robots stopped and its record written first; a
// world that ended the run (the lab's e-stop), WorldError. A replay of a
// session that ended early ends there too: a RuntimeWarning. With the GIL.
void RaiseIfEndedEarly(const RunResult& r, const std::string& target, PythonSignals& signals) {
  if (r.ended_early && r.ended_early->signal != 0) {
    const std::string message = fmt::format(
        "interrupted (signal {}) at t = {:.2f} s: every robot was stopped; the run up to there {}",
        r.ended_early->signal, r.end_time_s, WrittenTo(target));
    if (!signals.Restore(message)) PyErr_SetString(PyExc_KeyboardInterrupt, message.c_str());
    throw py::error_already_set();
  }
  if (signals.Restore()) throw py::error_already_set();
  if (r.ended_early && r.ended_early->failure) {
    const std::string message =
        fmt::format("{}; every robot was stopped, and the run up to t = {:.2f} s {}",
                    r.ended_early->reason, r.end_time_s, WrittenTo(target));
    try {
      std::rethrow_exception(r.ended_early->failure);
    } catch (const InputError&) {
      throw InputError(message);
    } catch (const WorldError&) {
      throw WorldError(message);
    } catch (...) {
      throw std::runtime_error("internal error: " + message);
    }
  }
  if (r.ended_early) {
    const std::string message =
        fmt::format("the session ended early at t = {:.2f} s ({}); the replay ends there too",
                    r.end_time_s, r.ended_early->reason);
    if (PyErr_WarnEx(PyExc_RuntimeWarning, message.c_str(), 1) != 0) throw py::error_already_set();
  }
  if (r.ended_by_world)
    throw WorldError(
        fmt::format("{}; the run ended there, and {}", *r.ended_by_world, WrittenTo(target)));
}

// The run's arguments, as `intman run`'s options fill a RunConfig.
struct RunArguments {
  ScenarioOverrides overrides;
  std::string world, solver, fallback_solver, save_problems, out;
  py::dict world_options;
  std::vector<std::string> world_args;
  bool progress = false;
};

py::dict Run(const Scenario& scenario, const RunArguments& a) {
  RunConfig config;
  config.scenario = scenario.config().source_path;
  config.overrides = a.overrides;
  config.world = a.world;
  config.world_options = WorldOptionsOf(a.world_options, a.world_args);
  config.solver = a.solver;
  config.fallback_solver = a.fallback_solver;
  config.save_problems = a.save_problems;
  config.out = a.out;
  config.show_progress = a.progress;
  volatile std::sig_atomic_t interrupted = 0;
  config.interrupted = &interrupted;
  PythonSignals signals(interrupted);
  // A copy: the scenario (a Python object's) is not read without the GIL.
  const ScenarioConfig scenario_config = scenario.config();
  std::optional<RunOutcome> outcome;
  try {
    const py::gil_scoped_release release;
    outcome = RunInProcess(scenario_config, config, signals);
  } catch (...) {
    // Ctrl-C came first: it is what is raised, whatever the run unwound with.
    if (signals.Restore()) throw py::error_already_set();
    throw;
  }
  RaiseIfEndedEarly(outcome->result, outcome->target, signals);
  py::dict d;
  d["summary"] = outcome->result.summary.dump();
  d["robots"] = ToArray(outcome->records->robots);
  d["legs"] = ToArray(outcome->records->legs);
  d["trajectories"] = ToArray(outcome->records->trajectories);
  d["phases"] = ToArray(outcome->records->phases);
  d["collisions"] = ToArray(outcome->records->collisions);
  d["out"] = outcome->target;
  return d;
}

// Worker processes of a comparison (compare_command.cpp: -j): 0 is every core.
int WorkerCount(int jobs) {
  if (jobs < 0) throw InputError(fmt::format("-j {}: at least 1 (0: every core)", jobs));
  if (jobs > kMaxWorkerProcesses)
    throw InputError(fmt::format("-j {}: at most {} worker processes", jobs, kMaxWorkerProcesses));
  return jobs > 0 ? jobs : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
}

struct CompareArguments {
  std::vector<std::string> scenarios, policies;
  std::vector<double> rates;
  int streams = 100;
  std::string first_seed = "1", backend, base, out;
  int jobs = 0;
  bool progress = false;
};

// `intman compare` in-process: its workers are forked from here, and it runs
// on a thread of its own while this one polls Python's signals.
py::dict Compare(const CompareArguments& a) {
  if (a.policies.empty()) throw InputError("--policies: required");
  CompareSettings s;
  s.worlds = &Worlds();
  s.scenarios = ExpandScenarioManifests(a.scenarios);
  s.policies = a.policies;
  s.rates = a.rates;
  s.streams = a.streams;
  s.first_seed = ParseSeedOption(a.first_seed, "--first-seed");
  s.backend = a.backend;
  s.base_policy = a.base;
  const int workers = WorkerCount(a.jobs);
  std::atomic<bool> stop{false}, done{false};
  CompareReport r;
  std::exception_ptr error;
  FetchedError raised;
  {
    const py::gil_scoped_release release;
    std::thread comparison([&] {
      try {
        r = RunComparison(s, a.out, workers, a.progress, stop);
      } catch (...) {
        error = std::current_exception();
      }
      done = true;
    });
    while (!done) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
      const py::gil_scoped_acquire gil;
      if (raised.CheckSignals()) {
        stop = true;
        g_process_interrupted = SIGINT;  // a Python policy's call in a stream ends too
      }
    }
    comparison.join();
    g_process_interrupted = 0;  // the next run of this process goes on
  }
  if (!raised.empty()) {
    raised.Restore();
    throw py::error_already_set();
  }
  if (error) std::rethrow_exception(error);
  py::dict d;
  d["jobs"] = r.jobs;
  d["done_before"] = r.done_before;
  d["ran"] = r.ran;
  d["failed"] = r.failed;
  d["check_violations"] = r.check_violations;
  d["world_collisions"] = r.world_collisions;
  d["interrupted"] = r.interrupted;
  d["wall_s"] = r.wall_s;
  d["plots_problem"] = r.plots_problem ? py::cast(*r.plots_problem) : py::none();
  return d;
}

// For the tests: what a run that ended early at t = 12.5 s with a failure of
// this kind ("input", "world", another) raises; no emulated lab fails on demand.
void RaiseEndedEarlyForTest(const std::string& kind, const std::string& reason,
                            const std::string& target) {
  RunResult r;
  r.end_time_s = 12.5;
  const std::exception_ptr failure = kind == "input" ? std::make_exception_ptr(InputError(reason))
                                     : kind == "world"
                                         ? std::make_exception_ptr(WorldError(reason))
                                         : std::make_exception_ptr(std::logic_error(reason));
  r.ended_early = EarlyEnd{reason, 0, failure};
  volatile std::sig_atomic_t flag = 0;
  PythonSignals signals(flag);
  RaiseIfEndedEarly(r, target, signals);
}

py::list Policies() {
  py::list list;
  const PolicyRegistry registry = BuiltinPolicies();
  for (const PolicyEntry& e : registry.entries()) {
    py::dict d;
    d["name"] = e.name;
    d["description"] = e.description;
    d["parameters"] = e.parameters;
    d["needs_file"] = e.needs_file;
    d["runs_general_policy"] = e.runs_general_policy;
    list.append(d);
  }
  return list;
}

py::list WorldList() {
  py::list list;
  for (const WorldEntry& e : Worlds().entries()) {
    py::dict d;
    d["name"] = e.world_driven() ? e.policy : e.name;  // as `intman worlds` names it
    d["description"] = e.description;
    d["backend"] = e.name;
    d["world_driven"] = e.world_driven();
    d["batch"] = e.batch;
    std::vector<std::string> options;
    for (const WorldOption& o : e.options) options.push_back(o.name);
    d["options"] = options;
    d["takes_args"] = !e.args_label.empty();
    list.append(d);
  }
  return list;
}

void RegisterExceptions(py::module_& m) {
  static py::exception<InputError> input_error(m, "InputError", PyExc_ValueError);
  py::register_exception<WorldError>(m, "WorldError", PyExc_RuntimeError);
  static PyObject* not_found = PyErr_NewException(
      "intman._intman.ScenarioNotFoundError",
      py::make_tuple(input_error, py::handle(PyExc_FileNotFoundError)).release().ptr(), nullptr);
  m.attr("ScenarioNotFoundError") = py::handle(not_found);
  // Tried last registered first: the subclass before InputError.
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const Interrupted& e) {
      PyErr_SetString(
          PyExc_KeyboardInterrupt,
          fmt::format("interrupted (signal {}): nothing is written", e.signal()).c_str());
    } catch (const ScenarioNotFound& e) {
      PyErr_SetString(not_found, e.what());
    } catch (const InputError& e) {
      PyErr_SetString(input_error.ptr(), e.what());
    }
  });
}

}  // namespace
}  // namespace intman::python

PYBIND11_MODULE(_intman, m) {
  using namespace intman::python;
  m.doc() = "IntMan in-process: scenarios, runs, comparisons (see python/README.md)";
  RegisterExceptions(m);
  BindPythonPolicies(m);  // after RegisterExceptions: its error is an InputError
  py::class_<Scenario>(m, "Scenario")
      .def_static("load", &Scenario::Load, py::arg("name"))
      .def("set", &Scenario::Set, py::arg("changes"))
      .def("json", &Scenario::Json)
      .def("toml", &Scenario::Toml)
      .def_property_readonly("source", [](const Scenario& s) { return s.config().source_path; })
      .def("__eq__", [](const Scenario& a, const Scenario& b) { return a == b; })
      .def("copy", [](const Scenario& s) { return s; });
  m.def(
      "run",
      [](const Scenario& scenario, std::optional<std::string> policy,
         std::optional<std::string> seed, std::optional<double> rate, std::string lane_rates,
         std::optional<double> duration, std::optional<double> warmup,
         std::optional<double> plan_step, std::optional<double> sim_step,
         std::optional<double> horizon, std::string world, std::string solver,
         std::string fallback_solver, std::string save_problems, std::string out,
         py::dict world_options, std::vector<std::string> world_args, bool progress) {
        RunArguments a;
        a.overrides = {std::move(policy), rate,     std::move(lane_rates),
                       std::move(seed),   duration, warmup,
                       plan_step,         sim_step, horizon};
        a.world = std::move(world);
        a.solver = std::move(solver);
        a.fallback_solver = std::move(fallback_solver);
        a.save_problems = std::move(save_problems);
        a.out = std::move(out);
        a.world_options = std::move(world_options);
        a.world_args = std::move(world_args);
        a.progress = progress;
        return Run(scenario, a);
      },
      py::arg("scenario"), py::arg("policy"), py::arg("seed"), py::arg("rate"),
      py::arg("lane_rates"), py::arg("duration"), py::arg("warmup"), py::arg("plan_step"),
      py::arg("sim_step"), py::arg("horizon"), py::arg("world"), py::arg("solver"),
      py::arg("fallback_solver"), py::arg("save_problems"), py::arg("out"),
      py::arg("world_options"), py::arg("world_args"), py::arg("progress"));
  m.def(
      "compare",
      [](std::vector<std::string> scenarios, std::vector<std::string> policies,
         std::vector<double> rates, int streams, std::string first_seed, std::string backend,
         std::string base, int jobs, std::string out, bool progress) {
        return Compare({std::move(scenarios), std::move(policies), std::move(rates), streams,
                        std::move(first_seed), std::move(backend), std::move(base), std::move(out),
                        jobs, progress});
      },
      py::arg("scenarios"), py::arg("policies"), py::arg("rates"), py::arg("streams"),
      py::arg("first_seed"), py::arg("backend"), py::arg("base"), py::arg("jobs"), py::arg("out"),
      py::arg("progress"));
  m.def("_raise_ended_early", &RaiseEndedEarlyForTest, py::arg("kind"), py::arg("reason"),
        py::arg("target"));
  m.def("policies", &Policies);
  m.def("worlds", &WorldList);
  BindEnv(m, {[](py::handle s) { return s.cast<const Scenario&>().config(); }, ToArray});
}
