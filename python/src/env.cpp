// The native part of intman.CrossingOrderEnv (env.hpp, docs/design.md §16).
// A stream runs as intman-train's collector runs it (the kinematic world, the
// provisional phase, Algorithm 2), on a worker thread of its own: at each
// coordinated phase with V_p non-empty its policy hands the joint state to
// the agent and waits for the indices. The reward of a phase is computed as
// soon as it is coordinated (training/src/collector.hpp: PhaseOutcome), from
// the robots' records at the next step, and handed out with the next phase.
// The worker touches Python only through a Python reference policy, which
// takes the GIL itself at each phase: so the agent's thread waits for the
// worker, starts it and joins it with the GIL released (polling Python's
// signals while it waits), never holding the GIL that the worker may need.
#include "env.hpp"

#include <pybind11/stl.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <csignal>
#include <cstring>
#include <exception>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "app/builtin_worlds.hpp"
#include "collector.hpp"
#include "intman/coordination_strategy.hpp"
#include "intman/policy_registry.hpp"
#include "intman/robot_features.hpp"
#include "run/prepared_run.hpp"
#include "run/run_config.hpp"
#include "scenario/baseline_policies.hpp"
#include "scenario/policy_context.hpp"
#include "util/input_error.hpp"

namespace py = pybind11;

namespace intman::python {
namespace {

using training::ScenarioLayout;

// Thrown on the worker by the env's policy when the env ends the episode
// (close, reset, destruction, Ctrl-C) while the run waits for the agent.
struct EpisodeStopped {};

// What every episode of one env shares: the scenario with the env's
// overrides (the seed is each episode's), the layout and reward, the
// reference policy ("" for none).
struct EnvSettings {
  ScenarioConfig scenario;
  ScenarioOverrides overrides;
  ScenarioLayout layout;
  std::string reference;
};

// The world's entries, made once.
const WorldRegistry& Worlds() {
  static const WorldRegistry worlds = BuiltinWorlds();
  return worlds;
}

// The episode's run, as `intman run --backend kinematic --seed SEED` with the
// env's options prepares it (the policy is replaced by the env's).
PreparedRun PrepareEpisode(const EnvSettings& s, uint64_t seed, NetworkCache& networks,
                           const volatile std::sig_atomic_t* interrupted) {
  RunConfig config;
  config.world = "kinematic";
  config.overrides = s.overrides;
  config.overrides.seed = std::to_string(seed);
  config.overrides.policy = s.reference.empty() ? "ttr" : s.reference;
  config.interrupted = interrupted;
  PreparedRun run =
      PrepareRun(ApplyOverrides(s.scenario, config.overrides), config, Worlds(), networks);
  run.spec.policy = "env";
  return run;
}

// The reference policy of a stream with this seed, as PrepareRun makes it.
std::unique_ptr<PrecedencePolicy> ReferencePolicy(const EnvSettings& s, const ScenarioConfig& sc) {
  if (s.reference.empty()) return nullptr;
  return BuiltinPolicies().Make(PolicySpec::Parse(s.reference), ScenarioPolicyContext(sc));
}

// One decision asked of the agent: phase k at t = kT_c.
struct Decision {
  int k = 0;
  double t = 0;
  std::vector<float> features;       // N_r x 10, scaled, pseudo robots past n_real
  std::vector<int64_t> ids;          // V_p in the snapshot's order
  std::vector<double> reference;     // the reference policy's indices (n_real), or none
  std::vector<double> progress_now;  // x(kT_c) - x(t_A): feature 0, raw
};

// The reward of a phase once coordinated, with each robot's term of it.
struct PhaseRewardResult {
  double reward = 0;
  std::vector<double> terms;
  std::vector<bool> in_vc;
};

PhaseRewardResult RewardOfPhase(const ScenarioLayout& layout, const Decision& d,
                                const std::vector<const RobotRecord*>& records) {
  const training::PhaseOutcome o = training::OutcomeOf(layout, d.t, records, d.progress_now);
  PhaseRewardResult r;
  r.reward = training::PhaseRewardOf(layout, o);
  r.in_vc = o.in_vc;
  const double n = static_cast<double>(o.in_vc.size());
  for (size_t i = 0; i < o.in_vc.size(); ++i) {
    const bool paper = layout.reward == training::RewardKind::kPaper;
    if (o.in_vc[i])
      r.terms.push_back(o.priority[i] * (paper ? o.progress_tr[i] / n : o.progress_th[i]));
    else
      r.terms.push_back(paper ? -layout.max_priority * o.progress_now[i] * o.progress_now[i] / n
                              : 0.0);
  }
  return r;
}

// The stream's end, as the agent is told it.
struct EpisodeEnd {
  std::string summary;  // summary.json's text
  Table robots, phases;
  // Every phase's reward as computed after it and as the collector computes
  // it at the stream's end.
  std::vector<double> rewards, rewards_at_end;
};

// robots.csv's and phases.csv's records (RunRecords) without the
// trajectories, which an episode does not hand out (the most of its rows).
class EpisodeRecords final : public RunObserver {
 public:
  void OnStart(const RunStart& start) override { records.OnStart(start); }
  void OnCoordination(double t, const CoordinationStats& stats) override {
    records.OnCoordination(t, stats);
  }
  void OnCollision(const WorldCollision& collision) override { records.OnCollision(collision); }
  void OnFinish(const std::map<int, RobotRecord>& robots, const RunResult& result) override {
    records.OnFinish(robots, result);
  }
  RunRecords records;
};

// One episode: its run on the worker, which alternates with the agent.
class Episode final : public PrecedencePolicy, public RunObserver {
 public:
  Episode(const EnvSettings& settings, uint64_t seed, NetworkCache& networks)
      : settings_(settings),
        run_(PrepareEpisode(settings, seed, networks, &interrupted_)),
        reference_(ReferencePolicy(settings, run_.scenario)) {
    run_.strategy = std::make_unique<PrecedenceOrderStrategy>(*this);
    worker_ = std::thread([this] { Work(); });
  }
  Episode(const Episode&) = delete;
  Episode& operator=(const Episode&) = delete;
  ~Episode() override { Stop(); }

