// Collect-Merge-Learn (cml_procedure.hpp).
#include "cml_procedure.hpp"

#include <sys/wait.h>
#include <unistd.h>

#include <Eigen/Core>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <random>
#include <stdexcept>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "collector.hpp"
#include "maja_ddpg.hpp"
#include "replay_buffer.hpp"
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

// A rate list of an option: 1 ... kMaxRates entries, each within the
// scenario's bound (a rate to collect at is checked against its scenario's
// streams: CheckStreams).
void CheckRates(const std::string& option, const std::vector<double>& rates) {
  if (rates.empty()) throw InputError(option + ": give at least one rate");
  if (static_cast<long>(rates.size()) > train_limits::kMaxRates)
    throw InputError(
        fmt::format("{}: at most {} rates, got {}", option, train_limits::kMaxRates, rates.size()));
  for (double r : rates) CheckRange(option, r, 0, limits::kMaxRatePerLane, "robots/lane/s");
}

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
  if (c.from_buffer.empty() &&
      static_cast<long>(c.rates.size()) * c.phases > train_limits::kMaxMergedPhases)
    throw InputError(fmt::format(
        "--phases: {} rates x {} phases make a merged buffer of {} tuples; at most {} (fewer "
        "rates or phases)",
        c.rates.size(), c.phases, static_cast<long>(c.rates.size()) * c.phases,
        train_limits::kMaxMergedPhases));
  CheckCount("--policies", c.policies, 1, train_limits::kMaxPolicies);
  CheckCount("--iterations", c.iterations, 1, train_limits::kMaxIterations);
  CheckSeed("--seed", c.seed, 1, train_limits::kMaxCmlSeed);
  CheckCount("--validation-streams", c.validation_streams, 1, train_limits::kMaxStreams);
  CheckCount("--jobs", c.jobs, 1, train_limits::kMaxJobs);
}

// --from-buffer: a buffer of tuples of this scenario's layout and reward.
void CheckFromBuffer(const CmlSettings& c, const ScenarioConfig& sc, NetworkCache& networks) {
  const ReplayBuffer b = LoadBufferOf("--from-buffer", c.from_buffer);
  if (b.transitions.empty())
    throw InputError("--from-buffer " + c.from_buffer + ": holds no tuple to learn from");
  const ScenarioLayout layout = LayoutOf(sc, networks, c.reward);
  if (b.header.n_r != layout.n_r || !(b.header.scales == layout.scales))
    throw InputError(fmt::format(
        "--from-buffer {}: a buffer of scenario {} (N_r {}, its feature scales), not of the "
        "layout of --scenario {} (N_r {})",
        c.from_buffer, b.header.scenario, b.header.n_r, c.scenario, layout.n_r));
  if (b.header.reward != RewardName(c.reward))
    throw InputError(
        fmt::format("--from-buffer {}: its tuples were rewarded by {}, not by --reward {}",
                    c.from_buffer, b.header.reward, RewardName(c.reward)));
}

}  // namespace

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

void Collect(const CollectSettings& c, const std::string& out, bool overwrite) {
  CheckCollectSettings(c);
  RefuseOutputFile(out, "--out", overwrite);
  const auto start = std::chrono::steady_clock::now();
  const ScenarioConfig sc = LoadScenario(ResolveScenarioPath(c.scenario));
  NetworkCache networks;
  CheckStreams(sc, {c.rate}, c.seed * 100000, "--rate", networks, /*min_robots=*/1.0);
  const ScenarioLayout layout = LayoutOf(sc, networks, c.reward);
  OutputFile file(out, "--out", overwrite);
  DdpgConfig dc;
  dc.kind = c.kind;
  dc.critic = c.critic;
  dc.n_r = layout.n_r;
  dc.seed = c.seed;
  MajaDdpg learner(dc);
  ReplayBuffer buffer;
  buffer.header.scenario = layout.scenario;
  buffer.header.rates = {c.rate};
  buffer.header.n_r = layout.n_r;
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
  file.stream() << SerializeReplayBuffer(buffer);
  file.Commit();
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
  const auto start = std::chrono::steady_clock::now();
  const ReplayBuffer buffer = LoadBufferOf("--buffer", l.buffer);
  if (buffer.transitions.empty())
    throw InputError("--buffer " + l.buffer + ": holds no tuple to learn from");
  DdpgConfig dc;
  dc.kind = l.kind;
  dc.critic = l.critic;
  dc.n_r = buffer.header.n_r;
  dc.seed = l.seed;
  MajaDdpg learner(dc);
  learner.SetData(buffer.transitions);
  // Only a checkpoint of this learning is resumed from (and so removed at the
  // end); anything else at the path is refused as it is.
  bool own_checkpoint = false;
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
  OutputFile file(out, "--out", overwrite);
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
  file.stream() << SerializeLearnedPolicy(model);
  file.Commit();
  if (own_checkpoint) {
    std::error_code ec;
    fs::remove(l.checkpoint, ec);  // the learner's own checkpoint
  }
}

