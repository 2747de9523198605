// Collect-Merge-Learn (cml_procedure.hpp).
#include "cml_procedure.hpp"

#include <sys/wait.h>
#include <unistd.h>

#include <Eigen/Core>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <optional>
#include <random>
#include <set>
#include <stdexcept>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "collector.hpp"
#include "compare/compare_inputs.hpp"
#include "compare/compare_jobs.hpp"
#include "maja_ddpg.hpp"
#include "replay_buffer.hpp"
#include "train_ranks.hpp"
#include "training_files.hpp"
#include "util/data_paths.hpp"
#include "util/input_error.hpp"
#include "util/interrupt.hpp"
#include "util/output_file.hpp"

namespace intman::training {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

const char* KindName(LearnedPolicyKind k) {
  return k == LearnedPolicyKind::kShared ? "shared" : "central";
}
const char* CriticName(CriticKind k) { return k == CriticKind::kSet ? "set" : "mlp"; }

double Seconds(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
}

// Runs the tasks in at most `jobs` child processes at a time (libtorch is
// first touched in the children; the parent only waits). Throws when any
// task failed, after all have ended.
void RunInProcesses(const std::vector<std::function<void()>>& tasks, int jobs) {
  std::fflush(nullptr);
  size_t next = 0;
  int running = 0, failed = 0;
  while (next < tasks.size() || running > 0) {
    while (running < std::max(1, jobs) && next < tasks.size()) {
      const pid_t pid = fork();
      if (pid < 0) throw std::runtime_error("fork failed");
      if (pid == 0) {
        int rc = 0;
        try {
          tasks[next]();
        } catch (const std::exception& e) {
          std::fprintf(stderr, "intman-train: error: %s\n", e.what());
          rc = 1;
        }
        std::fflush(nullptr);
        _exit(rc);
      }
      ++next;
      ++running;
    }
    int status = 0;
    if (wait(&status) > 0) {
      --running;
      if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) ++failed;
    }
  }
  if (failed > 0)
    throw std::runtime_error(fmt::format("{} of {} tasks failed", failed, tasks.size()));
}

std::string RateText(double rate) { return fmt::format("{:.4g}", rate); }

// Collection ends when the buffer is full; this many streams without filling
// it means the rate brings (almost) no robots, which CheckStreams refuses up
// front: a guard against a stream that never ends the loop, not a bound.
long MaxCollectionStreams(long phases) { return 20 * phases + 1000; }

// The buffer `path` named by `option`, or InputError "OPTION PATH: ...".
ReplayBuffer LoadBufferOf(const std::string& option, const std::string& path) {
  try {
    return LoadReplayBuffer(path);
  } catch (const std::invalid_argument& e) {
    throw InputError(option.empty() ? std::string(e.what()) : option + " " + e.what());
  }
}

void RefuseOutputFile(const std::string& path, const std::string& option, bool overwrite) {
  if (auto why = OutputFileRefusal(path, option, overwrite)) throw InputError(*why);
}

// Whether two paths name one file (either may not exist yet).
bool SameFile(const std::string& a, const std::string& b) {
  std::error_code ec;
  const fs::path ca = fs::weakly_canonical(a, ec);
  if (ec) return a == b;
  const fs::path cb = fs::weakly_canonical(b, ec);
  if (ec) return a == b;
  return ca == cb;
}

void CheckCollectSettings(const CollectSettings& c) {
  CheckRange("--rate", c.rate, 0, limits::kMaxRatePerLane, "robots/lane/s");
  CheckCount("--phases", c.phases, 1, train_limits::kMaxPhases);
  CheckSeed("--seed", c.seed, train_limits::kMinCollectSeed, train_limits::kMaxCollectSeed);
  for (double v : {c.noise_sigma, c.noise_sigma_end, c.noise_theta})
    if (!std::isfinite(v) || !(v > 0)) throw std::invalid_argument("collect: noise must be > 0");
}

void CheckLearnSettings(const LearnSettings& l) {
  CheckCount("--iterations", l.iterations, 1, train_limits::kMaxIterations);
  CheckCount("--checkpoint-every", l.checkpoint_every, 0, train_limits::kMaxIterations);
}

void CheckEvaluateSettings(const EvaluateSettings& e) {
  CheckRates("--rates", e.rates);
  CheckCount("--streams", e.streams, 1, train_limits::kMaxStreams);
  CheckSeed("--first-seed", e.first_seed, 0, train_limits::kMaxFirstSeed);
}

// Mean J per rate of the validation streams of `e`, each run by `run_stream`.
std::vector<double> MeanObjectives(
    const EvaluateSettings& e, const ScenarioConfig& sc,
    const std::function<RunResult(const ScenarioConfig&)>& run_stream) {
  std::vector<double> means;
  for (double rate : e.rates) {
    double sum = 0;
    for (int n = 0; n < e.streams; ++n) {
      ThrowIfInterrupted(e.interrupted);
      const RunResult r = run_stream(AtRate(sc, rate, e.first_seed + n));
      if (r.safety_violations > 0)
        throw std::runtime_error(fmt::format("evaluate: a safety violation at rate {}, seed {}: {}",
                                             rate, e.first_seed + n, r.first_violation));
      sum += r.metrics.objective;
    }
    means.push_back(sum / e.streams);
  }
  return means;
}

void CheckCmlSettings(const CmlSettings& c) {
  CheckRates("--rates", c.rates);
  if (!c.validation_rates.empty()) CheckRates("--validation-rates", c.validation_rates);
  for (size_t i = 0; i < c.rates.size(); ++i)
    for (size_t k = 0; k < i; ++k)
      if (RateText(c.rates[i]) == RateText(c.rates[k]))
        throw InputError(fmt::format(
            "--rates: {} and {} are one rate to 4 digits (one buffer, rate-{}.imrb); give each "
            "rate once",
            c.rates[k], c.rates[i], RateText(c.rates[i])));
  CheckCount("--phases", c.phases, 1, train_limits::kMaxPhases);
  if (c.scenarios.size() > static_cast<size_t>(train_limits::kMaxScenarios))
    throw InputError(fmt::format("--scenarios: {} scenarios; at most {}", c.scenarios.size(),
                                 train_limits::kMaxScenarios));
  const long buffers = static_cast<long>(c.rates.size() * std::max<size_t>(1, c.scenarios.size()));
  if (c.from_buffer.empty() && buffers * c.phases > train_limits::kMaxMergedPhases)
    throw InputError(fmt::format(
        "--phases: {} buffers (scenarios x rates) x {} phases make a merged buffer of {} tuples; "
        "at most {} (fewer rates or phases)",
        buffers, c.phases, buffers * c.phases, train_limits::kMaxMergedPhases));
  CheckCount("--policies", c.policies, 1, train_limits::kMaxPolicies);
  CheckCount("--iterations", c.iterations, 1, train_limits::kMaxIterations);
  CheckSeed("--seed", c.seed, 1, train_limits::kMaxCmlSeed);
  CheckCount("--validation-streams", c.validation_streams, 1, train_limits::kMaxStreams);
  CheckCount("--jobs", c.jobs, 1, train_limits::kMaxJobs);
}

