#include "python_policy.hpp"

// pybind11 first: it includes Python.h, which must come before the standard headers.
#include <pybind11/embed.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <csignal>
#include <cstring>
#include <mutex>
#include <thread>
#include <vector>

#include <fmt/format.h>

#include "intman/robot_features.hpp"
#include "util/interrupt.hpp"

namespace py = pybind11;

namespace intman::python {

PythonPolicyError::PythonPolicyError(const std::string& message, Kind kind, _object* cause)
    : InputError(message), kind_(kind), cause_(cause, [](_object* o) {
        if (!o || !Py_IsInitialized()) return;  // at exit: left to the interpreter
        const PyGILState_STATE gil = PyGILState_Ensure();
        Py_DECREF(o);
        PyGILState_Release(gil);
      }) {}

namespace {

constexpr double kDefaultTimeoutS = 10.0;

// Text on one line (a Python message may hold several).
std::string OneLine(std::string text) {
  for (char& c : text)
    if (c == '\n' || c == '\r' || c == '\t') c = ' ';
  return text;
}

// The Python error now set, taken: "TypeName: message", and the exception
// (a new reference) in `cause`.
std::string TakeError(PyObject** cause) {
  PyObject *type = nullptr, *value = nullptr, *traceback = nullptr;
  PyErr_Fetch(&type, &value, &traceback);
  PyErr_NormalizeException(&type, &value, &traceback);
  if (value && traceback) PyException_SetTraceback(value, traceback);
  std::string text = type ? reinterpret_cast<PyTypeObject*>(type)->tp_name : "error";
  if (value) {
    PyObject* str = PyObject_Str(value);
    const char* utf8 = str ? PyUnicode_AsUTF8(str) : nullptr;
    if (utf8 && *utf8) text += std::string(": ") + utf8;
    Py_XDECREF(str);
    PyErr_Clear();
  }
  Py_XDECREF(type);
  Py_XDECREF(traceback);
  *cause = value;
  return OneLine(text);
}

// Starts the interpreter of the intman program at its first python policy
// (the module runs in one already): Python's signal handlers left out, so
// that SIGINT stays intman's (docs/design.md §15); the current directory
// first on sys.path; the GIL released again, each phase takes it.
void EnsureInterpreter() {
  static std::once_flag once;
  if (Py_IsInitialized()) return;
  std::call_once(once, [] {
    py::initialize_interpreter(/*init_signal_handlers=*/false, 0, nullptr,
                               /*add_program_dir_to_path=*/false);
    py::module_::import("sys").attr("path").attr("insert")(0, "");
    PyEval_SaveThread();
  });
}

// The objects given from Python by label (RegisterPolicyObject); a dict
// that lives as long as the interpreter.
PyObject* ObjectTable() {
  static PyObject* table = PyDict_New();
  return table;
}

// ---- the snapshot's arrays (docs/design.md §16) ----

struct PendingRow {  // the dtype PendingDtype describes, field by field
  int64_t id, lane;
  double x, v, priority, vmax, umax, length, t_arrival;
  int64_t provisional_phases;
  double min_wait;
};
struct ScheduledRow {
  int64_t id, lane;
  double x, v, priority, t_exit;
};
static_assert(sizeof(PendingRow) == 11 * 8 && sizeof(ScheduledRow) == 6 * 8);

py::dtype Dtype(std::initializer_list<std::pair<const char*, const char*>> fields) {
  py::list list;
  for (const auto& [name, format] : fields) list.append(py::make_tuple(name, format));
  return py::dtype::from_args(list);
}

// Made once per interpreter (the program has one, never finalized).
struct SnapshotTypes {
  py::dtype pending = Dtype({{"id", "<i8"},
                             {"lane", "<i8"},
                             {"x", "<f8"},
                             {"v", "<f8"},
                             {"priority", "<f8"},
                             {"vmax", "<f8"},
                             {"umax", "<f8"},
                             {"length", "<f8"},
                             {"t_arrival", "<f8"},
                             {"provisional_phases", "<i8"},
                             {"min_wait", "<f8"}});
  py::dtype scheduled = Dtype({{"id", "<i8"},
                               {"lane", "<i8"},
                               {"x", "<f8"},
                               {"v", "<f8"},
                               {"priority", "<f8"},
                               {"t_exit", "<f8"}});
  PyTypeObject* snapshot = nullptr;
  PyTypeObject* geometry = nullptr;
};

PyTypeObject* StructType(PyStructSequence_Desc* desc) {
  PyTypeObject* type = PyStructSequence_NewType(desc);
  if (!type) throw py::error_already_set();
  return type;
}

const SnapshotTypes& Types() {
  static PyStructSequence_Field snapshot_fields[] = {
      {"k", "coordination index"},
      {"t", "kT_c [s]"},
      {"plan_step_s", "h [s]"},
      {"horizon_s", "T_h [s]"},
      {"pending", "V_p(k): structured array, one row per robot"},
      {"features", "raw features of Remark 6, (n, 10) float64"},
      {"scheduled", "V_s(k) still in the RoI: structured array"},
      {"geometry", "the intersection (made once per run)"},
      {nullptr, nullptr}};
  static PyStructSequence_Field geometry_fields[] = {
      {"lane_ids", "lane ids (int64)"},
      {"approach_length_m", "d(l) per lane"},
      {"intersection_length_m", "w(l) per lane"},
      {"exit_length_m", "e(l) per lane"},
      {"conflicts", "(lanes, lanes) bool: c(i, j), indexed as lane_ids"},
      {nullptr, nullptr}};
  static PyStructSequence_Desc snapshot_desc{
      "intman.Snapshot", "A coordinated phase, as a Python policy sees it", snapshot_fields, 8};
  static PyStructSequence_Desc geometry_desc{"intman.Geometry", "The intersection of a run",
                                             geometry_fields, 5};
  static const SnapshotTypes* types = [] {
    auto* t = new SnapshotTypes;  // lives as long as the interpreter
    t->snapshot = StructType(&snapshot_desc);
    t->geometry = StructType(&geometry_desc);
    return t;
  }();
  return *types;
}

// An array of `rows` rows of `dtype`, read-only once `fill` wrote its data.
template <typename Fill>
py::array ReadOnlyArray(const py::dtype& dtype, std::vector<py::ssize_t> shape, Fill fill) {
  py::array array(dtype, std::move(shape));
  fill(array.mutable_data());
  py::detail::array_proxy(array.ptr())->flags &= ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_;
  return array;
}

py::object MakeGeometry(const Geometry& g) {
  const auto n = static_cast<py::ssize_t>(g.num_lanes());
  const auto& lanes = g.lanes();
  auto per_lane = [&](auto value) {
    return ReadOnlyArray(py::dtype::of<double>(), {n}, [&](void* data) {
      for (py::ssize_t i = 0; i < n; ++i) static_cast<double*>(data)[i] = value(lanes[i]);
    });
  };
  py::object geometry = py::reinterpret_steal<py::object>(PyStructSequence_New(Types().geometry));
  PyStructSequence_SetItem(geometry.ptr(), 0,
                           ReadOnlyArray(py::dtype::of<int64_t>(), {n},
                                         [&](void* data) {
                                           for (py::ssize_t i = 0; i < n; ++i)
                                             static_cast<int64_t*>(data)[i] = lanes[i].id;
                                         })
                               .release()
                               .ptr());
  PyStructSequence_SetItem(
      geometry.ptr(), 1,
      per_lane([](const LaneGeometry& l) { return l.approach_length_m; }).release().ptr());
  PyStructSequence_SetItem(
      geometry.ptr(), 2,
      per_lane([](const LaneGeometry& l) { return l.intersection_length_m; }).release().ptr());
  PyStructSequence_SetItem(
      geometry.ptr(), 3,
      per_lane([](const LaneGeometry& l) { return l.exit_length_m; }).release().ptr());
  PyStructSequence_SetItem(geometry.ptr(), 4,
                           ReadOnlyArray(py::dtype::of<bool>(), {n, n},
                                         [&](void* data) {
                                           auto* c = static_cast<bool*>(data);
                                           for (py::ssize_t i = 0; i < n; ++i)
                                             for (py::ssize_t j = 0; j < n; ++j)
                                               c[i * n + j] = g.Conflict(lanes[i].id, lanes[j].id);
                                         })
                               .release()
                               .ptr());
  return geometry;
}

py::array PendingArray(const CoordinationSnapshot& s, const std::vector<FeatureVector>& features) {
  const auto n = static_cast<py::ssize_t>(s.pending.size());
  return ReadOnlyArray(Types().pending, {n}, [&](void* data) {
    auto* rows = static_cast<PendingRow*>(data);
    for (py::ssize_t i = 0; i < n; ++i) {
      const PendingRobot& r = s.pending[static_cast<size_t>(i)];
      rows[i] = {r.params.id,
                 r.params.lane,
                 r.state.x,
                 r.state.v,
                 r.params.priority,
                 r.params.vmax_mps,
                 r.params.umax_mps2,
                 r.params.length_m,
                 r.t_arrival,
                 r.provisional_phases,
                 features[static_cast<size_t>(i)][7]};
    }
  });
}

py::array ScheduledArray(const CoordinationSnapshot& s) {
  const auto n = static_cast<py::ssize_t>(s.scheduled.size());
  return ReadOnlyArray(Types().scheduled, {n}, [&](void* data) {
    auto* rows = static_cast<ScheduledRow*>(data);
    for (py::ssize_t i = 0; i < n; ++i) {
      const ScheduledRobot& r = s.scheduled[static_cast<size_t>(i)];
      const bool planned = r.plan && !r.plan->empty() && s.t >= r.plan->start_time();
      const RobotState at = planned ? r.plan->At(s.t) : RobotState{NAN, NAN};
      rows[i] = {r.params.id, r.params.lane, at.x, at.v, r.params.priority, r.t_exit.value_or(NAN)};
    }
  });
}

py::array FeatureArray(const std::vector<FeatureVector>& features) {
  const auto n = static_cast<py::ssize_t>(features.size());
  return ReadOnlyArray(py::dtype::of<double>(), {n, kFeatureCount}, [&](void* data) {
    if (n > 0) std::memcpy(data, features.data(), features.size() * sizeof(FeatureVector));
  });
}

// ---- the per-call limit ----

// With the GIL: the exception a call that went on past its TimeoutError
// gets (the module's intman.PolicyTimeout), made once.
PyObject* PolicyTimeout() {
  static PyObject* type = [] {
    PyObject* t = PyErr_NewExceptionWithDoc(
        "intman.PolicyTimeout",
        "Raised again in a Python policy still running after its TimeoutError "
        "(a BaseException, which `except Exception` does not catch).",
        PyExc_BaseException, nullptr);
    if (!t) PyErr_Clear();
    return t;
  }();
  return type ? type : PyExc_SystemExit;
}

// Ends a Python call that runs past its limit: a thread that looks a few
// times per limit (at least every 100 ms), and when a call is still running
// past it, takes the GIL (which the looping Python code gives up every few
// milliseconds) and raises TimeoutError inside it (PyThreadState_SetAsyncExc),
// then, at each later look while it still runs, PolicyTimeout (not an
// Exception: a policy that catches TimeoutError or Exception and goes on is
// stopped too); KeyboardInterrupt at every look while an interrupt flag is
// set (the program's SIGINT, which Python's handlers do not see there, or the
// process's, util/interrupt.hpp). Code blocked in C (time.sleep, a lock) gets
// it only when it returns. A call costs two atomic stores and a clock
// reading, no wake-up.
class Watchdog {
 public:
  Watchdog(double timeout_s, const volatile std::sig_atomic_t* interrupted)
      : timeout_(std::chrono::duration_cast<std::chrono::steady_clock::duration>(
            std::chrono::duration<double>(timeout_s))),
        poll_(std::clamp(timeout_ / 10,
                         std::chrono::steady_clock::duration(std::chrono::milliseconds(5)),
                         std::chrono::steady_clock::duration(std::chrono::milliseconds(100)))),
        interrupted_(interrupted) {}
  Watchdog(const Watchdog&) = delete;
  Watchdog& operator=(const Watchdog&) = delete;
  // Without the GIL (the thread may be waiting for it).
  ~Watchdog() {
    if (!thread_.joinable()) return;
    {
      const std::lock_guard lock(mutex_);
      stop_ = true;
    }
    wake_.notify_one();
    thread_.join();
  }
  // With the GIL, just before the call.
  void Begin() {
    if (!thread_.joinable()) thread_ = std::thread([this] { Watch(); });
    caller_ = PyThread_get_thread_ident();
    started_ = std::chrono::steady_clock::now().time_since_epoch().count();
    call_.fetch_add(1);
    in_call_ = true;
  }
  // With the GIL, just after it: whether it ran past the limit (a
  // TimeoutError not yet raised is withdrawn).
  bool End() {
    in_call_ = false;
    if (!fired_) return false;
    fired_ = false;
    PyThreadState_SetAsyncExc(caller_, nullptr);
    return timed_out_.exchange(false);
  }