  // Ends the run wherever it is (at its next step or its wait for the agent).
  void Stop() {
    {
      const std::lock_guard lock(mutex_);
      stopping_ = true;
      interrupted_ = SIGINT;
    }
    changed_.notify_all();
    if (worker_.joinable()) worker_.join();
  }
  // The agent's turn (a decision) or the end: the worker waits.
  bool Ready() {
    const std::lock_guard lock(mutex_);
    return turn_ != Turn::kWorker;
  }
  void WaitFor(std::chrono::milliseconds d) {
    std::unique_lock lock(mutex_);
    changed_.wait_for(lock, d, [&] { return turn_ != Turn::kWorker; });
  }
  // The agent's indices for the decision (n_real of them).
  void Submit(std::vector<double> indices) {
    {
      const std::lock_guard lock(mutex_);
      if (turn_ != Turn::kAgent) throw std::logic_error("env: submit while the stream runs");
      action_ = std::move(indices);
      turn_ = Turn::kWorker;
      ++decisions_;
    }
    changed_.notify_all();
  }
  bool ended() {
    const std::lock_guard lock(mutex_);
    return turn_ == Turn::kDone;
  }
  // Read when Ready() (the worker waits or has ended; it wrote them before).
  const Decision& decision() const { return decision_; }
  const std::optional<PhaseRewardResult>& reward() const { return reward_; }
  const EpisodeEnd& end() const { return end_; }
  const std::exception_ptr& error() const { return error_; }
  uint64_t seed() const { return run_.scenario.seed; }
  long decisions() const { return decisions_; }

  std::string name() const override { return "env"; }
  std::vector<double> Indices(const CoordinationSnapshot& s) override;
  void OnStep(const StepSample& sample) override;
  void OnFinish(const std::map<int, RobotRecord>& robots, const RunResult& result) override;