// --from-buffer: a buffer of tuples of this scenario's layout and reward.
void CheckFromBuffer(const CmlSettings& c, const ScenarioLayout& layout) {
  const ReplayBuffer b = LoadBufferOf("--from-buffer", c.from_buffer);
  if (b.transitions.empty())
    throw InputError("--from-buffer " + c.from_buffer + ": holds no tuple to learn from");
  if (b.header.n_r != layout.n_r || !(b.header.scales == layout.scales))
    throw InputError(fmt::format(
        "--from-buffer {}: a buffer of scenario {} (N_r {}, its feature scales), not of the "
        "layout of {} {} (N_r {})",
        c.from_buffer, b.header.scenario, b.header.n_r,
        c.scenarios.empty() ? "--scenario" : "--scenarios", layout.scenario, layout.n_r));
  if (b.header.reward != RewardName(c.reward))
    throw InputError(
        fmt::format("--from-buffer {}: its tuples were rewarded by {}, not by --reward {}",
                    c.from_buffer, b.header.reward, RewardName(c.reward)));
}

}  // namespace

void CheckRates(const std::string& option, const std::vector<double>& rates) {
  if (rates.empty()) throw InputError(option + ": give at least one rate");
  if (static_cast<long>(rates.size()) > train_limits::kMaxRates)
    throw InputError(
        fmt::format("{}: at most {} rates, got {}", option, train_limits::kMaxRates, rates.size()));
  for (double r : rates) CheckRange(option, r, 0, limits::kMaxRatePerLane, "robots/lane/s");
}

void CheckRange(const std::string& option, double value, double min, double max,
                const std::string& unit) {
  if (std::isfinite(value) && value >= min && value <= max) return;
  throw InputError(fmt::format("{}: must be from {} to {}{}, got {}", option, min, max,
                               unit.empty() ? "" : " " + unit, value));
}

void CheckCount(const std::string& option, long long value, long long min, long long max) {
  if (value >= min && value <= max) return;
  throw InputError(
      fmt::format("{}: must be an integer from {} to {}, got {}", option, min, max, value));
}

void CheckSeed(const std::string& option, uint64_t value, uint64_t min, uint64_t max) {
  if (value >= min && value <= max) return;
  throw InputError(fmt::format(
      "{}: must be a seed from {} to {}{}, got {}", option, min, max,
      min >= 10 && option == "--seed" ? " (its streams then avoid the test seeds)" : "", value));
}

// The scenario `spec` names; a scenario grid's member without its route file
// (CollectSettings::draws_streams).
ScenarioConfig LoadTrainingScenario(const std::string& spec, bool draws_streams) {
  ScenarioConfig sc = LoadScenario(ResolveScenarioPath(spec));
  if (draws_streams) sc.routes.clear();
  return sc;
}