std::vector<double> Evaluate(const EvaluateSettings& e) {
  CheckEvaluateSettings(e);
  const ScenarioConfig sc = LoadScenario(ResolveScenarioPath(e.scenario));
  NetworkCache networks;
  CheckStreams(sc, e.rates, e.first_seed, "--rates", networks);
  CheckPolicy(AtRate(sc, e.rates.front(), e.first_seed), e.policy, networks);
  std::vector<double> means;
  for (double rate : e.rates) {
    double sum = 0;
    for (int n = 0; n < e.streams; ++n) {
      const RunResult r = EvaluateStream(AtRate(sc, rate, e.first_seed + n), e.policy, networks);
      if (r.safety_violations > 0)
        throw std::runtime_error(fmt::format("evaluate: a safety violation at rate {}, seed {}: {}",
                                             rate, e.first_seed + n, r.first_violation));
      sum += r.metrics.objective;
    }
    means.push_back(sum / e.streams);
  }
  return means;
}

namespace {

// train.json: the settings that name a procedure (a resumed one must match).
json CmlSettingsJson(const CmlSettings& c) {
  json settings = {{"program", "intman-train cml"},
                   {"scenario", c.scenario},
                   {"rates", c.rates},
                   {"phases", c.phases},
                   {"policies", c.policies},
                   {"iterations", c.iterations},
                   {"seed", c.seed},
                   {"validation_streams", c.validation_streams},
                   {"kind", KindName(c.kind)},
                   {"critic", CriticName(c.critic)},
                   {"reward", RewardName(c.reward)}};
  if (!c.from_buffer.empty()) settings["from_buffer"] = c.from_buffer;
  if (!c.validation_rates.empty()) settings["validation_rates"] = c.validation_rates;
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

// The scenario, its streams at every rate and the buffer to learn from,
// checked before anything is written.
void CheckCmlInputs(const CmlSettings& c) {
  const ScenarioConfig sc = LoadScenario(ResolveScenarioPath(c.scenario));
  NetworkCache networks;
  if (c.from_buffer.empty())
    CheckStreams(sc, c.rates, 10 * c.seed * 100000, "--rates", networks, /*min_robots=*/1.0);
  else
    CheckFromBuffer(c, sc, networks);
  CheckStreams(sc, ValidationRates(c), EvaluateSettings{}.first_seed,
               c.validation_rates.empty() ? "--rates" : "--validation-rates", networks);
}

// Collect: one buffer per rate, in parallel; then merge them. Gives the merged buffer.
std::string CollectAndMerge(const CmlSettings& c, const fs::path& dir,
                            std::chrono::steady_clock::time_point start) {
  std::vector<std::function<void()>> tasks;
  std::vector<std::string> buffers;
  for (size_t i = 0; i < c.rates.size(); ++i) {
    const std::string path =
        (dir / "buffers" / ("rate-" + RateText(c.rates[i]) + ".imrb")).string();
    buffers.push_back(path);
    if (fs::exists(path)) continue;
    CollectSettings cs;
    cs.scenario = c.scenario;
    cs.rate = c.rates[i];
    cs.phases = c.phases;
    cs.seed = 10 * c.seed + i;  // >= 10; rates apart
    cs.kind = c.kind;
    cs.critic = c.critic;
    cs.reward = c.reward;
    cs.progress = c.progress;
    tasks.push_back([cs, path] { Collect(cs, path); });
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
    const uint64_t seed = 1000 * c.seed + static_cast<uint64_t>(k);
    const std::string path = (dir / "policies" / fmt::format("seed-{}.policy.json", seed)).string();
    policies.push_back(path);
    if (fs::exists(path)) continue;
    LearnSettings ls;
    ls.buffer = merged;
    ls.kind = c.kind;
    ls.critic = c.critic;
    ls.iterations = c.iterations;
    ls.seed = seed;
    ls.checkpoint = (dir / "checkpoints" / fmt::format("seed-{}.ckpt", seed)).string();
    ls.progress = c.progress;
    ls.label = fmt::format("seed {}", seed);
    tasks.push_back([ls, path] { Learn(ls, path); });
  }
  RunInProcesses(tasks, c.jobs);
  return policies;
}

// Validate each policy on streams no collection saw, in parallel. Gives the
// result files, one per policy.
std::vector<std::string> ValidatePolicies(const CmlSettings& c, const fs::path& dir,
                                          const std::vector<std::string>& policies) {
  std::vector<std::function<void()>> tasks;
  const std::string spec_name = c.kind == LearnedPolicyKind::kShared ? "cml" : "cmlcen";
  std::vector<std::string> results;
  for (const std::string& p : policies) {
    const std::string out = (dir / "validation" / (fs::path(p).stem().string() + ".json")).string();
    results.push_back(out);
    if (fs::exists(out)) continue;
    EvaluateSettings es;
    es.scenario = c.scenario;
    es.policy = spec_name + ":file=" + p;
    es.rates = ValidationRates(c);
    es.streams = c.validation_streams;
    tasks.push_back([es, out] {
      const std::vector<double> j = Evaluate(es);
      WriteFileAtomically(
          out, json({{"policy", es.policy}, {"rates", es.rates}, {"mean_J", j}}).dump() + "\n");
    });
  }
  RunInProcesses(tasks, c.jobs);
  return results;
}

// validation.csv and best.policy.json: the policy with the largest sum over
// the rates of mean J (the first of equals).
void KeepBest(const CmlSettings& c, const fs::path& dir, const std::vector<std::string>& policies,
              const std::vector<std::string>& results,
              std::chrono::steady_clock::time_point start) {
  const std::vector<double>& chosen_over = ValidationRates(c);
  std::string csv = "policy,rate,mean_J\n";
  size_t best = 0;
  double best_sum = -1e300;
  for (size_t i = 0; i < results.size(); ++i) {
    const json r = json::parse(ReadWholeFile(results[i]));
    const auto j = r.at("mean_J").get<std::vector<double>>();
    double sum = 0;
    for (size_t k = 0; k < j.size(); ++k) {
      csv += fmt::format("{},{},{:.6f}\n", fs::path(policies[i]).filename().string(),
                         chosen_over[k], j[k]);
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

}  // namespace

void RunCml(const CmlSettings& c, const std::string& dir_text) {
  CheckCmlSettings(c);
  const json settings = CmlSettingsJson(c);
  CheckCmlDirectory(dir_text, settings);
  CheckCmlInputs(c);
  const fs::path dir(dir_text);
  for (const char* sub : {"buffers", "policies", "checkpoints", "validation"})
    fs::create_directories(dir / sub);
  const fs::path settings_file = dir / "train.json";
  if (!fs::exists(settings_file))
    WriteFileAtomically(settings_file.string(), settings.dump(2) + "\n");
  const auto start = std::chrono::steady_clock::now();
  const std::string merged = c.from_buffer.empty() ? CollectAndMerge(c, dir, start) : c.from_buffer;
  const std::vector<std::string> policies = LearnPolicies(c, dir, merged);
  if (c.progress)
    std::fprintf(stderr, "cml: %d policies learnt (%.1f s)\n", c.policies, Seconds(start));
  KeepBest(c, dir, policies, ValidatePolicies(c, dir, policies), start);
}

}  // namespace intman::training
