// The environment of §IV.A on the kinematic world (collector.hpp).
#include "collector.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <fmt/format.h>

#include "app/builtin_worlds.hpp"
#include "intman/learned_policy.hpp"
#include "run/run_observer.hpp"
#include "scenario/baseline_policies.hpp"
#include "util/input_error.hpp"

namespace intman::training {
namespace {

struct RecordedPhase {
  double t = 0;
  std::vector<int> ids;
  std::vector<double> progress_now;  // x(kT_c) - x(t_A) = distance covered
  std::vector<float> state, action;
};

// Acts through `act` and remembers what it saw and did.
class CollectingPolicy final : public PrecedencePolicy {
 public:
  CollectingPolicy(const ScenarioLayout& layout, const ActFunction& act)
      : layout_(layout), act_(act) {}
  std::string name() const override { return "collect"; }
  std::vector<double> Indices(const CoordinationSnapshot& s) override {
    if (s.pending.empty()) return {};
    const std::vector<FeatureVector> raw = RobotFeatures(s, layout_.scales.layout);
    const std::vector<double> joint = JointState(raw, layout_.scales, layout_.n_r);
    RecordedPhase p;
    p.t = s.t;
    p.state.assign(joint.begin(), joint.end());
    p.action = act_(p.state, static_cast<int>(raw.size()));
    if (p.action.size() != static_cast<size_t>(layout_.n_r))
      throw std::logic_error("collect: the actor gave an action of another size than N_r");
    std::vector<double> indices;
    for (size_t i = 0; i < raw.size(); ++i) {
      p.ids.push_back(s.pending[i].params.id);
      const PendingRobot& r = s.pending[i];
      p.progress_now.push_back(r.state.x + s.geometry->lane(r.params.lane).approach_length_m);
      indices.push_back(p.action[i]);
    }
    phases.push_back(std::move(p));
    return indices;
  }
  std::vector<RecordedPhase> phases;

 private:
  const ScenarioLayout& layout_;
  const ActFunction& act_;
};

// At the end of the stream every robot's executed trajectory is known: the
// rewards of every phase, and each phase's successor.
class TransitionBuilder final : public RunObserver {
 public:
  TransitionBuilder(const CollectingPolicy& policy, const ScenarioLayout& layout)
      : policy_(policy), layout_(layout) {}
  void OnFinish(const std::map<int, RobotRecord>& robots, const RunResult&) override {
    const std::vector<RecordedPhase>& ph = policy_.phases;
    for (size_t k = 0; k < ph.size(); ++k) {
      const RecordedPhase& p = ph[k];
      std::vector<const RobotRecord*> records;
      for (int id : p.ids) records.push_back(&robots.at(id));
      Transition t;
      t.state = p.state;
      t.action = p.action;
      t.reward = static_cast<float>(
          PhaseRewardOf(layout_, OutcomeOf(layout_, p.t, records, p.progress_now)));
      t.n_real = static_cast<uint16_t>(p.ids.size());
      if (k + 1 < ph.size()) {
        t.next_state = ph[k + 1].state;
        t.n_real_next = static_cast<uint16_t>(ph[k + 1].ids.size());
      } else {
        t.next_state = JointStateOfNobody();
        t.done = true;
      }
      transitions.push_back(std::move(t));
    }
  }
  std::vector<Transition> transitions;