std::string CollectBufferBytes(const CollectSettings& c, const std::function<void()>& checked) {
  CheckCollectSettings(c);
  const auto start = std::chrono::steady_clock::now();
  const ScenarioConfig sc = LoadTrainingScenario(c.scenario, c.draws_streams);
  NetworkCache networks(c.interrupted);
  CheckStreams(sc, {c.rate}, c.seed * 100000, "--rate", networks, /*min_robots=*/1.0);
  ScenarioLayout layout = LayoutOf(sc, networks, c.reward, c.features);
  if (c.n_r > 0) {
    if (c.n_r < layout.n_r)
      throw std::logic_error(
          fmt::format("collect: N_r {} is less than scenario {}'s {}", c.n_r, sc.name, layout.n_r));
    layout.n_r = c.n_r;
  }
  if (checked) checked();
  DdpgConfig dc;
  dc.kind = c.kind;
  dc.critic = c.critic;
  dc.n_r = layout.n_r;
  dc.seed = c.seed;
  MajaDdpg learner(dc);
  if (!c.initial_policy.empty()) learner.InitActorFrom(LoadLearnedPolicy(c.initial_policy));
  ReplayBuffer buffer;
  buffer.header.scenario = layout.scenario;
  buffer.header.rates = {c.rate};
  buffer.header.n_r = layout.n_r;
  buffer.header.feature_layout = FeatureLayoutId(layout.scales.layout);
  buffer.header.scales = layout.scales;
  buffer.header.seed = c.seed;
  buffer.header.reward = RewardName(c.reward);

  // Ornstein-Uhlenbeck noise on the joint action, its σ decaying
  // geometrically from noise_sigma to noise_sigma_end over the phases.
  std::mt19937_64 noise_rng(c.seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::vector<double> ou(static_cast<size_t>(layout.n_r), 0.0);
  double sigma = c.noise_sigma;
  const double decay = std::pow(c.noise_sigma_end / c.noise_sigma, 1.0 / c.phases);
  const ActFunction act = [&](const std::vector<float>& state, int n_real) {
    ThrowIfInterrupted(c.interrupted);  // every phase: a stream can take seconds
    std::vector<float> a = learner.Act(state, n_real);
    for (int i = 0; i < n_real; ++i) {
      ou[i] += c.noise_theta * (0.0 - ou[i]) + sigma * normal(noise_rng);
      a[i] += static_cast<float>(ou[i]);
    }
    sigma *= decay;
    return a;
  };
  for (uint64_t n = 0; static_cast<int>(buffer.transitions.size()) < c.phases; ++n) {
    ThrowIfInterrupted(c.interrupted);
    if (n >= static_cast<uint64_t>(MaxCollectionStreams(c.phases)))
      throw std::runtime_error(
          fmt::format("collect: {} streams at rate {} gave only {} of {} phases", n,
                      RateText(c.rate), buffer.transitions.size(), c.phases));
    const ScenarioConfig stream = AtRate(sc, c.rate, c.seed * 100000 + n);
    CollectedStream s = CollectStream(stream, layout, networks, act);
    if (s.result.safety_violations > 0)
      throw std::runtime_error(fmt::format("collect: stream {} had a safety violation: {}",
                                           stream.seed, s.result.first_violation));
    const size_t room = static_cast<size_t>(c.phases) - buffer.transitions.size();
    if (s.transitions.size() > room) s.transitions.resize(room);
    const size_t added = s.transitions.size();
    for (Transition& t : s.transitions) buffer.transitions.push_back(std::move(t));
    if (c.online && !buffer.transitions.empty()) {
      learner.SetData(buffer.transitions);
      for (size_t u = 0; u < added; ++u) {
        ThrowIfInterrupted(c.interrupted);
        learner.Update();
      }
    }
    if (c.progress)
      std::fprintf(stderr, "collect %s rate %s: %zu/%d phases (%llu streams, %.1f s)\n",
                   layout.scenario.c_str(), RateText(c.rate).c_str(), buffer.transitions.size(),
                   c.phases, static_cast<unsigned long long>(n + 1), Seconds(start));
  }
  buffer.header.count = static_cast<long>(buffer.transitions.size());
  return SerializeReplayBuffer(buffer);
}

void Collect(const CollectSettings& c, const std::string& out, bool overwrite) {
  CheckCollectSettings(c);
  RefuseOutputFile(out, "--out", overwrite);
  std::optional<OutputFile> file;  // staged once the settings and the scenario are checked
  const std::string bytes = CollectBufferBytes(c, [&] { file.emplace(out, "--out", overwrite); });
  file->stream() << bytes;
  file->Commit();
}

void Merge(const std::vector<std::string>& inputs, const std::string& out, bool overwrite) {
  if (inputs.empty()) throw InputError("merge: give at least one buffer to merge");
  RefuseOutputFile(out, "--out", overwrite);
  std::vector<ReplayBuffer> buffers;
  for (const std::string& p : inputs) buffers.push_back(LoadBufferOf("", p));
  ReplayBuffer merged;
  try {
    merged = MergeReplayBuffers(buffers, inputs);
  } catch (const std::invalid_argument& e) {
    throw InputError(e.what());
  }
  OutputFile file(out, "--out", overwrite);
  file.stream() << SerializeReplayBuffer(merged);
  file.Commit();
}

void Learn(const LearnSettings& l, const std::string& out, bool overwrite) {
  CheckLearnSettings(l);
  if (SameFile(out, l.buffer))
    throw InputError("--out " + out + ": is the --buffer it learns from; give another name");
  RefuseOutputFile(out, "--out", overwrite);
  if (!l.checkpoint.empty()) {
    if (SameFile(l.checkpoint, out) || SameFile(l.checkpoint, l.buffer))
      throw InputError("--checkpoint " + l.checkpoint +
                       ": is also the --out or the --buffer; give a file of its own");
    // A checkpoint is replaced as learning goes on: a regular file or none.
    RefuseOutputFile(l.checkpoint, "--checkpoint", /*overwrite=*/true);
  }
  const ReplayBuffer buffer = LoadBufferOf("--buffer", l.buffer);
  if (buffer.transitions.empty())
    throw InputError("--buffer " + l.buffer + ": holds no tuple to learn from");
  std::optional<OutputFile> file;  // staged once the checkpoint is checked
  bool own_checkpoint = false;
  const std::string text =
      LearnPolicyText(l, buffer, own_checkpoint, [&] { file.emplace(out, "--out", overwrite); });
  file->stream() << text;
  file->Commit();
  if (own_checkpoint) {
    std::error_code ec;
    fs::remove(l.checkpoint, ec);  // the learner's own checkpoint
  }
}

std::string LearnPolicyText(const LearnSettings& l, const ReplayBuffer& buffer,
                            bool& own_checkpoint, const std::function<void()>& checked) {
  CheckLearnSettings(l);
  const auto start = std::chrono::steady_clock::now();
  DdpgConfig dc;
  dc.kind = l.kind;
  dc.critic = l.critic;
  dc.n_r = buffer.header.n_r;
  dc.seed = l.seed;
  MajaDdpg learner(dc);
  learner.SetData(buffer.transitions);
  // Only a checkpoint of this learning is resumed from (and so removed at the
  // end); anything else at the path is refused as it is.
  own_checkpoint = false;
  if (!l.checkpoint.empty() && fs::exists(l.checkpoint)) {
    try {
      learner.LoadCheckpoint(l.checkpoint);
    } catch (const std::invalid_argument& e) {
      throw InputError(std::string("--checkpoint ") + e.what());
    }
    if (learner.iterations() > l.iterations)
      throw InputError(fmt::format(
          "--checkpoint {}: holds {} iterations, more than --iterations {} (nothing was changed)",
          l.checkpoint, learner.iterations(), l.iterations));
    own_checkpoint = true;
  }
  if (checked) checked();
  UpdateStats stats;
  while (learner.iterations() < l.iterations) {
    ThrowIfInterrupted(l.interrupted);
    stats = learner.Update();
    const long it = learner.iterations();
    if (!l.checkpoint.empty() && l.checkpoint_every > 0 && it % l.checkpoint_every == 0 &&
        it < l.iterations) {
      learner.SaveCheckpoint(l.checkpoint);
      own_checkpoint = true;
    }
    if (l.progress && (it % 10000 == 0 || it == l.iterations))
      std::fprintf(stderr, "learn %s: %ld/%ld iterations, critic loss %.4g, Q %.4g (%.1f s)\n",
                   l.label.c_str(), it, l.iterations, stats.critic_loss, stats.actor_objective,
                   Seconds(start));
  }
  const json meta = {{"scenario", buffer.header.scenario},
                     {"rates", buffer.header.rates},
                     {"iterations", l.iterations},
                     {"seed", l.seed},
                     {"kind", KindName(l.kind)},
                     {"critic", CriticName(l.critic)},
                     {"buffer",
                      {{"tuples", buffer.header.count},
                       {"collection_seed", buffer.header.seed},
                       {"reward", buffer.header.reward}}},
                     {"hyperparameters",
                      {{"batch", dc.batch},
                       {"actor_lr", dc.actor_lr},
                       {"critic_lr", dc.critic_lr},
                       {"polyak", dc.polyak},
                       {"gamma", dc.gamma},
                       {"reward_scale", dc.reward_scale}}},
                     {"libraries",
                      {{"libtorch", TorchVersion()},
                       {"eigen", fmt::format("{}.{}.{}", EIGEN_WORLD_VERSION, EIGEN_MAJOR_VERSION,
                                             EIGEN_MINOR_VERSION)}}},
                     {"program", "intman-train " INTMAN_TRAIN_VERSION}};
  const LearnedPolicyModel model = learner.ExportPolicy(buffer.header.scales, meta.dump());
  return SerializeLearnedPolicy(model);
}

std::vector<double> Evaluate(const EvaluateSettings& e) {
  CheckEvaluateSettings(e);
  const ScenarioConfig sc = LoadTrainingScenario(e.scenario, e.draws_streams);
  NetworkCache networks(e.interrupted);
  CheckStreams(sc, e.rates, e.first_seed, "--rates", networks);
  CheckPolicy(AtRate(sc, e.rates.front(), e.first_seed), e.policy, networks);
  return MeanObjectives(e, sc, [&](const ScenarioConfig& stream) {
    return EvaluateStream(stream, e.policy, networks);
  });
}

std::vector<double> EvaluateModel(const EvaluateSettings& e, const std::string& policy_text) {
  CheckEvaluateSettings(e);
  const LearnedPolicyModel model = ParseLearnedPolicy(policy_text, e.policy);
  const ScenarioConfig sc = LoadTrainingScenario(e.scenario, e.draws_streams);
  NetworkCache networks(e.interrupted);
  CheckStreams(sc, e.rates, e.first_seed, "--rates", networks);
  // The policy's name in the spec (cml or cmlcen) takes a model of its kind.
  const std::string name = e.policy.substr(0, e.policy.find(':'));
  if ((name == "cmlcen") != (model.kind == LearnedPolicyKind::kCentral))
    throw std::invalid_argument(e.policy + ": kind: not the kind of policy '" + name + "' takes");
  return MeanObjectives(e, sc, [&](const ScenarioConfig& stream) {
    return EvaluateStream(stream, std::make_unique<LearnedPrecedencePolicy>(name, model), networks);
  });
}

namespace {

// train.json: the settings that name a procedure (a resumed one must match).
json GridMembersJson(const CmlSettings& c);

json CmlSettingsJson(const CmlSettings& c) {
  json settings = {{"program", "intman-train cml"},
                   {"rates", c.rates},
                   {"phases", c.phases},
                   {"policies", c.policies},
                   {"iterations", c.iterations},
                   {"seed", c.seed},
                   {"validation_streams", c.validation_streams},
                   {"kind", KindName(c.kind)},
                   {"critic", CriticName(c.critic)},
                   {"reward", RewardName(c.reward)}};
  if (c.scenarios.empty())
    settings["scenario"] = c.scenario;
  else
    settings["scenarios"] = c.scenarios;
  if (c.features != FeatureLayout::kRemark6) settings["features"] = FeatureLayoutId(c.features);
  if (!c.from_buffer.empty()) settings["from_buffer"] = c.from_buffer;
  if (!c.validation_rates.empty()) settings["validation_rates"] = c.validation_rates;
  // A grid regenerated in place is another family: its members are recorded.
  if (json members = GridMembersJson(c); !members.empty()) settings["grid_members"] = members;
  return settings;
}

// --out is a new or empty directory, or one of this very procedure (resumed).
void CheckCmlDirectory(const std::string& dir_text, const json& settings) {
  if (dir_text.empty()) throw InputError("--out: an empty directory name");
  const fs::path dir(dir_text);
  std::error_code ec;
  if (fs::exists(fs::symlink_status(dir, ec)) && !fs::is_directory(dir, ec))
    throw InputError("--out " + dir_text + ": exists and is not a directory (give another name)");
  const fs::path settings_file = dir / "train.json";
  if (fs::exists(settings_file)) {
    json found;
    try {
      found = json::parse(ReadWholeFile(settings_file.string()));
    } catch (const std::invalid_argument& e) {
      throw InputError(
          fmt::format("--out {}: {} (not a directory of intman-train cml)", dir_text, e.what()));
    } catch (const json::exception&) {
      throw InputError(settings_file.string() + ": not JSON (not a directory of intman-train cml)");
    }
    if (found != settings)
      throw InputError(dir_text +
                       ": holds a CML procedure with other settings; give another --out, or the "
                       "same settings to resume it");
  } else if (fs::exists(dir) && !fs::is_empty(dir, ec)) {
    throw InputError("--out " + dir_text +
                     ": exists and holds no procedure of intman-train (nothing was changed)");
  }
}

// The rates validation chooses over.
const std::vector<double>& ValidationRates(const CmlSettings& c) {
  return c.validation_rates.empty() ? c.rates : c.validation_rates;
}

// A scenario of the procedure: what --scenario or --scenarios names, or a
// member of a scenario grid that --scenarios names (its directory).
struct FamilyMember {
  std::string spec;
  bool from_grid = false;  // its streams are drawn (CollectSettings::draws_streams)
};

// Does `spec` name a scenario grid of `intman scenario generate` (its
// manifest.json, or its directory)? A preset name wins over a directory of
// that name, as in ResolveScenarioPath.
bool IsScenarioGrid(const std::string& spec) {
  std::error_code ec;
  const fs::path p(spec);
  if (fs::is_regular_file(p, ec)) return p.filename() == "manifest.json";
  if (!fs::is_directory(p, ec) || fs::exists(p / "scenario.toml", ec) ||
      !fs::is_regular_file(p / "manifest.json", ec))
    return false;
  try {
    ResolveScenarioPath(spec);  // a preset of that name
    return false;
  } catch (const InputError&) {
    return true;
  }
}

// What makes two members of a grid one junction and robot setting for
// training: the scenario but for its name, seed, route file, traffic keys and
// policy (collection and validation set their own), and the bytes of its
// network (each directory holds a copy).
std::string TrainingIdentity(ScenarioConfig sc) {
  std::ifstream net(ResolveNetworkPath(sc.network), std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(net)), std::istreambuf_iterator<char>());
  sc.name.clear();
  sc.description.clear();
  sc.seed = 0;
  sc.routes.clear();
  sc.network.clear();
  sc.traffic = TrafficConfig{};  // collection and validation draw homogeneous streams (AtRate)
  sc.policy.clear();             // the policy is the actor's
  sc.policy_file.clear();
  return ScenarioToToml(sc) + bytes;
}

// The scenarios of a procedure: --scenario's one, or --scenarios' family with
// each scenario grid in it (a manifest.json of `intman scenario generate`, or
// its directory) replaced by its members, one per setting its rates and seeds
// leave apart (docs/design.md §8.3, Families).
std::vector<FamilyMember> Scenarios(const CmlSettings& c) {
  if (c.scenarios.empty()) return {{c.scenario, false}};
  std::vector<FamilyMember> out;
  for (const std::string& spec : c.scenarios) {
    if (!IsScenarioGrid(spec)) {
      out.push_back({spec, false});
      continue;
    }
    std::set<std::string> seen;
    for (const std::string& m : ExpandScenarioManifests({spec}))
      if (seen.insert(TrainingIdentity(LoadScenario(ResolveScenarioPath(m)))).second)
        out.push_back({m, true});
  }
  return out;
}

// Each member of the grids in --scenarios: its directory and the hashes of
// its scenario and network files (empty: no grid).
json GridMembersJson(const CmlSettings& c) {
  json out = json::array();
  for (const FamilyMember& m : Scenarios(c)) {
    if (!m.from_grid) continue;
    const ScenarioConfig sc = LoadScenario(ResolveScenarioPath(m.spec));
    out.push_back({{"scenario", m.spec},
                   {"scenario_file", FileHash(ResolveScenarioPath(m.spec))},
                   {"network_file", FileHash(ResolveNetworkPath(sc.network))}});
  }
  return out;
}

// What the buffers of a procedure share: each scenario's name (a family's
// buffer files are named by it) and the joint state's layout, a family's N_r
// the largest of its junctions' (docs/design.md §8.3, Families).
struct CmlLayout {
  std::vector<FamilyMember> members;  // Scenarios(c), expanded once
  std::vector<ScenarioConfig> scenarios;
  ScenarioLayout layout;  // scenario: the names joined by '+'
  bool family = false;
};

CmlLayout CmlLayoutOf(const CmlSettings& c, NetworkCache& networks) {
  CmlLayout out;
  out.family = !c.scenarios.empty();
  if (out.family && c.features != FeatureLayout::kJunction)
    throw InputError(
        "--scenarios: a family of junctions needs --features junction (Remark 6's features are "
        "scaled by one junction)");
  out.members = Scenarios(c);
  const std::vector<FamilyMember>& members = out.members;
  if (members.size() > static_cast<size_t>(train_limits::kMaxScenarios))
    throw InputError(
        fmt::format("--scenarios: {} scenarios with the members of its grids; at most {}",
                    members.size(), train_limits::kMaxScenarios));
  if (const long tuples = static_cast<long>(members.size() * c.rates.size()) * c.phases;
      c.from_buffer.empty() && tuples > train_limits::kMaxMergedPhases)
    throw InputError(fmt::format(
        "--phases: {} scenarios with the members of its grids x {} rates x {} phases make a "
        "merged buffer of {} tuples; at most {} (fewer rates or phases)",
        members.size(), c.rates.size(), c.phases, tuples, train_limits::kMaxMergedPhases));
  std::vector<std::string> names, specs;
  for (const auto& [spec, from_grid] : members) {
    if (out.family && spec.empty()) throw InputError("--scenarios: an empty scenario name");
    const ScenarioConfig sc = LoadTrainingScenario(spec, from_grid);
    const ScenarioLayout l = LayoutOf(sc, networks, c.reward, c.features);
    if (out.family &&
        (sc.name.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ"
                                   "0123456789._-") != std::string::npos ||
         sc.name.front() == '.'))
      throw InputError(fmt::format(
          "--scenarios: {}: its name '{}' names its buffers: letters, digits, '.', '_' and '-' "
          "only (not '.' first)",
          spec, sc.name));
    if (!names.empty() && l.reward_horizon_s != out.layout.reward_horizon_s)
      throw InputError(fmt::format(
          "--scenarios: {} rewards over timing.reward_horizon_s = {} s, {} over {} s; a family's "
          "tuples share one reward",
          spec, l.reward_horizon_s, specs.front(), out.layout.reward_horizon_s));
    for (size_t k = 0; k < names.size(); ++k)
      if (names[k] == sc.name)
        throw InputError(fmt::format(
            "--scenarios: {} and {} are both named '{}' (their buffers are named by it); give "
            "each scenario its own name",
            specs[k], spec, sc.name));
    if (!names.empty() && !(l.scales == out.layout.scales))
      throw InputError(fmt::format(
          "--scenarios: {} scales the junction features otherwise than {} (its largest "
          "priority, timing.coordination_period_s or timing.horizon_s differ); a family shares "
          "them",
          spec, specs.front()));
    if (names.empty()) {
      out.layout = l;
    } else {
      out.layout.n_r = std::max(out.layout.n_r, l.n_r);
      out.layout.scenario += "+" + l.scenario;
    }
    names.push_back(sc.name);
    specs.push_back(spec);
    out.scenarios.push_back(sc);
  }
  return out;
}

