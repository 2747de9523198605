// intman-train finetune (finetune.hpp, docs/design.md §8.5).
#include "finetune.hpp"

#include <fmt/format.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <optional>

#include "collector.hpp"
#include "compare/compare_plots.hpp"
#include "intman/learned_policy.hpp"
#include "maja_ddpg.hpp"
#include "replay_buffer.hpp"
#include "run/prepared_run.hpp"
#include "scenario/scenario.hpp"
#include "util/data_paths.hpp"
#include "util/input_error.hpp"
#include "util/interrupt.hpp"
#include "util/output_directory.hpp"

namespace intman::training {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::ordered_json;
using Clock = std::chrono::steady_clock;

// The heuristics of the literature the curves are set against.
const std::vector<std::string> kHeuristics = {"fcfs", "cfifo", "ttr", "pdt", "cdt"};

double Mean(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return s / static_cast<double>(v.size());
}

double SecondsSince(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

// One point of a learning curve: the policy after `iterations`, evaluated.
struct CurvePoint {
  long iterations = 0;
  double collection_s = 0, learning_s = 0;  // training time so far, evaluations left out
  std::vector<double> mean_j;               // per rate
  double training_s() const { return collection_s + learning_s; }
};

struct Curve {
  std::string start;  // "finetune" or "scratch"
  std::vector<CurvePoint> points;
  std::string policy_text;  // after the last iteration
};

// The policy to adapt: a shared policy of the junction features, whose
// scales are the new scenario's (InputError naming --policy otherwise).
LearnedPolicyModel CheckedPolicy(const FinetuneSettings& s, const ScenarioLayout& layout) {
  LearnedPolicyModel p;
  try {
    p = LoadLearnedPolicy(s.policy);
  } catch (const std::invalid_argument& e) {
    throw InputError(std::string("--policy ") + e.what());
  }
  if (p.kind != LearnedPolicyKind::kShared)
    throw InputError("--policy " + s.policy +
                     ": a central policy (cmlcen) is tied to its junction's N_r; finetune adapts "
                     "a shared one (cml)");
  if (p.scales.layout != FeatureLayout::kJunction)
    throw InputError("--policy " + s.policy + ": reads " + FeatureLayoutId(p.scales.layout) +
                     " features, which are scaled by the junction it was trained on; finetune "
                     "adapts a policy of the junction features (junction-v1)");
  if (!(p.scales == layout.scales))
    throw InputError("--policy " + s.policy + ": its feature scales (the largest priority, T_c, " +
                     "the horizon) are not those of --scenario " + s.scenario);
  // Its network must be the learner's actor (layers and activations).
  DdpgConfig dc;
  dc.n_r = layout.n_r;
  try {
    MajaDdpg(dc).InitActorFrom(p);
  } catch (const std::invalid_argument& e) {
    throw InputError("--policy " + s.policy + ": " + e.what());
  }
  return p;
}

void CheckSettings(const FinetuneSettings& s) {
  CheckRates("--rates", s.rates);
  for (size_t i = 0; i < s.rates.size(); ++i)
    for (size_t k = 0; k < i; ++k)
      if (fmt::format("{}", s.rates[i]) == fmt::format("{}", s.rates[k]))
        throw InputError(fmt::format("--rates: {} is given twice", s.rates[i]));
  CheckCount("--phases", s.phases, 1, train_limits::kMaxPhases);
  CheckCount("--iterations", s.iterations, 1, train_limits::kMaxIterations);
  CheckCount("--evaluate-every", s.evaluate_every, 1, train_limits::kMaxIterations);
  CheckCount("--validation-streams", s.validation_streams, 1, train_limits::kMaxStreams);
  CheckSeed("--seed", s.seed, 1, train_limits::kMaxCmlSeed);
}

EvaluateSettings Validation(const FinetuneSettings& s, const std::string& policy) {
  EvaluateSettings e;
  e.scenario = s.scenario;
  e.policy = policy;
  e.rates = s.rates;
  e.streams = s.validation_streams;
  e.interrupted = s.interrupted;
  return e;
}

// Collects one buffer per rate (the actor starting from `initial_policy`,
// or new when empty) and merges them; adds the time to `collection_s`.
ReplayBuffer CollectBuffers(const FinetuneSettings& s, const std::string& initial_policy,
                            double& collection_s) {
  const auto t0 = Clock::now();
  std::vector<ReplayBuffer> buffers;
  std::vector<std::string> names;
  for (size_t i = 0; i < s.rates.size(); ++i) {
    CollectSettings c;
    c.scenario = s.scenario;
    c.rate = s.rates[i];
    c.phases = s.phases;
    c.seed = 10 * s.seed + i;
    c.critic = s.critic;
    c.reward = s.reward;
    c.features = FeatureLayout::kJunction;
    c.initial_policy = initial_policy;
    c.interrupted = s.interrupted;
    buffers.push_back(ParseReplayBuffer(CollectBufferBytes(c), "collected"));
    names.push_back(fmt::format("rate {}", s.rates[i]));
  }
  collection_s += SecondsSince(t0);
  return MergeReplayBuffers(buffers, names);
}

// Collection and learning from one start, evaluated every `evaluate_every`
// iterations (and before the first).
Curve Train(const FinetuneSettings& s, const std::string& start, const LearnedPolicyModel* from) {
  Curve curve;
  curve.start = start;
  CurvePoint at;
  const ReplayBuffer buffer = CollectBuffers(s, from ? s.policy : "", at.collection_s);
  DdpgConfig dc;
  dc.kind = LearnedPolicyKind::kShared;
  dc.critic = s.critic;
  dc.n_r = buffer.header.n_r;
  dc.seed = 1000 * s.seed + 1;
  MajaDdpg learner(dc);
  learner.SetData(buffer.transitions);
  if (from) learner.InitActorFrom(*from);
  json meta_json = {{"scenario", buffer.header.scenario}, {"start", start}};
  if (from) meta_json["adapted_from"] = s.policy;
  const std::string meta = meta_json.dump();
  const EvaluateSettings validation = Validation(s, "cml:file=" + start + ".policy.json");
  for (;;) {
    const std::string text =
        SerializeLearnedPolicy(learner.ExportPolicy(buffer.header.scales, meta));
    at.iterations = learner.iterations();
    at.mean_j = EvaluateModel(validation, text);
    curve.points.push_back(at);
    if (s.progress)
      std::fprintf(stderr, "finetune %s: %ld/%ld iterations, J %.3f m (%.1f s of training)\n",
                   start.c_str(), at.iterations, s.iterations, Mean(at.mean_j), at.training_s());
    if (at.iterations >= s.iterations) {
      curve.policy_text = text;
      return curve;
    }
    const auto t0 = Clock::now();
    const long until = std::min(s.iterations, at.iterations + s.evaluate_every);
    while (learner.iterations() < until) {
      ThrowIfInterrupted(s.interrupted);
      learner.Update();
    }
    at.learning_s += SecondsSince(t0);
  }
}

std::string CurveCsv(const FinetuneSettings& s, const std::vector<Curve>& curves) {
  std::string csv = "start,iterations,training_s,collection_s,learning_s";
  for (double r : s.rates) csv += fmt::format(",mean_J_{}", r);
  csv += ",mean_J\n";
  for (const Curve& c : curves)
    for (const CurvePoint& p : c.points) {
      csv += fmt::format("{},{},{:.3f},{:.3f},{:.3f}", c.start, p.iterations, p.training_s(),
                         p.collection_s, p.learning_s);
      for (double j : p.mean_j) csv += fmt::format(",{:.6f}", j);
      csv += fmt::format(",{:.6f}\n", Mean(p.mean_j));
    }
  return csv;
}

// The training time of the first point of `c` at or above `j` (null: never).
json SecondsToReach(const Curve& c, double j) {
  for (const CurvePoint& p : c.points)
    if (Mean(p.mean_j) >= j) return p.training_s();
  return nullptr;
}

std::string CurvePlot(const FinetuneSettings& s, const std::string& csv_file,
                      const std::string& png, double best_heuristic, const std::string& name) {
  return fmt::format(
      "set terminal pngcairo size 900,560\nset output {}\nset datafile separator ','\n"
      "set key bottom right\nset grid\nset xlabel 'training time [s] (collection and learning)'\n"
      "set ylabel 'mean J over the rates [m] ({} validation streams a rate)'\n"
      "set title {}\n"
      "plot {} using 3:(strcol(1) eq 'finetune' ? column({}) : 1/0) with linespoints title "
      "'fine-tuned from the policy', \\\n"
      "     {} using 3:(strcol(1) eq 'scratch' ? column({}) : 1/0) with linespoints title "
      "'from scratch', \\\n"
      "     {} with lines dashtype 2 title {}\n",
      GnuplotQuoted(png), s.validation_streams, GnuplotQuoted("finetune on " + s.scenario),
      GnuplotQuoted(csv_file), 6 + s.rates.size(), GnuplotQuoted(csv_file), 6 + s.rates.size(),
      best_heuristic, GnuplotQuoted("best heuristic (" + name + ")"));
}

}  // namespace

void RunFinetune(const FinetuneSettings& s, const std::string& dir) {
  CheckSettings(s);
  const ScenarioConfig sc = LoadScenario(ResolveScenarioPath(s.scenario));
  NetworkCache networks(s.interrupted);
  CheckStreams(sc, s.rates, 10 * s.seed * 100000, "--rates", networks, /*min_robots=*/1.0);
  CheckStreams(sc, s.rates, EvaluateSettings{}.first_seed, "--rates", networks);
  const LearnedPolicyModel policy =
      CheckedPolicy(s, LayoutOf(sc, networks, s.reward, FeatureLayout::kJunction));
  OutputDirectory out(dir, OutputKind::kFinetune);

  // The heuristics on the validation streams: the bar to reach.
  std::string heuristics_csv = "policy,rate,mean_J\n";
  std::string best_name;
  double best = -1e300;
  for (const std::string& h : kHeuristics) {
    ThrowIfInterrupted(s.interrupted);
    const std::vector<double> j = Evaluate(Validation(s, h));
    for (size_t i = 0; i < j.size(); ++i)
      heuristics_csv += fmt::format("{},{},{:.6f}\n", h, s.rates[i], j[i]);
    if (Mean(j) > best) {
      best = Mean(j);
      best_name = h;
    }
  }
  if (s.progress)
    std::fprintf(stderr, "finetune: best heuristic %s, J %.3f m\n", best_name.c_str(), best);

  const std::vector<Curve> curves = {Train(s, "finetune", &policy), Train(s, "scratch", nullptr)};
  for (const Curve& c : curves) WriteTextFile(out.File(c.start + ".policy.json"), c.policy_text);
  WriteTextFile(out.File("heuristics.csv"), heuristics_csv);
  WriteTextFile(out.File("curve.csv"), CurveCsv(s, curves));
  const double scratch_final = Mean(curves[1].points.back().mean_j);
  const json summary = {{"program", "intman-train finetune"},
                        {"policy", s.policy},
                        {"scenario", s.scenario},
                        {"rates", s.rates},
                        {"phases", s.phases},
                        {"iterations", s.iterations},
                        {"evaluate_every", s.evaluate_every},
                        {"validation_streams", s.validation_streams},
                        {"seed", s.seed},
                        {"reward", RewardName(s.reward)},
                        {"best_heuristic", {{"policy", best_name}, {"mean_J", best}}},
                        {"finetune",
                         {{"mean_J", Mean(curves[0].points.back().mean_j)},
                          {"seconds_to_best_heuristic", SecondsToReach(curves[0], best)},
                          {"seconds_to_scratch_final", SecondsToReach(curves[0], scratch_final)}}},
                        {"scratch",
                         {{"mean_J", scratch_final},
                          {"seconds_to_best_heuristic", SecondsToReach(curves[1], best)},
                          {"seconds_to_scratch_final", SecondsToReach(curves[1], scratch_final)}}}};
  WriteTextFile(out.File("summary.json"), summary.dump(2) + "\n");
  const fs::path work = out.File(".plot");
  fs::create_directories(work);
  const std::string csv_file = out.File("curve.csv").string();
  if (const auto problem =
          RunGnuplot(CurvePlot(s, csv_file, out.File("curve.png").string(), best, best_name), work))
    std::fprintf(stderr, "intman-train: %s\n", problem->c_str());
  fs::remove_all(work);
  ThrowIfInterrupted(s.interrupted);
  out.Commit();
}

}  // namespace intman::training