 private:
  void Watch() {
    std::unique_lock lock(mutex_);
    while (!stop_) {
      wake_.wait_for(lock, poll_);
      if (stop_ || !in_call_) continue;
      const uint64_t call = call_;
      const auto since = std::chrono::steady_clock::now().time_since_epoch().count() - started_;
      const bool interrupt = (interrupted_ && *interrupted_) || g_process_interrupted;
      if (!interrupt && std::chrono::steady_clock::duration(since) < timeout_) continue;
      lock.unlock();
      const PyGILState_STATE gil = PyGILState_Ensure();
      if (in_call_ && call_ == call) {  // the same call, still running: again at every look
        const bool again = fired_.exchange(true);
        if (!interrupt) timed_out_ = true;
        PyThreadState_SetAsyncExc(caller_, interrupt ? PyExc_KeyboardInterrupt
                                           : again   ? PolicyTimeout()
                                                     : PyExc_TimeoutError);
      }
      PyGILState_Release(gil);
      lock.lock();
    }
  }

  const std::chrono::steady_clock::duration timeout_, poll_;
  const volatile std::sig_atomic_t* interrupted_;
  std::atomic<bool> in_call_{false}, fired_{false}, timed_out_{false};
  std::atomic<uint64_t> call_{0};
  std::atomic<std::chrono::steady_clock::rep> started_{0};
  std::atomic<unsigned long> caller_{0};
  std::mutex mutex_;
  std::condition_variable wake_;
  bool stop_ = false;
  std::thread thread_;
};

// ---- the policy ----

class PythonPolicy final : public PrecedencePolicy {
 public:
  // With the GIL.
  PythonPolicy(std::string label, py::object target, double timeout_s,
               const volatile std::sig_atomic_t* interrupted)
      : label_(std::move(label)),
        timeout_s_(timeout_s),
        target_(std::move(target)),
        interrupted_(interrupted),
        watchdog_(std::make_unique<Watchdog>(timeout_s, interrupted)) {}
  PythonPolicy(const PythonPolicy&) = delete;
  PythonPolicy& operator=(const PythonPolicy&) = delete;
  ~PythonPolicy() override {
    // Its thread may wait for the GIL: joined without it.
    if (PyGILState_Check()) {
      const py::gil_scoped_release release;
      watchdog_.reset();
    } else {
      watchdog_.reset();
    }
    const py::gil_scoped_acquire gil;
    target_ = py::object();
    geometry_ = py::object();
  }
  std::string name() const override { return label_; }
  std::vector<double> Indices(const CoordinationSnapshot& s) override;