// The scenarios, their streams at every rate and the buffer to learn from,
// checked before anything is written. Gives their layout.
CmlLayout CheckCmlInputs(const CmlSettings& c) {
  NetworkCache networks;
  CmlLayout family = CmlLayoutOf(c, networks);
  if (!c.from_buffer.empty()) CheckFromBuffer(c, family.layout);
  for (const ScenarioConfig& sc : family.scenarios) {
    if (c.from_buffer.empty())
      CheckStreams(sc, c.rates, 10 * c.seed * 100000, "--rates", networks, /*min_robots=*/1.0);
    CheckStreams(sc, ValidationRates(c), EvaluateSettings{}.first_seed,
                 c.validation_rates.empty() ? "--rates" : "--validation-rates", networks);
  }
  return family;
}

// Buffer b is scenario b / R's at rate b % R (R rates).
size_t BufferCount(const CmlSettings& c, const CmlLayout& family) {
  return family.members.size() * c.rates.size();
}

// The settings of buffer b, of policy k and of a policy's validation.
CollectSettings BufferSettings(const CmlSettings& c, const CmlLayout& family, size_t b) {
  CollectSettings cs;
  const FamilyMember& member = family.members[b / c.rates.size()];
  cs.scenario = member.spec;
  cs.draws_streams = member.from_grid;
  cs.rate = c.rates[b % c.rates.size()];
  cs.phases = c.phases;
  cs.seed = 10 * c.seed + b;  // >= 10; buffers apart
  cs.kind = c.kind;
  cs.critic = c.critic;
  cs.reward = c.reward;
  cs.features = c.features;
  cs.n_r = family.family ? family.layout.n_r : 0;
  cs.progress = c.progress;
  return cs;
}
std::string BufferPath(const CmlSettings& c, const CmlLayout& family, const fs::path& dir,
                       size_t b) {
  const std::string rate = "rate-" + RateText(c.rates[b % c.rates.size()]) + ".imrb";
  if (!family.family) return (dir / "buffers" / rate).string();
  return (dir / "buffers" / (family.scenarios[b / c.rates.size()].name + "-" + rate)).string();
}