 private:
  enum class Turn { kWorker, kAgent, kDone };
  void Work();

  const EnvSettings& settings_;
  volatile std::sig_atomic_t interrupted_ = 0;
  PreparedRun run_;
  std::unique_ptr<PrecedencePolicy> reference_;
  EpisodeRecords records_;
  std::mutex mutex_;
  std::condition_variable changed_;
  Turn turn_ = Turn::kWorker;  // under mutex_
  bool stopping_ = false;      // under mutex_
  long decisions_ = 0;
  Decision decision_;
  std::optional<Decision> coordinated_;  // the phase acted on, until its reward is computed
  std::vector<Decision> phases_;         // every phase acted on (for rewards_at_end)
  std::optional<PhaseRewardResult> reward_;
  std::vector<double> action_;
  EpisodeEnd end_;
  std::exception_ptr error_;
  std::thread worker_;  // last: started once everything above is made
};

std::vector<double> Episode::Indices(const CoordinationSnapshot& s) {
  // Asked at every call, as in its own run, so that a policy with a state
  // (random's generator) gives the indices it would give there.
  std::vector<double> reference;
  if (reference_) reference = reference_->Indices(s);
  if (s.pending.empty()) return {};
  const std::vector<FeatureVector> raw = RobotFeatures(s);
  const std::vector<double> joint = JointState(raw, settings_.layout.scales, settings_.layout.n_r);
  Decision d;
  d.k = s.k;
  d.t = s.t;
  d.features.assign(joint.begin(), joint.end());
  for (size_t i = 0; i < raw.size(); ++i) {
    d.ids.push_back(s.pending[i].params.id);
    d.progress_now.push_back(raw[i][0]);
  }
  d.reference = std::move(reference);
  std::vector<double> indices;
  {
    std::unique_lock lock(mutex_);
    decision_ = d;
    turn_ = Turn::kAgent;
    changed_.notify_all();
    changed_.wait(lock, [&] { return turn_ == Turn::kWorker || stopping_; });
    if (stopping_) throw EpisodeStopped{};
    indices = std::move(action_);
  }
  coordinated_ = std::move(d);
  return indices;
}

// The step of phase k, right after it: the records of its robots hold what
// its reward needs (collector.hpp: PhaseOutcome).
void Episode::OnStep(const StepSample& sample) {
  if (!coordinated_) return;
  std::vector<const RobotRecord*> records;
  for (const int64_t id : coordinated_->ids) {
    const RobotRecord* found = nullptr;
    for (const StepRobot& r : *sample.robots)
      if (r.record->params.id == id) found = r.record;
    if (!found)
      throw std::logic_error(fmt::format("env: robot {} of V_p is not in the RoI after phase {}",
                                         id, coordinated_->k));
    records.push_back(found);
  }
  reward_ = RewardOfPhase(settings_.layout, *coordinated_, records);
  end_.rewards.push_back(reward_->reward);
  phases_.push_back(std::move(*coordinated_));
  coordinated_.reset();
}

void Episode::OnFinish(const std::map<int, RobotRecord>& robots, const RunResult& result) {
  for (const Decision& d : phases_) {
    std::vector<const RobotRecord*> records;
    for (const int64_t id : d.ids) records.push_back(&robots.at(static_cast<int>(id)));
    end_.rewards_at_end.push_back(RewardOfPhase(settings_.layout, d, records).reward);
  }
  end_.summary = result.summary.dump();
}

void Episode::Work() {
  try {
    Execute(run_, {this, &records_});
    end_.robots = std::move(records_.records.robots);
    end_.phases = std::move(records_.records.phases);
  } catch (const EpisodeStopped&) {  // NOLINT(bugprone-empty-catch): the env ended it
  } catch (...) {
    error_ = std::current_exception();
  }
  {
    const std::lock_guard lock(mutex_);
    turn_ = Turn::kDone;
  }
  changed_.notify_all();
}

// A reference policy is one of precedence indices that a run with a
// provisional phase asks at each coordinated phase, as the agent is asked.
void CheckReference(const std::string& reference, const ScenarioConfig& sc) {
  if (auto why = PolicyProblem(reference)) throw InputError("reference_policy: " + *why);
  const PolicySpec spec = PolicySpec::Parse(reference);
  const PolicyEntry* entry = BuiltinPolicies().Find(spec.name);
  if (!entry || !entry->make)
    throw InputError(fmt::format(
        "reference_policy: {} orders V_p by searching or optimizing, not by precedence indices; "
        "give a policy of indices (ttr, random, cml:file=F, ...)",
        reference));
  std::unique_ptr<PrecedencePolicy> policy;
  try {
    policy = BuiltinPolicies().Make(spec, ScenarioPolicyContext(sc));
  } catch (const std::invalid_argument& e) {
    throw InputError(std::string("reference_policy: ") + e.what());
  } catch (const InputError& e) {  // a Python policy's: kept nested, for its cause
    std::throw_with_nested(InputError(std::string("reference_policy: ") + e.what()));
  }
  if (policy->schedules_on_arrival())
    throw InputError(fmt::format(
        "reference_policy: {} schedules every robot on arrival (no provisional phase, so no "
        "crossing order to learn)",
        reference));
}

// The networks of every env of the process, loaded once (0.3 s for sim-2's):
// an env prepares its episodes on the agent's thread, under this lock.
NetworkCache& SharedNetworks(std::unique_lock<std::mutex>& lock) {
  static std::mutex mutex;
  static NetworkCache networks;
  lock = std::unique_lock(mutex);
  return networks;
}

// The env's settings from Python's arguments; throws InputError (one line).
EnvSettings SettingsOf(const ScenarioConfig& scenario, std::optional<double> rate,
                       std::optional<double> duration_s, std::optional<double> warmup_s,
                       const std::string& reward, const std::string& reference,
                       NetworkCache& networks) {
  EnvSettings s;
  s.scenario = scenario;
  if (rate && !(*rate > 0 && std::isfinite(*rate)))
    throw InputError(fmt::format("rate: must be a rate > 0 [robots/lane/s], got {}", *rate));
  if (duration_s && !(*duration_s > 0 && std::isfinite(*duration_s)))
    throw InputError(fmt::format("duration_s: must be > 0 [s], got {}", *duration_s));
  if (warmup_s && !(*warmup_s >= 0 && std::isfinite(*warmup_s)))
    throw InputError(fmt::format("warmup_s: must be >= 0 [s], got {}", *warmup_s));
  s.overrides.rate = rate;
  s.overrides.duration_s = duration_s;
  s.overrides.warmup_s = warmup_s;
  training::RewardKind kind{};
  try {
    kind = training::RewardOf(reward);
  } catch (const std::invalid_argument& e) {
    throw InputError(e.what());
  }
  if (!reference.empty()) CheckReference(reference, scenario);
  s.reference = reference;
  // The stream of the scenario's own seed, prepared: every bad value is refused now.
  const PreparedRun run = PrepareEpisode(s, scenario.seed, networks, nullptr);
  s.layout = training::LayoutOf(run.scenario, networks, kind);
  return s;
}

// The streams of one env (one for CrossingOrderEnv, one per stream of the
// vector form): its settings, its networks and its current episode.
class EnvStream {
 public:
  explicit EnvStream(EnvSettings settings) : settings_(std::move(settings)) {}
  EnvStream(const EnvStream&) = delete;
  EnvStream& operator=(const EnvStream&) = delete;
  ~EnvStream() {
    if (!PyGILState_Check()) return;  // episode_ goes without it
    const py::gil_scoped_release release;
    episode_.reset();
  }
  // Both without the GIL: they join the episode's worker, which may wait
  // for it (a Python reference policy) before it reaches its end.
  void Start(uint64_t seed) {
    episode_.reset();
    std::unique_lock<std::mutex> lock;
    episode_ = std::make_unique<Episode>(settings_, seed, SharedNetworks(lock));
  }
  void Close() { episode_.reset(); }
  bool started() const { return episode_ != nullptr; }
  Episode& episode() {
    if (!episode_) throw InputError("step(): before reset() (or after close())");
    return *episode_;
  }
  const EnvSettings& settings() const { return settings_; }