 private:
  py::object Snapshot(const CoordinationSnapshot& s);
  std::vector<double> Checked(const CoordinationSnapshot& s, py::handle result) const;
  [[noreturn]] void Fail(const CoordinationSnapshot& s, const std::string& what,
                         PythonPolicyError::Kind kind, PyObject* cause = nullptr) const {
    throw PythonPolicyError(
        fmt::format("policy '{}' at phase k = {}, t = {:g} s: {}", label_, s.k, s.t, what), kind,
        cause);
  }

  std::string label_;
  double timeout_s_;
  py::object target_;  // the callable, or the object's precedence method
  py::object geometry_;
  const Geometry* geometry_of_ = nullptr;
  const volatile std::sig_atomic_t* interrupted_;
  std::unique_ptr<Watchdog> watchdog_;
};

py::object PythonPolicy::Snapshot(const CoordinationSnapshot& s) {
  const SnapshotTypes& types = Types();
  if (s.geometry != geometry_of_ || !geometry_) {
    geometry_ = s.geometry ? MakeGeometry(*s.geometry) : py::none();
    geometry_of_ = s.geometry;
  }
  const std::vector<FeatureVector> features = RobotFeatures(s);
  py::object snapshot = py::reinterpret_steal<py::object>(PyStructSequence_New(types.snapshot));
  if (!snapshot) throw py::error_already_set();
  PyObject* o = snapshot.ptr();
  PyStructSequence_SetItem(o, 0, PyLong_FromLong(s.k));
  PyStructSequence_SetItem(o, 1, PyFloat_FromDouble(s.t));
  PyStructSequence_SetItem(o, 2, PyFloat_FromDouble(s.plan_step_s));
  PyStructSequence_SetItem(o, 3, PyFloat_FromDouble(s.horizon_s));
  PyStructSequence_SetItem(o, 4, PendingArray(s, features).release().ptr());
  PyStructSequence_SetItem(o, 5, FeatureArray(features).release().ptr());
  PyStructSequence_SetItem(o, 6, ScheduledArray(s).release().ptr());
  PyStructSequence_SetItem(o, 7, geometry_.inc_ref().ptr());
  return snapshot;
}

std::vector<double> PythonPolicy::Indices(const CoordinationSnapshot& s) {
  const py::gil_scoped_acquire gil;
  const py::object snapshot = Snapshot(s);
  watchdog_->Begin();
  PyObject* result = PyObject_CallOneArg(target_.ptr(), snapshot.ptr());
  const bool timed_out = watchdog_->End();
  const auto returned = py::reinterpret_steal<py::object>(result);
  if (!result || timed_out) {
    PyObject* cause = nullptr;
    const bool interrupt = !result && PyErr_ExceptionMatches(PyExc_KeyboardInterrupt);
    const std::string error = result ? "" : TakeError(&cause);
    if (interrupt) {  // Ctrl-C (the module's, or the program's flag): the run stops
      Py_XDECREF(cause);
      throw Interrupted(interrupted_ && *interrupted_ ? static_cast<int>(*interrupted_)
                        : g_process_interrupted       ? static_cast<int>(g_process_interrupted)
                                                      : SIGINT);
    }
    if (timed_out)
      Fail(s, fmt::format("took longer than timeout_s = {:g} s", timeout_s_),
           PythonPolicyError::Kind::kValue, cause);
    Fail(s, "raised " + error, PythonPolicyError::Kind::kValue, cause);
  }
  return Checked(s, returned);
}

std::vector<double> PythonPolicy::Checked(const CoordinationSnapshot& s, py::handle result) const {
  const size_t n = s.pending.size();
  const std::string type_name = Py_TYPE(result.ptr())->tp_name;
  std::vector<double> indices;
  if (py::isinstance<py::array>(result)) {
    const auto array = py::reinterpret_borrow<py::array>(result);
    const char kind = array.dtype().kind();
    if (array.ndim() != 1 || (kind != 'f' && kind != 'i' && kind != 'u' && kind != 'b'))
      Fail(s,
           fmt::format("returned an array of {} dimension(s) and dtype {}, not a 1-D array of "
                       "numbers",
                       array.ndim(), py::str(array.dtype()).cast<std::string>()),
           PythonPolicyError::Kind::kType);
    const auto values = py::array_t<double, py::array::forcecast>::ensure(result);
    indices.assign(values.data(), values.data() + values.size());
  } else {
    if (PyUnicode_Check(result.ptr()) || PyBytes_Check(result.ptr()) ||
        PyDict_Check(result.ptr()) || !PySequence_Check(result.ptr()))
      Fail(s, fmt::format("returned a '{}', not a sequence of numbers", type_name),
           PythonPolicyError::Kind::kType);
    const auto seq = py::reinterpret_steal<py::object>(PySequence_Fast(result.ptr(), ""));
    if (!seq) {
      PyErr_Clear();
      Fail(s, fmt::format("returned a '{}', not a sequence of numbers", type_name),
           PythonPolicyError::Kind::kType);
    }
    const Py_ssize_t size = PySequence_Fast_GET_SIZE(seq.ptr());
    PyObject** items = PySequence_Fast_ITEMS(seq.ptr());
    for (Py_ssize_t i = 0; i < size; ++i) {
      const bool number = PyFloat_Check(items[i]) || PyLong_Check(items[i]) ||
                          (!PyUnicode_Check(items[i]) && PyNumber_Check(items[i]));
      const double value = number ? PyFloat_AsDouble(items[i]) : -1.0;
      if (number && value == -1.0 && PyErr_ExceptionMatches(PyExc_OverflowError)) {
        PyErr_Clear();  // an int past 1.8e308
        Fail(s,
             fmt::format("returned a '{}' at {} that overflows a double",
                         Py_TYPE(items[i])->tp_name, i),
             PythonPolicyError::Kind::kValue);
      }
      if (!number || (value == -1.0 && PyErr_Occurred())) {
        PyErr_Clear();
        Fail(s, fmt::format("returned a '{}' at {}, not a number", Py_TYPE(items[i])->tp_name, i),
             PythonPolicyError::Kind::kType);
      }
      indices.push_back(value);
    }
  }
  if (indices.size() != n)
    Fail(s, fmt::format("returned {} indices for the {} robots of V_p", indices.size(), n),
         PythonPolicyError::Kind::kValue);
  for (size_t i = 0; i < n; ++i)
    if (!std::isfinite(indices[i]))
      Fail(s,
           fmt::format("index {} (robot {}) is {}: every index must be finite", i,
                       s.pending[i].params.id, indices[i]),
           PythonPolicyError::Kind::kValue);
  return indices;
}

// ---- making it from a spec ----

double TimeoutParameter(const PolicySpec& spec, const std::string& label) {
  const auto it = spec.parameters.find("timeout_s");
  if (it == spec.parameters.end()) return kDefaultTimeoutS;
  char* end = nullptr;
  const double value = std::strtod(it->second.c_str(), &end);
  if (it->second.empty() || *end != '\0' || !std::isfinite(value) || value <= 0 || value > 1e6)
    throw std::invalid_argument(
        fmt::format("policy '{}': timeout_s={}: must be a number of seconds > 0 (at most 1e6)",
                    label, it->second));
  return value;
}

// What a spec's path names: an object given from Python, or MODULE.NAME imported.
py::object Lookup(const std::string& path, const std::string& label) {
  auto fail = [&](const std::string& what, PythonPolicyError::Kind kind, PyObject* cause) {
    throw PythonPolicyError(fmt::format("policy '{}': {}", label, what), kind, cause);
  };
  if (PyObject* given = PyDict_GetItemString(ObjectTable(), label.c_str()))
    return py::reinterpret_borrow<py::object>(given);
  const size_t dot = path.rfind('.');
  if (dot == std::string::npos || dot == 0 || dot + 1 == path.size())
    fail("expected python:MODULE.FUNCTION (a dotted path: the module, then the callable or class)",
         PythonPolicyError::Kind::kValue, nullptr);
  const std::string module_name = path.substr(0, dot), attribute = path.substr(dot + 1);
  PyObject* cause = nullptr;
  const auto module = py::reinterpret_steal<py::object>(PyImport_ImportModule(module_name.c_str()));
  if (!module) {
    const std::string error = TakeError(&cause);
    fail(fmt::format("cannot import module '{}': {}", module_name, error),
         PythonPolicyError::Kind::kValue, cause);
  }
  const auto found =
      py::reinterpret_steal<py::object>(PyObject_GetAttrString(module.ptr(), attribute.c_str()));
  if (!found) {
    const std::string error = TakeError(&cause);
    fail(fmt::format("module '{}' has no attribute '{}'", module_name, attribute),
         PythonPolicyError::Kind::kValue, cause);
  }
  return found;
}

// The callable a phase calls: `found` itself, or its precedence method; a
// class is instantiated first (once per run, with no arguments).
py::object Target(py::object found, const std::string& label) {
  PyObject* cause = nullptr;
  if (PyType_Check(found.ptr())) {
    found = py::reinterpret_steal<py::object>(PyObject_CallNoArgs(found.ptr()));
    if (!found) {
      const std::string error = TakeError(&cause);
      throw PythonPolicyError(
          fmt::format("policy '{}': making an instance of its class raised {}", label, error),
          PythonPolicyError::Kind::kValue, cause);
    }
  }
  if (py::hasattr(found, "precedence")) {
    py::object method = found.attr("precedence");
    if (!PyCallable_Check(method.ptr()))
      throw PythonPolicyError(fmt::format("policy '{}': its precedence is a '{}', not a method",
                                          label, Py_TYPE(method.ptr())->tp_name),
                              PythonPolicyError::Kind::kType);
    return method;
  }
  if (!PyCallable_Check(found.ptr()))
    throw PythonPolicyError(
        fmt::format("policy '{}': a '{}' is not callable and has no precedence() method", label,
                    Py_TYPE(found.ptr())->tp_name),
        PythonPolicyError::Kind::kType);
  return found;
}

std::unique_ptr<PrecedencePolicy> MakePythonPolicy(const PolicySpec& spec,
                                                   const volatile std::sig_atomic_t* interrupted) {
  const auto path = spec.parameters.find(kPathPolicyParameter);
  if (path == spec.parameters.end())
    throw PythonPolicyError(
        "policy 'python': name the callable it runs: python:MODULE.FUNCTION (e.g. "
        "python:mypolicies.ttr)",
        PythonPolicyError::Kind::kValue);
  const std::string label = std::string(kPathPolicyName) + ":" + path->second;
  const double timeout_s = TimeoutParameter(spec, label);
  EnsureInterpreter();
  const py::gil_scoped_acquire gil;
  return std::make_unique<PythonPolicy>(label, Target(Lookup(path->second, label), label),
                                        timeout_s, interrupted);
}

}  // namespace

PolicyEntry PythonPolicyEntry(const volatile std::sig_atomic_t* interrupted) {
  PolicyEntry e;
  e.name = kPathPolicyName;
  e.description =
      "a policy written in Python: python:MODULE.FUNCTION, a callable (or a class with "
      "precedence()) given the snapshot, returning the indices";
  e.parameters = {{kPathPolicyParameter, "the dotted path MODULE.FUNCTION (written first, no key)"},
                  {"timeout_s", "the limit of one call [s] (default 10)"}};
  e.make = [interrupted](const PolicySpec& spec, const PolicyContext&) {
    return MakePythonPolicy(spec, interrupted);
  };
  e.in_process = true;
  return e;
}

std::string RegisterPolicyObject(_object* object) {
  const py::handle o(object);
  py::object name = py::getattr(o, "__qualname__", py::none());
  if (name.is_none() || !py::isinstance<py::str>(name))
    name = py::getattr(py::type::handle_of(o), "__qualname__");
  const std::string base = "python:" + name.cast<std::string>();
  std::string label = base;
  for (int i = 2;; ++i) {
    PyObject* held = PyDict_GetItemString(ObjectTable(), label.c_str());
    if (!held || held == object) break;
    label = fmt::format("{}#{}", base, i);
  }
  if (PyDict_SetItemString(ObjectTable(), label.c_str(), object) != 0)
    throw py::error_already_set();
  return label;
}

void ForgetPolicyObject(const std::string& label) {
  if (PyDict_DelItemString(ObjectTable(), label.c_str()) != 0) PyErr_Clear();
}

namespace {

PyObject* g_input_error = nullptr;  // the module's intman.InputError, as long as it

// `e` as the Python exception: TypeError or intman.InputError saying `message`,
// from the policy's own exception where it raised one.
void Raise(const PythonPolicyError& e, const char* message) {
  PyObject* type = e.kind() == PythonPolicyError::Kind::kType ? PyExc_TypeError : g_input_error;
  if (!e.cause()) {
    PyErr_SetString(type, message);
    return;
  }
  PyErr_SetObject(reinterpret_cast<PyObject*>(Py_TYPE(e.cause())), e.cause());
  py::raise_from(type, message);
}

}  // namespace

void BindPythonPolicies(py::module_& m) {
  AddBuiltinPolicy(PythonPolicyEntry());
  g_input_error = m.attr("InputError").ptr();
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const PythonPolicyError& e) {
      Raise(e, e.what());
    } catch (const InputError& e) {
      // Raised again with the option it came through ("--policy: ..."): the
      // policy's own error nested in it, with its kind and cause.
      const auto* nested = dynamic_cast<const std::nested_exception*>(&e);
      if (!nested || !nested->nested_ptr()) throw;
      try {
        std::rethrow_exception(nested->nested_ptr());
      } catch (const PythonPolicyError& inner) {
        Raise(inner, e.what());
        return;
      } catch (...) {  // NOLINT(bugprone-empty-catch): not ours, the outer one goes on
      }
      throw;
    }
  });
  m.def(
      "_register_policy", [](py::object o) { return RegisterPolicyObject(o.ptr()); },
      py::arg("policy"));
  m.def("_forget_policy", &ForgetPolicyObject, py::arg("label"));
  m.attr("PolicyTimeout") = py::reinterpret_borrow<py::object>(PolicyTimeout());
  m.def("feature_names", [] {
    py::list names;
    for (const std::string& name : FeatureNames()) names.append(name);
    return names;
  });
}

}  // namespace intman::python