uint64_t PolicySeed(const CmlSettings& c, int k) {
  return 1000 * c.seed + static_cast<uint64_t>(k);
}
std::string PolicyPath(const fs::path& dir, uint64_t seed) {
  return (dir / "policies" / fmt::format("seed-{}.policy.json", seed)).string();
}
std::string CheckpointPath(const fs::path& dir, uint64_t seed) {
  return (dir / "checkpoints" / fmt::format("seed-{}.ckpt", seed)).string();
}
LearnSettings PolicySettings(const CmlSettings& c, const fs::path& dir, const std::string& merged,
                             uint64_t seed) {
  LearnSettings ls;
  ls.buffer = merged;
  ls.kind = c.kind;
  ls.critic = c.critic;
  ls.iterations = c.iterations;
  ls.seed = seed;
  ls.checkpoint = CheckpointPath(dir, seed);
  ls.progress = c.progress;
  ls.label = fmt::format("seed {}", seed);
  return ls;
}

std::string ValidationPath(const fs::path& dir, const std::string& policy) {
  return (dir / "validation" / (fs::path(policy).stem().string() + ".json")).string();
}
// One per scenario of the procedure.
std::vector<EvaluateSettings> ValidationSettings(const CmlSettings& c, const CmlLayout& family,
                                                 const std::string& policy) {
  std::vector<EvaluateSettings> out;
  for (const auto& [scenario, from_grid] : family.members) {
    EvaluateSettings es;
    es.scenario = scenario;
    es.draws_streams = from_grid;
    es.policy = (c.kind == LearnedPolicyKind::kShared ? "cml" : "cmlcen") + (":file=" + policy);
    es.rates = ValidationRates(c);
    es.streams = c.validation_streams;
    out.push_back(es);
  }
  return out;
}
// The mean J of every scenario at every rate (scenario by scenario), each by
// `evaluate`, as the validation file's text; a family's names its scenarios.
std::string ValidationText(
    const CmlLayout& family, const std::vector<EvaluateSettings>& es,
    const std::function<std::vector<double>(const EvaluateSettings&)>& evaluate) {
  std::vector<double> mean_j;
  for (const EvaluateSettings& e : es)
    for (double j : evaluate(e)) mean_j.push_back(j);
  json text = {{"policy", es.front().policy}, {"rates", es.front().rates}, {"mean_J", mean_j}};
  if (family.family) {
    json names = json::array();
    for (const ScenarioConfig& sc : family.scenarios) names.push_back(sc.name);
    text["scenarios"] = names;
  }
  return text.dump() + "\n";
}