 private:
  EnvSettings settings_;
  std::unique_ptr<Episode> episode_;
};

// Waits, the GIL released, until each stream's worker has handed over (a
// decision or its end). A Python signal handler that raises (Ctrl-C's
// KeyboardInterrupt) ends every one's episode, and its error is raised.
void WaitAll(const std::vector<EnvStream*>& streams) {
  PyObject *type = nullptr, *value = nullptr, *trace = nullptr;
  bool closed = false;
  {
    const py::gil_scoped_release release;
    const auto wait = [&](EnvStream& s) {
      // Signals are checked every 5 ms and once more when the worker hands
      // over: a Ctrl-C during a step of any length is raised here. A handler
      // that closes the env ends the wait (step() then says it is closed).
      while (s.started()) {
        s.episode().WaitFor(std::chrono::milliseconds(5));
        const py::gil_scoped_acquire gil;
        if (PyErr_CheckSignals() != 0) {
          PyErr_Fetch(&type, &value, &trace);
          return false;
        }
        if (s.started() && s.episode().Ready()) return true;
      }
      closed = true;
      return false;
    };
    for (EnvStream* s : streams)
      if (!wait(*s)) break;
  }
  if (type) {
    {
      const py::gil_scoped_release release;  // a worker may wait for it to end
      for (EnvStream* s : streams) s->Close();
    }
    PyErr_Restore(type, value, trace);
    throw py::error_already_set();
  }
  if (closed) throw InputError("step(): the env was closed during the step (by a signal handler)");
  for (EnvStream* s : streams)
    if (s->episode().ended() && s->episode().error()) {
      const std::exception_ptr error = s->episode().error();
      {
        const py::gil_scoped_release release;
        s->Close();
      }
      std::rethrow_exception(error);
    }
}

py::array_t<float> Features(const std::vector<float>& joint, int n_r) {
  py::array_t<float> a({static_cast<py::ssize_t>(n_r), static_cast<py::ssize_t>(kFeatureCount)});
  std::memcpy(a.mutable_data(), joint.data(), joint.size() * sizeof(float));
  return a;
}

template <typename T>
py::array_t<T> Array(const std::vector<T>& values, size_t size) {
  py::array_t<T> a(static_cast<py::ssize_t>(size));
  std::fill(a.mutable_data(), a.mutable_data() + size, T{});
  std::copy(values.begin(), values.end(), a.mutable_data());
  return a;
}

// What the agent sees now: the decision asked for, or the end; with the
// reward of the phase it acted on last.
py::dict View(EnvStream& stream, const EnvHooks& hooks) {
  Episode& e = stream.episode();
  if (!e.Ready()) throw std::logic_error("env: view() while the stream runs (wait() first)");
  const ScenarioLayout& layout = stream.settings().layout;
  const auto n_r = static_cast<size_t>(layout.n_r);
  if (static_cast<long>(e.end().rewards.size()) != e.decisions())
    throw std::logic_error("env: a phase acted on has no reward");
  py::dict d;
  const bool ended = e.ended();
  d["ended"] = ended;
  d["seed"] = e.seed();
  if (e.reward() && e.decisions() > 0) {
    d["reward"] = e.reward()->reward;
    d["reward_terms"] = Array(e.reward()->terms, e.reward()->terms.size());
    d["coordinated"] = Array(e.reward()->in_vc, e.reward()->in_vc.size());
  }
  if (ended) {
    const std::vector<double> nobody = JointState({}, layout.scales, layout.n_r);
    d["features"] = Features({nobody.begin(), nobody.end()}, layout.n_r);
    d["n_real"] = 0;
    d["summary"] = e.end().summary;
    d["robots"] = hooks.to_array(e.end().robots);
    d["phases"] = hooks.to_array(e.end().phases);
    d["rewards"] = e.end().rewards;
    d["rewards_at_end"] = e.end().rewards_at_end;
    return d;
  }
  const Decision& x = e.decision();
  d["features"] = Features(x.features, layout.n_r);
  d["n_real"] = x.ids.size();
  d["t"] = x.t;
  d["k"] = x.k;
  d["robot_ids"] = Array(x.ids, x.ids.size());
  if (!stream.settings().reference.empty()) d["reference_action"] = Array(x.reference, n_r);
  return d;
}

// The agent's action for the decision: N_r indices, the first n_real finite.
void Submit(EnvStream& stream, const py::array_t<double, py::array::c_style>& action) {
  Episode& e = stream.episode();
  if (e.ended()) throw InputError("step(): the episode has ended; call reset()");
  const int n_r = stream.settings().layout.n_r;
  if (action.ndim() != 1 || action.shape(0) != n_r)
    throw InputError(fmt::format(
        "action: expected shape ({},) (N_r indices), got ({})", n_r,
        fmt::join(std::vector<py::ssize_t>(action.shape(), action.shape() + action.ndim()), ", ")));
  const size_t n = e.decision().ids.size();
  std::vector<double> indices(action.data(), action.data() + n);
  for (size_t i = 0; i < n; ++i)
    if (!std::isfinite(indices[i]))
      throw InputError(
          fmt::format("action[{}]: {} for a real robot (the first {} entries must "
                      "be finite)",
                      i, indices[i], n));
  e.Submit(std::move(indices));
}

std::vector<EnvStream*> StreamsOf(const py::list& list) {
  std::vector<EnvStream*> out;
  for (const py::handle h : list) out.push_back(h.cast<EnvStream*>());
  return out;
}

}  // namespace

void BindEnv(py::module_& m, EnvHooks hooks) {
  const auto h = std::make_shared<EnvHooks>(std::move(hooks));
  py::class_<EnvStream>(m, "_EnvStream")
      .def(py::init([h](py::handle scenario, std::optional<double> rate,
                        std::optional<double> duration_s, std::optional<double> warmup_s,
                        const std::string& reward, const std::string& reference) {
             const ScenarioConfig sc = h->scenario_of(scenario);
             // Without the GIL, as Start: the networks' lock is never taken holding it.
             const py::gil_scoped_release release;
             std::unique_lock<std::mutex> lock;
             return std::make_unique<EnvStream>(SettingsOf(sc, rate, duration_s, warmup_s, reward,
                                                           reference, SharedNetworks(lock)));
           }),
           py::arg("scenario"), py::arg("rate"), py::arg("duration_s"), py::arg("warmup_s"),
           py::arg("reward"), py::arg("reference_policy"))
      .def_property_readonly("n_r", [](const EnvStream& s) { return s.settings().layout.n_r; })
      .def_property_readonly("feature_divisors",
                             [](const EnvStream& s) {
                               const FeatureVector& d = s.settings().layout.scales.divisor;
                               return Array(std::vector<double>(d.begin(), d.end()), d.size());
                             })
      .def_property_readonly("seed", [](const EnvStream& s) { return s.settings().scenario.seed; })
      .def_property_readonly("started", &EnvStream::started)
      .def("start", &EnvStream::Start, py::arg("seed"), py::call_guard<py::gil_scoped_release>())
      .def("submit", &Submit, py::arg("action"))
      .def("view", [h](EnvStream& s) { return View(s, *h); })
      .def("close", &EnvStream::Close, py::call_guard<py::gil_scoped_release>())
      .def_static(
          "wait", [](const py::list& streams) { WaitAll(StreamsOf(streams)); }, py::arg("streams"));
}

}  // namespace intman::python
