#pragma once
// The environment of §IV.A: streams of a scenario run on the kinematic world,
// with the provisional phase and Algorithm 2 as they run in `intman run`; at
// each coordinated phase a policy acts on the joint state, and the tuples
// (s, a, R, s') with the reward (14) are recorded when the stream ends (the
// reward needs x_i(t_A + T_r), which lies in the future of kT_c).
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "replay_buffer.hpp"
#include "run/prepared_run.hpp"
#include "run/run_observer.hpp"
#include "scenario/scenario.hpp"

namespace intman::training {

// What collection and evaluation need to know of a scenario: its layout of the
// joint state and its reward constants.
// The reward of a phase. kPaper is (14). kProgress is the part of J each
// robot of V_c contributes when it begins its coordinated phase,
//   R = Σ_{i∈V_c} r_i (x_i(t_A + T_h) - x_i(t_A)),
// so that the undiscounted return of a stream is J over all its robots; a
// deferred robot is paid for by its smaller share later, not by (14)'s
// penalty on the distance it has covered.
enum class RewardKind { kPaper, kProgress };
const char* RewardName(RewardKind kind);  // "paper-14", "progress"
// Throws std::invalid_argument for another name.
RewardKind RewardOf(const std::string& name);

struct ScenarioLayout {
  std::string scenario;  // its name
  int n_r = 0;
  FeatureScales scales;
  double reward_horizon_s = 0;  // T_r
  double horizon_s = 0;         // T_h
  double max_priority = 0;      // r̄ of (14)
  RewardKind reward = RewardKind::kPaper;
};
// `features`: the layout of the joint state (its scales FeatureScales::For
// the scenario's junction and robots, or ForAnyJunction).
ScenarioLayout LayoutOf(const ScenarioConfig& scenario, NetworkCache& networks,
                        RewardKind reward = RewardKind::kPaper,
                        FeatureLayout features = FeatureLayout::kRemark6);

// The scenario at a homogeneous rate with a seed, as intman compare sets it.
ScenarioConfig AtRate(ScenarioConfig scenario, double rate, uint64_t seed);

// Checks before any work that a stream of `scenario` at each of `rates` (the
// first seed `seed`) can run on the kinematic world: the scenario draws its
// robots (it names no route file) and the stream is one the scenario's
// bounds allow. With `min_robots` > 0 a rate whose stream brings fewer robots
// than that on average is refused too (collection needs robots to record).
// Throws InputError "OPTION RATE: ...", `option` being the rates' option.
void CheckStreams(const ScenarioConfig& scenario, const std::vector<double>& rates, uint64_t seed,
                  const std::string& option, NetworkCache& networks, double min_robots = 0);
// Throws InputError "--policy: ..." unless a stream of `scenario` (at its
// first rate) can run the policy spec (e.g. cml:file=P, a file that loads).
void CheckPolicy(const ScenarioConfig& scenario, const std::string& policy, NetworkCache& networks);

// The joint action for a joint state (N_r x 10, scaled) of which the first
// n_real rows are real robots: N_r values, 0 for the pseudo robots.
using ActFunction = std::function<std::vector<float>(const std::vector<float>& state, int n_real)>;

struct CollectedStream {
  std::vector<Transition> transitions;  // one per coordinated phase with V_p non-empty
  RunResult result;
};

// Runs the stream of `scenario` (its rate and seed) on the kinematic world
// with `act` deciding every crossing order (and `observers` watching).
CollectedStream CollectStream(const ScenarioConfig& scenario, const ScenarioLayout& layout,
                              NetworkCache& networks, const ActFunction& act,
                              const std::vector<RunObserver*>& observers = {});

// J of the stream under a policy of the registry (e.g. "cml:file=P"), on the
// kinematic world.
RunResult EvaluateStream(const ScenarioConfig& scenario, const std::string& policy,
                         NetworkCache& networks);
// The same for a policy object: what the registry makes of its spec, e.g. a
// LearnedPrecedencePolicy of a policy file's text that is not on this host's
// disk (an MPI rank's, cml_procedure.cpp).
RunResult EvaluateStream(const ScenarioConfig& scenario, std::unique_ptr<PrecedencePolicy> policy,
                         NetworkCache& networks);

// The reward (14) of one phase: `in_vc[i]` whether robot i of V_p began its
// coordinated phase at kT_c; `progress_tr[i]` = x_i(t_A + T_r) - x_i(t_A)
// (robots of V_c), `progress_now[i]` = x_i(kT_c) - x_i(t_A).
double PhaseReward(const std::vector<bool>& in_vc, const std::vector<double>& priority,
                   const std::vector<double>& progress_tr, const std::vector<double>& progress_now,
                   double max_priority);
// kProgress's: Σ over V_c of priority * progress_th (x_i(t_A + T_h) - x_i(t_A)).
double ProgressReward(const std::vector<bool>& in_vc, const std::vector<double>& priority,
                      const std::vector<double>& progress_th);

// What the reward of a phase at kT_c = t is computed from, for the robots of
// V_p in their order. Read from their records, which hold it as soon as the
// phase is coordinated: a robot of V_c then has its coordinated plan, which
// runs past t_A + T_h (t_A <= kT_c) and is not replaced; so it is the same
// right after the phase (the Python module's environment) and at the stream's
// end (the collector).
struct PhaseOutcome {
  std::vector<bool> in_vc;  // began its coordinated phase at t
  std::vector<double> priority;
  std::vector<double> progress_tr, progress_th;  // x(t_A + T_r) - x(t_A), x(t_A + T_h) - x(t_A)
  std::vector<double> progress_now;              // x(kT_c) - x(t_A)
};
PhaseOutcome OutcomeOf(const ScenarioLayout& layout, double t,
                       const std::vector<const RobotRecord*>& robots,
                       const std::vector<double>& progress_now);
// The layout's reward (PhaseReward or ProgressReward) of the outcome.
double PhaseRewardOf(const ScenarioLayout& layout, const PhaseOutcome& outcome);

}  // namespace intman::training