// Collect: one buffer per scenario and rate, in parallel; then merge them.
// Gives the merged buffer.
std::string CollectAndMerge(const CmlSettings& c, const CmlLayout& family, const fs::path& dir,
                            std::chrono::steady_clock::time_point start) {
  std::vector<std::function<void()>> tasks;
  std::vector<std::string> buffers;
  for (size_t b = 0; b < BufferCount(c, family); ++b) {
    const std::string path = BufferPath(c, family, dir, b);
    buffers.push_back(path);
    if (fs::exists(path)) continue;
    tasks.push_back([cs = BufferSettings(c, family, b), path] { Collect(cs, path); });
  }
  RunInProcesses(tasks, c.jobs);
  if (c.progress) std::fprintf(stderr, "cml: buffers collected (%.1f s)\n", Seconds(start));
  const std::string merged = (dir / "merged.imrb").string();
  if (!fs::exists(merged)) Merge(buffers, merged, /*overwrite=*/false);
  return merged;
}

// Learn: the policies from their seeds, in parallel. Gives their files.
std::vector<std::string> LearnPolicies(const CmlSettings& c, const fs::path& dir,
                                       const std::string& merged) {
  std::vector<std::function<void()>> tasks;
  std::vector<std::string> policies;
  for (int k = 1; k <= c.policies; ++k) {
    const uint64_t seed = PolicySeed(c, k);
    const std::string path = PolicyPath(dir, seed);
    policies.push_back(path);
    if (fs::exists(path)) continue;
    tasks.push_back([ls = PolicySettings(c, dir, merged, seed), path] { Learn(ls, path); });
  }
  RunInProcesses(tasks, c.jobs);
  return policies;
}

// Validate each policy on streams no collection saw, in parallel. Gives the
// result files, one per policy.
std::vector<std::string> ValidatePolicies(const CmlSettings& c, const CmlLayout& family,
                                          const fs::path& dir,
                                          const std::vector<std::string>& policies) {
  std::vector<std::function<void()>> tasks;
  std::vector<std::string> results;
  for (const std::string& p : policies) {
    const std::string out = ValidationPath(dir, p);
    results.push_back(out);
    if (fs::exists(out)) continue;
    tasks.push_back([&family, es = ValidationSettings(c, family, p), out] {
      WriteFileAtomically(out, ValidationText(family, es, Evaluate));
    });
  }
  RunInProcesses(tasks, c.jobs);
  return results;
}

// validation.csv and best.policy.json: the policy with the largest sum over
// the rates (and a family's scenarios) of mean J (the first of equals).
void KeepBest(const CmlSettings& c, const CmlLayout& family, const fs::path& dir,
              const std::vector<std::string>& policies, const std::vector<std::string>& results,
              std::chrono::steady_clock::time_point start) {
  const std::vector<double>& chosen_over = ValidationRates(c);
  std::string csv = family.family ? "policy,scenario,rate,mean_J\n" : "policy,rate,mean_J\n";
  size_t best = 0;
  double best_sum = -1e300;
  for (size_t i = 0; i < results.size(); ++i) {
    const json r = json::parse(ReadWholeFile(results[i]));
    const auto j = r.at("mean_J").get<std::vector<double>>();
    double sum = 0;
    for (size_t k = 0; k < j.size(); ++k) {
      const std::string policy = fs::path(policies[i]).filename().string();
      const double rate = chosen_over[k % chosen_over.size()];
      if (family.family)
        csv += fmt::format("{},{},{},{:.6f}\n", policy,
                           family.scenarios[k / chosen_over.size()].name, rate, j[k]);
      else
        csv += fmt::format("{},{},{:.6f}\n", policy, rate, j[k]);
      sum += j[k];
    }
    if (sum > best_sum) {
      best_sum = sum;
      best = i;
    }
  }
  WriteFileAtomically((dir / "validation.csv").string(), csv);
  WriteFileAtomically((dir / "best.policy.json").string(), ReadWholeFile(policies[best]));
  if (c.progress)
    std::fprintf(stderr, "cml: best %s (sum over the rates of mean J %.3f m), %.1f s in all\n",
                 policies[best].c_str(), best_sum, Seconds(start));
}