 private:
  std::vector<float> JointStateOfNobody() const {
    const std::vector<double> s = JointState({}, layout_.scales, layout_.n_r);
    return {s.begin(), s.end()};
  }
  const CollectingPolicy& policy_;
  const ScenarioLayout& layout_;
};

// The stream of `sc` (its rate and seed) on the kinematic world under `policy`.
PreparedRun PrepareKinematicRun(ScenarioConfig sc, const std::string& policy,
                                NetworkCache& networks) {
  RunConfig config;
  config.world = "kinematic";
  config.rates_option = "--rate";
  sc.policy = policy;
  static const WorldRegistry worlds = BuiltinWorlds();
  return PrepareRun(std::move(sc), config, worlds, networks);
}

}  // namespace

double PhaseReward(const std::vector<bool>& in_vc, const std::vector<double>& priority,
                   const std::vector<double>& progress_tr, const std::vector<double>& progress_now,
                   double max_priority) {
  const double n = static_cast<double>(in_vc.size());
  double r = 0;
  for (size_t i = 0; i < in_vc.size(); ++i)
    r += in_vc[i] ? priority[i] * progress_tr[i] / n
                  : -max_priority * progress_now[i] * progress_now[i] / n;
  return r;
}

double ProgressReward(const std::vector<bool>& in_vc, const std::vector<double>& priority,
                      const std::vector<double>& progress_th) {
  double r = 0;
  for (size_t i = 0; i < in_vc.size(); ++i)
    if (in_vc[i]) r += priority[i] * progress_th[i];
  return r;
}

PhaseOutcome OutcomeOf(const ScenarioLayout& layout, double t,
                       const std::vector<const RobotRecord*>& robots,
                       const std::vector<double>& progress_now) {
  PhaseOutcome o;
  o.progress_now = progress_now;
  for (const RobotRecord* r : robots) {
    o.in_vc.push_back(r->t_coord && std::abs(*r->t_coord - t) < 1e-6);
    o.priority.push_back(r->params.priority);
    o.progress_tr.push_back(r->StateAt(r->t_arrival + layout.reward_horizon_s).x -
                            r->arrival_state.x);
    o.progress_th.push_back(r->StateAt(r->t_arrival + layout.horizon_s).x - r->arrival_state.x);
  }
  return o;
}

double PhaseRewardOf(const ScenarioLayout& layout, const PhaseOutcome& o) {
  return layout.reward == RewardKind::kPaper
             ? PhaseReward(o.in_vc, o.priority, o.progress_tr, o.progress_now, layout.max_priority)
             : ProgressReward(o.in_vc, o.priority, o.progress_th);
}

const char* RewardName(RewardKind kind) {
  return kind == RewardKind::kPaper ? "paper-14" : "progress";
}

RewardKind RewardOf(const std::string& name) {
  if (name == "paper-14") return RewardKind::kPaper;
  if (name == "progress") return RewardKind::kProgress;
  throw std::invalid_argument("reward \"" + name + "\": paper-14 or progress");
}

ScenarioConfig AtRate(ScenarioConfig sc, double rate, uint64_t seed) {
  sc.traffic.mode = TrafficMode::kHomogeneous;
  sc.traffic.rate_per_lane = rate;
  sc.seed = seed;
  sc.Validate();
  return sc;
}

ScenarioLayout LayoutOf(const ScenarioConfig& sc, NetworkCache& networks, RewardKind reward,
                        FeatureLayout features) {
  const Geometry& g = networks.Get(sc)->intersection().geometry;
  double vmax = sc.robots.vmax_mps;
  for (const auto& [lane, v] : sc.robots.lane_vmax_mps) vmax = std::max(vmax, v);
  double rmax = 1.0;
  for (double r : sc.robots.priorities) rmax = std::max(rmax, r);
  ScenarioLayout l;
  l.scenario = sc.name;
  l.n_r = MaxPendingRobots(g, sc.robots.length_m);
  l.scales = features == FeatureLayout::kJunction
                 ? FeatureScales::ForAnyJunction(rmax, sc.timing.coordination_period_s,
                                                 sc.timing.horizon_s)
                 : FeatureScales::For(g, vmax, sc.robots.umax_mps2, rmax, sc.timing.horizon_s,
                                      sc.robots.length_m);
  l.reward_horizon_s = sc.timing.reward_horizon_s;
  l.horizon_s = sc.timing.horizon_s;
  l.reward = reward;
  l.max_priority = rmax;
  return l;
}

void CheckStreams(const ScenarioConfig& sc, const std::vector<double>& rates, uint64_t seed,
                  const std::string& option, NetworkCache& networks, double min_robots) {
  if (!sc.routes.empty())
    throw InputError(fmt::format(
        "{}: the robots of scenario {} come from its route file {}, which no rate changes; give "
        "a scenario that draws its traffic",
        option, sc.source_path.empty() ? sc.name : sc.source_path, sc.routes));
  const size_t lanes = networks.Get(sc)->intersection().geometry.lanes().size();
  const double duration_s = sc.timing.duration_s;
  for (double rate : rates) {
    const double robots = rate * static_cast<double>(lanes) * duration_s;
    if (min_robots > 0 && !(robots >= min_robots))
      throw InputError(fmt::format(
          "{} {}: a stream of {} brings {:.3g} robots on average ({} robots/lane/s x {} lanes x "
          "{} s); collecting needs at least {} (a rate of at least {:.3g} robots/lane/s)",
          option, rate, sc.name, robots, rate, lanes, duration_s, min_robots,
          min_robots / (static_cast<double>(lanes) * duration_s)));
    // The stream as a run would draw it: the scenario's bounds on its size.
    try {
      PrepareKinematicRun(AtRate(sc, rate, seed), "ttr", networks);
    } catch (const InputError& e) {
      throw InputError(fmt::format("{} {}: {}", option, rate, e.what()));
    }
  }
}

void CheckPolicy(const ScenarioConfig& sc, const std::string& policy, NetworkCache& networks) {
  if (auto why = PolicyProblem(policy)) throw InputError("--policy: " + *why);
  PrepareKinematicRun(sc, policy, networks);  // loads its file: InputError "--policy: ..."
}

CollectedStream CollectStream(const ScenarioConfig& sc, const ScenarioLayout& layout,
                              NetworkCache& networks, const ActFunction& act,
                              const std::vector<RunObserver*>& observers) {
  // ttr is replaced below: PrepareRun needs a policy it can make.
  PreparedRun run = PrepareKinematicRun(sc, "ttr", networks);
  CollectingPolicy policy(layout, act);
  run.strategy = std::make_unique<PrecedenceOrderStrategy>(policy);
  TransitionBuilder builder(policy, layout);
  CollectedStream out;
  std::vector<RunObserver*> all{&builder};
  all.insert(all.end(), observers.begin(), observers.end());
  out.result = Execute(run, all);
  out.transitions = std::move(builder.transitions);
  return out;
}

RunResult EvaluateStream(const ScenarioConfig& sc, const std::string& policy,
                         NetworkCache& networks) {
  PreparedRun run = PrepareKinematicRun(sc, policy, networks);
  return Execute(run, {});
}

RunResult EvaluateStream(const ScenarioConfig& sc, std::unique_ptr<PrecedencePolicy> policy,
                         NetworkCache& networks) {
  // ttr is replaced below, as the registry would make `policy` (PolicyRegistry::MakeStrategy).
  PreparedRun run = PrepareKinematicRun(sc, "ttr", networks);
  run.strategy = std::make_unique<PrecedenceOrderStrategy>(std::move(policy));
  return Execute(run, {});
}

}  // namespace intman::training
