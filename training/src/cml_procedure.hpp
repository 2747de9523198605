#pragma once
// Collect-Merge-Learn (paper §IV.2, Fig. 4; docs/design.md §8.3), step by step and as
// one procedure:
//   collect  one replay buffer per arrival rate: Algorithm 3 run online (the
//            actor acts with a softmax and decaying Ornstein-Uhlenbeck noise,
//            and learns after every stream), 5000 phases by default;
//   merge    the buffers into one;
//   learn    a policy from a fresh initialization, offline on the merged
//            buffer (100 000 iterations by default), with checkpoints;
//   evaluate a policy file on validation streams at each rate;
//   cml      all of it: the buffers in parallel processes (or over the ranks of
//            mpirun: train_ranks.hpp), ten policies from
//            different seeds, and the best by the paper's rule (§VII.B: the
//            highest sum over the rates of the average objective).
// Seeds: the collection streams of a buffer with seed S are S * 100000 + n,
// the validation streams 900000 + n; `intman compare` tests on 1 + n, so
// neither training nor selection sees a test stream.
#include <atomic>
#include <csignal>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "collector.hpp"
#include "intman/learned_policy.hpp"
#include "maja_ddpg.hpp"

namespace intman::training {

class TrainRanks;

// The largest (and smallest) values intman-train takes (training/README.md
// "Bounds"). Beyond them a command is not one this program can do in the
// memory and time of one machine, and it is refused in one line (InputError)
// before any work starts. Arrival rates are bounded by the scenario's
// limits::kMaxRatePerLane, and a rate to collect at must bring at least one
// robot a stream on average (collection would otherwise never end).
namespace train_limits {
// Tuples of one buffer: 6.4 kB each on the warehouse (N_r = 76), so 640 MB.
inline constexpr long kMaxPhases = 100000;
// cml: the merged buffer (rates x phases), which every learning process holds.
inline constexpr long kMaxMergedPhases = 200000;
// 10^7 iterations: about 17 hours of a core (6.3 ms each, docs/learning.md).
inline constexpr long kMaxIterations = 10000000;
inline constexpr long kMaxPolicies = 100;
inline constexpr long kMaxScenarios = 100;  // a family's junctions
inline constexpr long kMaxStreams = 1000;   // per rate: evaluate, cml's validation
inline constexpr long kMaxRates = 100;      // entries of a rate list
inline constexpr long kMaxJobs = 256;
// Collection seeds: S >= 10 keeps its streams S * 100000 + n clear of the test
// (1 + n) and validation (900000 + n) seeds; S <= 10^13 keeps them below 2^63.
inline constexpr uint64_t kMinCollectSeed = 10;
inline constexpr uint64_t kMaxCollectSeed = 10000000000000ULL;
// cml: the buffers' seeds are 10 S + i, the policies' 1000 S + k.
inline constexpr uint64_t kMaxCmlSeed = 100000000000ULL;
inline constexpr uint64_t kMaxFirstSeed = 1000000000000000000ULL;  // evaluate: 10^18
}  // namespace train_limits

// Throws InputError "OPTION: must be from MIN to MAX[ UNIT], got VALUE"
// (finite numbers only: NaN and infinities are refused too).
void CheckRange(const std::string& option, double value, double min, double max,
                const std::string& unit = "");
void CheckCount(const std::string& option, long long value, long long min, long long max);
// A rate list of an option: 1 ... kMaxRates entries, each within the
// scenario's bound (a rate to collect at is checked against its scenario's
// streams: CheckStreams).
void CheckRates(const std::string& option, const std::vector<double>& rates);
void CheckSeed(const std::string& option, uint64_t value, uint64_t min, uint64_t max);

struct CollectSettings {
  std::string scenario;  // a preset name or a file
  double rate = 0.1;
  int phases = 5000;   // tuples to collect (coordinated phases with V_p non-empty)
  uint64_t seed = 10;  // >= 10: its streams stay clear of the test and validation seeds
  LearnedPolicyKind kind = LearnedPolicyKind::kShared;
  CriticKind critic = CriticKind::kSet;
  RewardKind reward = RewardKind::kPaper;
  // The features the policy reads (docs/design.md §8.1): kJunction for one
  // policy of any junction.
  FeatureLayout features = FeatureLayout::kRemark6;
  // A policy file whose actor collection starts from (finetune); empty: a new one.
  std::string initial_policy;
  // N_r of the joint state; 0: the scenario's own. A family's buffers share
  // the largest of its junctions' (docs/design.md §8.3, Families).
  int n_r = 0;
  // A member of a scenario grid (`intman scenario generate`): its route file,
  // one stream of the grid's, is left aside and the streams are drawn from
  // its demand keys at `rate` (docs/design.md §8.3, Families).
  bool draws_streams = false;
  double noise_sigma = 0.2, noise_sigma_end = 0.02, noise_theta = 0.15;
  bool online = true;  // learn after every stream (Algorithm 3)
  bool progress = false;
  // Polled after every stream: when set, Collect throws Interrupted and the
  // staged buffer is removed (null: never).
  const volatile std::sig_atomic_t* interrupted = nullptr;
};
// Writes the buffer to `out` (atomically); an existing `out` is refused
// unless `overwrite`. Every setting, the scenario and its stream at the rate
// are checked before any work (InputError).
void Collect(const CollectSettings& settings, const std::string& out, bool overwrite = false);
// The buffer's bytes, collected in memory (what Collect writes); `checked` is
// called once the settings, the scenario and its stream are checked.
std::string CollectBufferBytes(const CollectSettings& settings,
                               const std::function<void()>& checked = {});

// The buffers in one (atomically); an existing `out` is refused unless
// `overwrite`. Throws InputError for a buffer that cannot be read or merged.
void Merge(const std::vector<std::string>& inputs, const std::string& out, bool overwrite = false);

struct LearnSettings {
  std::string buffer;
  LearnedPolicyKind kind = LearnedPolicyKind::kShared;
  CriticKind critic = CriticKind::kSet;
  long iterations = 100000;
  uint64_t seed = 1;
  std::string checkpoint;  // resumed from when it exists; empty: none
  long checkpoint_every = 10000;
  bool progress = false;
  std::string label;  // for progress lines
  // Polled every iteration: when set, Learn throws Interrupted and the
  // staged policy file is removed; a checkpoint already written stays to be
  // resumed from (null: never).
  const volatile std::sig_atomic_t* interrupted = nullptr;
};
// Writes the policy file to `out` (atomically; an existing `out` is refused
// unless `overwrite`). An existing checkpoint is resumed from only when it is
// one of this learning (MajaDdpg::LoadCheckpoint); anything else there is
// refused untouched. The checkpoint is removed once the policy is written.
void Learn(const LearnSettings& settings, const std::string& out, bool overwrite = false);
// The policy file's text learnt from `buffer` (what Learn writes), with the
// checkpoint of `settings` if any; `own_checkpoint` says whether it was
// resumed from or written (Learn removes it then). `checked` is called once
// the checkpoint is checked.
std::string LearnPolicyText(const LearnSettings& settings, const ReplayBuffer& buffer,
                            bool& own_checkpoint, const std::function<void()>& checked = {});

struct EvaluateSettings {
  std::string scenario;
  std::string policy;  // a policy spec of the registry, e.g. cml:file=P
  std::vector<double> rates;
  int streams = 5;
  uint64_t first_seed = 900000;
  bool draws_streams = false;  // as CollectSettings::draws_streams
  // Polled between streams: when set, Interrupted is thrown (null: never).
  const volatile std::sig_atomic_t* interrupted = nullptr;
};
// Mean J per rate, in the order of `rates`. The settings, the policy and the
// streams are checked first (InputError).
std::vector<double> Evaluate(const EvaluateSettings& settings);
// The same for a policy file's text (settings.policy names it in messages).
std::vector<double> EvaluateModel(const EvaluateSettings& settings, const std::string& policy_text);

struct CmlSettings {
  std::string scenario;
  // --scenarios: a family of junctions (then `scenario` is empty), collected
  // and validated on every one, with the junction features (docs/design.md §8.3).
  std::vector<std::string> scenarios;
  std::vector<double> rates;
  // The rates the policies are chosen over (the paper's lab policy: trained on
  // 0.11 ... 0.2, chosen over 0.01 ... 0.2); empty: `rates`.
  std::vector<double> validation_rates;
  int phases = 5000;
  int policies = 10;
  long iterations = 100000;
  uint64_t seed = 1;
  int validation_streams = 5;
  LearnedPolicyKind kind = LearnedPolicyKind::kShared;
  CriticKind critic = CriticKind::kSet;
  RewardKind reward = RewardKind::kPaper;
  // The features the policy reads (docs/design.md §8.1): kJunction for one
  // policy of any junction.
  FeatureLayout features = FeatureLayout::kRemark6;
  int jobs = 2;
  bool progress = true;
  // Learn from this merged buffer instead of collecting one (e.g. cmlcen from
  // the buffer of a cml procedure: the tuples are off-policy data for both).
  std::string from_buffer;
  // The ranks of `mpirun -np N` (train_ranks.hpp): when active, each step's
  // tasks spread over them instead of `jobs` processes, and rank 0 writes
  // every file. Null or inactive: this process and its children.
  const TrainRanks* ranks = nullptr;
};
// DIR/train.json (the settings; a resumed procedure must match them),
// DIR/buffers/rate-R.imrb (a family's NAME-rate-R.imrb), DIR/merged.imrb (or settings.from_buffer),
// DIR/policies/seed-K.policy.json (DIR/checkpoints/ while learning), DIR/validation.csv and
// DIR/best.policy.json. Steps whose output exists are not redone. Every
// setting, the scenario's streams at every rate and the --from-buffer are
// checked before DIR is created (InputError).
void RunCml(const CmlSettings& settings, const std::string& dir);

}  // namespace intman::training