// Every setting, DIR and the inputs checked; DIR and its train.json made.
// Gives the scenarios' layout.
CmlLayout PrepareCml(const CmlSettings& c, const std::string& dir_text) {
  CheckCmlSettings(c);
  const json settings = CmlSettingsJson(c);
  CheckCmlDirectory(dir_text, settings);
  CmlLayout family = CheckCmlInputs(c);
  const fs::path dir(dir_text);
  for (const char* sub : {"buffers", "policies", "checkpoints", "validation"})
    fs::create_directories(dir / sub);
  const fs::path settings_file = dir / "train.json";
  if (!fs::exists(settings_file))
    WriteFileAtomically(settings_file.string(), settings.dump(2) + "\n");
  return family;
}

// ---- Under mpirun (docs/design.md §8.3): each step's tasks spread over the
// ranks. Rank 0 reads and writes every file; the others get what they need
// (the merged buffer, the policies to validate) and give back their results
// as bytes. A task is the same computation on whichever rank (its own seed,
// its own inputs), so the split changes where the work runs, never its files.

// A failure every rank knows of: rank 0 throws it as the one line of the job.
struct JobStopped {
  int status;
  std::string why;
};

// Ends the job on every rank when `status` (rank 0's) is not 0.
void Agree(const TrainRanks& ranks, int status, const std::string& why) {
  status = ranks.BroadcastStatus(status);
  if (status == 0) return;
  if (ranks.rank() != 0) throw RankStopped(status);
  throw JobStopped{status, why};
}

// Runs `f` on rank 0 alone; every rank learns whether it failed.
void OnRank0(const TrainRanks& ranks, const std::function<void()>& f) {
  int status = 0;
  std::string why;
  if (ranks.rank() == 0) try {
      f();
    } catch (const InputError& e) {
      status = 2;
      why = e.what();
    } catch (const std::exception& e) {
      status = 1;
      why = e.what();
    }
  Agree(ranks, status, why);
}

// Records: a status ('0' done, '1' failed, '2' bad input) and bytes, one
// after another in a message.
void PutRecord(std::string& out, char status, const std::string& bytes) {
  const uint64_t n = bytes.size();
  out += status;
  out.append(reinterpret_cast<const char*>(&n), sizeof n);
  out += bytes;
}
bool NextRecord(const std::string& in, size_t& at, char& status, std::string& bytes) {
  uint64_t n = 0;
  if (at + 1 + sizeof n > in.size()) return false;
  status = in[at];
  std::memcpy(&n, in.data() + at + 1, sizeof n);
  bytes = in.substr(at + 1 + sizeof n, n);
  at += 1 + sizeof n + n;
  return true;
}

// Which of `paths` rank 0 finds done, on every rank: they are not redone.
std::vector<bool> DoneOnRank0(const TrainRanks& ranks, const std::vector<std::string>& paths) {
  std::string mask;
  if (ranks.rank() == 0)
    for (const std::string& p : paths) mask += fs::exists(p) ? '1' : '0';
  mask = ranks.Broadcast(mask);
  std::vector<bool> done;
  for (char m : mask) done.push_back(m == '1');
  return done;
}

struct RankTask {
  std::string path;                  // the file it gives, on rank 0
  std::function<std::string()> run;  // its bytes
};

// The k-th task on rank k % N. Rank 0 writes the results in task order (and
// calls `written` with each task's index); when a task failed, the first
// failure in task order ends the job, after the results before it are kept.
void RunOverRanks(const TrainRanks& ranks, const std::vector<RankTask>& tasks,
                  const std::function<void(size_t)>& written = {}) {
  const int n = ranks.size();
  std::string mine;
  for (size_t k = static_cast<size_t>(ranks.rank()); k < tasks.size(); k += n) {
    char status = '0';
    std::string bytes;
    try {
      bytes = tasks[k].run();
    } catch (const InputError& e) {
      status = '2';
      bytes = e.what();
    } catch (const std::exception& e) {
      status = '1';
      bytes = e.what();
    }
    PutRecord(mine, status, bytes);
    if (status != '0') break;  // the job ends at this step's end
  }
  const std::vector<std::string> all = ranks.GatherToRank0(mine);
  int status = 0;
  std::string why;
  if (ranks.rank() == 0) try {
      std::vector<size_t> at(all.size(), 0);
      for (size_t k = 0; k < tasks.size() && status == 0; ++k) {
        const int r = static_cast<int>(k % n);
        char s = 0;
        std::string bytes;
        if (!NextRecord(all[r], at[r], s, bytes)) continue;  // its rank stopped before it
        if (s == '0') {
          WriteFileAtomically(tasks[k].path, bytes);
          if (written) written(k);
        } else {
          status = s - '0';
          why = fmt::format("MPI rank {} of {}: {}", r + 1, n, bytes);
        }
      }
    } catch (const std::exception& e) {
      status = 1;
      why = e.what();
    }
  Agree(ranks, status, why);
}

// Every rank has a task in some step: more ranks than that is a mistake.
void CheckRanksForWork(const CmlSettings& c, int ranks) {
  const size_t buffers = c.from_buffer.empty() ? Scenarios(c).size() * c.rates.size() : 0;
  const size_t most = std::max(buffers, static_cast<size_t>(c.policies));
  if (static_cast<size_t>(ranks) > most)
    throw InputError(fmt::format(
        "mpirun -np {}: more ranks than this procedure has tasks in any step ({} buffers, {} "
        "policies); give -np {} or fewer",
        ranks, buffers, c.policies, most));
}

void CollectOverRanks(const CmlSettings& c, const CmlLayout& family, const TrainRanks& ranks,
                      const fs::path& dir, std::chrono::steady_clock::time_point start) {
  std::vector<std::string> buffers;
  for (size_t b = 0; b < BufferCount(c, family); ++b)
    buffers.push_back(BufferPath(c, family, dir, b));
  const std::vector<bool> done = DoneOnRank0(ranks, buffers);
  std::vector<RankTask> tasks;
  for (size_t b = 0; b < buffers.size(); ++b)
    if (!done[b])
      tasks.push_back(
          {buffers[b], [cs = BufferSettings(c, family, b)] { return CollectBufferBytes(cs); }});
  RunOverRanks(ranks, tasks);
  if (c.progress) std::fprintf(stderr, "cml: buffers collected (%.1f s)\n", Seconds(start));
  const std::string merged = (dir / "merged.imrb").string();
  OnRank0(ranks, [&] {
    if (!fs::exists(merged)) Merge(buffers, merged, /*overwrite=*/false);
  });
}

std::vector<std::string> LearnOverRanks(const CmlSettings& c, const TrainRanks& ranks,
                                        const fs::path& dir, const std::string& merged) {
  std::vector<std::string> policies;
  for (int k = 1; k <= c.policies; ++k) policies.push_back(PolicyPath(dir, PolicySeed(c, k)));
  const std::vector<bool> done = DoneOnRank0(ranks, policies);
  if (std::all_of(done.begin(), done.end(), [](bool d) { return d; })) return policies;
  std::string bytes;
  OnRank0(ranks, [&] { bytes = ReadWholeFile(merged); });
  const ReplayBuffer buffer = ParseReplayBuffer(ranks.Broadcast(bytes), merged);
  std::vector<RankTask> tasks;
  std::vector<uint64_t> seeds;
  for (int k = 1; k <= c.policies; ++k) {
    if (done[k - 1]) continue;
    LearnSettings ls = PolicySettings(c, dir, merged, PolicySeed(c, k));
    // Checkpoints are files: rank 0's policies alone have them.
    if (ranks.rank() != 0) ls.checkpoint.clear();
    seeds.push_back(ls.seed);
    tasks.push_back({policies[k - 1], [ls, &buffer] {
                       bool own_checkpoint = false;
                       return LearnPolicyText(ls, buffer, own_checkpoint);
                     }});
  }
  RunOverRanks(ranks, tasks, [&](size_t k) {
    std::error_code ec;
    fs::remove(CheckpointPath(dir, seeds[k]), ec);  // its policy is written
  });
  return policies;
}

std::vector<std::string> ValidateOverRanks(const CmlSettings& c, const CmlLayout& family,
                                           const TrainRanks& ranks, const fs::path& dir,
                                           const std::vector<std::string>& policies) {
  std::vector<std::string> results;
  for (const std::string& p : policies) results.push_back(ValidationPath(dir, p));
  const std::vector<bool> done = DoneOnRank0(ranks, results);
  // The policies to validate, from rank 0's files to every rank.
  std::string texts;
  OnRank0(ranks, [&] {
    for (size_t i = 0; i < policies.size(); ++i)
      if (!done[i]) PutRecord(texts, '0', ReadWholeFile(policies[i]));
  });
  texts = ranks.Broadcast(texts);
  std::vector<RankTask> tasks;
  size_t at = 0;
  for (size_t i = 0; i < policies.size(); ++i) {
    if (done[i]) continue;
    char s = 0;
    std::string text;
    NextRecord(texts, at, s, text);
    tasks.push_back({results[i], [&family, es = ValidationSettings(c, family, policies[i]), text] {
                       return ValidationText(family, es, [&text](const EvaluateSettings& e) {
                         return EvaluateModel(e, text);
                       });
                     }});
  }
  RunOverRanks(ranks, tasks);
  return results;
}

// RunCml over the ranks: rank 0 checks and prepares DIR as a local run does,
// then every step spreads over the ranks.
void RunCmlSteps(const CmlSettings& given, const TrainRanks& ranks, const std::string& dir_text) {
  const fs::path dir(dir_text);
  OnRank0(ranks, [&] {
    CheckCmlSettings(given);
    CheckRanksForWork(given, ranks.size());  // before DIR is made
    PrepareCml(given, dir_text);
  });
  CmlSettings c = given;
  c.progress = given.progress && ranks.rank() == 0;  // rank 1 speaks for the job
  const auto start = std::chrono::steady_clock::now();
  NetworkCache networks;
  const CmlLayout family = CmlLayoutOf(c, networks);
  if (c.from_buffer.empty()) CollectOverRanks(c, family, ranks, dir, start);
  const std::string merged = c.from_buffer.empty() ? (dir / "merged.imrb").string() : c.from_buffer;
  const std::vector<std::string> policies = LearnOverRanks(c, ranks, dir, merged);
  if (c.progress)
    std::fprintf(stderr, "cml: %d policies learnt (%.1f s)\n", c.policies, Seconds(start));
  const std::vector<std::string> results = ValidateOverRanks(c, family, ranks, dir, policies);
  OnRank0(ranks, [&] { KeepBest(c, family, dir, policies, results, start); });
}

void RunCmlOverRanks(const CmlSettings& c, const TrainRanks& ranks, const std::string& dir_text) {
  try {
    RunCmlSteps(c, ranks, dir_text);
  } catch (const JobStopped& stop) {  // rank 0: every rank knows, and ends
    if (stop.status == 2) throw InputError(stop.why);
    throw std::runtime_error(stop.why);
  } catch (const RankStopped&) {
    throw;
  } catch (const std::exception& e) {
    // Outside a step's agreement (this rank alone): the others may wait for it.
    std::fprintf(stderr, "intman-train: error: MPI rank %d of %d: %s\n", ranks.rank() + 1,
                 ranks.size(), e.what());
    std::fflush(stderr);
    ranks.Abort(1);
  }
}

}  // namespace

void RunCml(const CmlSettings& c, const std::string& dir_text) {
  if (c.ranks != nullptr && c.ranks->active()) return RunCmlOverRanks(c, *c.ranks, dir_text);
  const CmlLayout family = PrepareCml(c, dir_text);
  const fs::path dir(dir_text);
  const auto start = std::chrono::steady_clock::now();
  const std::string merged =
      c.from_buffer.empty() ? CollectAndMerge(c, family, dir, start) : c.from_buffer;
  const std::vector<std::string> policies = LearnPolicies(c, dir, merged);
  if (c.progress)
    std::fprintf(stderr, "cml: %d policies learnt (%.1f s)\n", c.policies, Seconds(start));
  KeepBest(c, family, dir, policies, ValidatePolicies(c, family, dir, policies), start);
}

}  // namespace intman::training
