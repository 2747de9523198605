// intman-train: the learning program (paper §IV, docs/design.md §8). It links
// libtorch; the run-time program intman does not, and runs the policy files
// this writes with Eigen (`--policy cml:file=P`).
//
// Bad input is one line "intman-train: error: ..." with exit status 2, before
// any work starts and with nothing written (README "Bad input"); a failure
// during the work is one such line with status 1. Numbers are read here as
// text: CLI11 reads "-1" as 2^64 - 1 for a seed and takes "nan" for a rate.
#include <charconv>
#include <cmath>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <iostream>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <CLI/CLI.hpp>

#include "cml_procedure.hpp"
#include "finetune.hpp"
#include "scenario/scenario.hpp"
#include "train_ranks.hpp"
#include "util/input_error.hpp"
#include "util/interrupt.hpp"

using namespace intman;
using namespace intman::training;

namespace {

namespace tl = train_limits;

// Set by SIGINT/SIGTERM during collect and learn, which poll it and unwind,
// removing the output they staged. (cml and evaluate keep the default: cml's
// directory is its own resumable state, and its child processes would
// inherit a handler that nothing in them polls.)
volatile std::sig_atomic_t g_interrupted = 0;
extern "C" void OnInterrupt(int signal) { g_interrupted = signal; }
void InstallInterruptHandler() {
  std::signal(SIGINT, OnInterrupt);
  std::signal(SIGTERM, OnInterrupt);
}

CriticKind CriticOf(const std::string& s) {
  return s == "mlp" ? CriticKind::kMlp : CriticKind::kSet;
}

LearnedPolicyKind KindOf(const std::string& s) {
  return s == "central" ? LearnedPolicyKind::kCentral : LearnedPolicyKind::kShared;
}

// A finite decimal number, e.g. "0.15" or "1e-2" (not "nan", "inf" or "0.1x").
double Number(const std::string& option, const std::string& text) {
  const char* begin = text.data() + (text.size() > 1 && text[0] == '+' ? 1 : 0);
  const char* end = text.data() + text.size();
  double v = 0;
  const auto [ptr, ec] = std::from_chars(begin, end, v);
  if (text.empty() || ec != std::errc() || ptr != end || !std::isfinite(v))
    throw InputError(fmt::format("{}: '{}' is not a finite number", option, text));
  return v;
}

std::vector<double> Numbers(const std::string& option, const std::vector<std::string>& texts) {
  std::vector<double> v;
  for (const std::string& t : texts) v.push_back(Number(option, t));
  return v;
}

long long Integer(const std::string& option, const std::string& text, long long min,
                  long long max) {
  long long v = 0;
  const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (text.empty() || ec != std::errc() || ptr != text.data() + text.size())
    throw InputError(
        fmt::format("{}: must be an integer from {} to {}, got '{}'", option, min, max, text));
  CheckCount(option, v, min, max);
  return v;
}

uint64_t Seed(const std::string& option, const std::string& text, uint64_t min, uint64_t max) {
  uint64_t v = 0;
  const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (text.empty() || ec != std::errc() || ptr != text.data() + text.size())
    throw InputError(
        fmt::format("{}: must be a seed from {} to {}, got '{}'", option, min, max, text));
  CheckSeed(option, v, min, max);
  return v;
}

std::string Range(long long min, long long max) { return fmt::format("{} ... {}", min, max); }

const std::vector<std::string> kKinds{"shared", "central"};
const std::vector<std::string> kCritics{"set", "mlp"};
const std::vector<std::string> kRewards{"paper-14", "progress"};
const std::string kRewardHelp =
    "reward of a phase: paper-14 (eq. 14) or progress (each robot of V_c's share of J)";
const std::string kCriticHelp =
    "central critic: set (a shared encoder of each robot's features and index, summed) or "
    "mlp (the paper's code's, on the padded vectors)";
const std::string kRateBound = fmt::format("0 ... {}", limits::kMaxRatePerLane);

// The options every learning subcommand shares (their text; read in Run*).
struct Shared {
  std::string reward = "paper-14", critic = "set", kind = "shared", features = "remark6";
  // The features the policy reads (training/README.md, Features).
  void AddFeatures(CLI::App* c) {
    c->add_option("--features", features,
                  "features of each robot: remark6 (the paper's, scaled by the scenario's "
                  "junction) or junction (made dimensionless by each robot's lane and limits, "
                  "for one policy of any junction)")
        ->check(CLI::IsMember(std::vector<std::string>{"remark6", "junction"}))
        ->capture_default_str();
  }
  FeatureLayout Features() const {
    return features == "junction" ? FeatureLayout::kJunction : FeatureLayout::kRemark6;
  }
  void AddReward(CLI::App* c) {
    c->add_option("--reward", reward, kRewardHelp)
        ->check(CLI::IsMember(kRewards))
        ->capture_default_str();
  }
  void AddCriticAndKind(CLI::App* c) {
    c->add_option("--critic", critic, kCriticHelp)
        ->check(CLI::IsMember(kCritics))
        ->capture_default_str();
    c->add_option("--kind", kind, "shared (cml) or central (cmlcen)")
        ->check(CLI::IsMember(kKinds))
        ->capture_default_str();
  }
};

struct CollectCommand {
  CLI::App* app = nullptr;
  CollectSettings s;
  Shared shared;
  std::string rate, phases = std::to_string(s.phases), seed = std::to_string(s.seed), out;
  bool offline = false, overwrite = false;

  void Add(CLI::App& parent) {
    app = parent.add_subcommand("collect", "one replay buffer at one arrival rate (Algorithm 3)");
    app->add_option("--scenario", s.scenario, "scenario preset or file")->required();
    app->add_option("--rate", rate,
                    "arrival rate [robots/lane/s], " + kRateBound +
                        "; a stream at it must bring at least one robot on average")
        ->required();
    app->add_option("--phases", phases,
                    "coordinated phases to collect, " + Range(1, tl::kMaxPhases))
        ->capture_default_str();
    app->add_option("--seed", seed,
                    "collection seed, " + Range(tl::kMinCollectSeed, tl::kMaxCollectSeed) +
                        "; streams S*100000+n")
        ->capture_default_str();
    shared.AddReward(app);
    shared.AddFeatures(app);
    shared.AddCriticAndKind(app);
    app->add_flag("--offline", offline,
                  "act with the initial actor only (no learning while collecting)");
    app->add_option("--out", out, "the buffer file to write (a new file)")->required();
    app->add_flag("--overwrite", overwrite, "replace --out if it exists");
  }
  void Run() {
    s.rate = Number("--rate", rate);
    s.phases = static_cast<int>(Integer("--phases", phases, 1, tl::kMaxPhases));
    s.seed = Seed("--seed", seed, tl::kMinCollectSeed, tl::kMaxCollectSeed);
    s.kind = KindOf(shared.kind);
    s.critic = CriticOf(shared.critic);
    s.reward = RewardOf(shared.reward);
    s.features = shared.Features();
    s.online = !offline;
    s.progress = true;
    s.interrupted = &g_interrupted;
    InstallInterruptHandler();
    Collect(s, out, overwrite);
  }
};

struct MergeCommand {
  CLI::App* app = nullptr;
  std::vector<std::string> in;
  std::string out;
  bool overwrite = false;

  void Add(CLI::App& parent) {
    app = parent.add_subcommand("merge", "merge replay buffers of one layout");
    app->add_option("buffers", in, "buffer files")->required();
    app->add_option("--out", out, "the merged buffer (a new file)")->required();
    app->add_flag("--overwrite", overwrite, "replace --out if it exists");
  }
  void Run() { Merge(in, out, overwrite); }
};

struct LearnCommand {
  CLI::App* app = nullptr;
  LearnSettings s;
  Shared shared;
  std::string iterations = std::to_string(s.iterations), seed = std::to_string(s.seed),
              every = std::to_string(s.checkpoint_every), out;
  bool overwrite = false;

  void Add(CLI::App& parent) {
    app = parent.add_subcommand("learn", "learn a policy offline from a buffer (MAJA-DDPG)");
    app->add_option("--buffer", s.buffer, "replay buffer")->required();
    app->add_option("--iterations", iterations,
                    "learning iterations, " + Range(1, tl::kMaxIterations))
        ->capture_default_str();
    app->add_option("--seed", seed, "initialization and mini-batch seed, 0 ... 2^64 - 1")
        ->capture_default_str();
    shared.AddCriticAndKind(app);
    app->add_option("--checkpoint", s.checkpoint,
                    "checkpoint file: resumed from when it holds a checkpoint of this learning "
                    "(anything else there is refused), removed once the policy is written");
    app->add_option(
           "--checkpoint-every", every,
           "iterations between checkpoints, " + Range(0, tl::kMaxIterations) + " (0: none)")
        ->capture_default_str();
    app->add_option("--out", out, "the policy file to write (a new file)")->required();
    app->add_flag("--overwrite", overwrite, "replace --out if it exists");
  }
  void Run() {
    if (app->count("--checkpoint") > 0 && s.checkpoint.empty())
      throw InputError("--checkpoint: an empty file name");
    s.iterations = static_cast<long>(Integer("--iterations", iterations, 1, tl::kMaxIterations));
    s.seed = Seed("--seed", seed, 0, UINT64_MAX);
    s.checkpoint_every =
        static_cast<long>(Integer("--checkpoint-every", every, 0, tl::kMaxIterations));
    s.kind = KindOf(shared.kind);
    s.critic = CriticOf(shared.critic);
    s.progress = true;
    s.label = fmt::format("seed {}", s.seed);
    s.interrupted = &g_interrupted;
    InstallInterruptHandler();
    Learn(s, out, overwrite);
  }
};

struct EvaluateCommand {
  CLI::App* app = nullptr;
  EvaluateSettings s;
  std::vector<std::string> rates;
  std::string streams = std::to_string(s.streams), first_seed = std::to_string(s.first_seed);

  void Add(CLI::App& parent) {
    app = parent.add_subcommand("evaluate", "mean J of a policy per rate on validation streams");
    app->add_option("--scenario", s.scenario, "scenario preset or file")->required();
    app->add_option("--policy", s.policy, "policy spec, e.g. cml:file=P")->required();
    app->add_option(
           "--rates", rates,
           fmt::format("rates [robots/lane/s], each {}, at most {}", kRateBound, tl::kMaxRates))
        ->required()
        ->delimiter(',');
    app->add_option("--streams", streams, "streams per rate, " + Range(1, tl::kMaxStreams))
        ->capture_default_str();
    app->add_option("--first-seed", first_seed,
                    "seed of the first stream, " + Range(0, tl::kMaxFirstSeed))
        ->capture_default_str();
  }
  void Run() {
    s.rates = Numbers("--rates", rates);
    s.streams = static_cast<int>(Integer("--streams", streams, 1, tl::kMaxStreams));
    s.first_seed = Seed("--first-seed", first_seed, 0, tl::kMaxFirstSeed);
    const std::vector<double> j = Evaluate(s);
    std::printf("rate,mean_J\n");
    double sum = 0;
    for (size_t i = 0; i < j.size(); ++i) {
      std::printf("%g,%.6f\n", s.rates[i], j[i]);
      sum += j[i];
    }
    std::printf("sum,%.6f\n", sum);
  }
};

struct CmlCommand {
  CLI::App* app = nullptr;
  CmlSettings s;
  Shared shared;
  std::vector<std::string> rates, validation_rates;
  std::string phases = std::to_string(s.phases), policies = std::to_string(s.policies),
              iterations = std::to_string(s.iterations), seed = std::to_string(s.seed),
              streams = std::to_string(s.validation_streams), jobs = std::to_string(s.jobs), out;

  void Add(CLI::App& parent) {
    app = parent.add_subcommand("cml", "the whole Collect-Merge-Learn procedure, resumable");
    CLI::Option* one = app->add_option("--scenario", s.scenario, "scenario preset or file");
    app->add_option("--scenarios", s.scenarios,
                    fmt::format("a family of junctions instead: scenario presets, files or "
                                "grids of 'intman scenario generate' (each member once, its "
                                "streams drawn at --rates), at most {}, each collected and "
                                "validated (with --features junction)",
                                tl::kMaxScenarios))
        ->delimiter(',')
        ->excludes(one);
    app->add_option("--rates", rates,
                    fmt::format("arrival rates [robots/lane/s], one buffer each: each {}, at "
                                "most {}, distinct to 4 digits",
                                kRateBound, tl::kMaxRates))
        ->required()
        ->delimiter(',');
    app->add_option("--validation-rates", validation_rates,
                    "rates the best policy is chosen over (default: --rates), each " + kRateBound)
        ->delimiter(',');
    app->add_option("--phases", phases,
                    fmt::format("phases per buffer, {}; rates x phases at most {}",
                                Range(1, tl::kMaxPhases), tl::kMaxMergedPhases))
        ->capture_default_str();
    app->add_option("--policies", policies,
                    "policies from different seeds, " + Range(1, tl::kMaxPolicies))
        ->capture_default_str();
    app->add_option("--iterations", iterations,
                    "learning iterations per policy, " + Range(1, tl::kMaxIterations))
        ->capture_default_str();
    app->add_option("--seed", seed, "the procedure's seed, " + Range(1, tl::kMaxCmlSeed))
        ->capture_default_str();
    app->add_option("--validation-streams", streams,
                    "validation streams per rate, " + Range(1, tl::kMaxStreams))
        ->capture_default_str();
    shared.AddReward(app);
    shared.AddFeatures(app);
    shared.AddCriticAndKind(app);
    app->add_option("-j,--jobs", jobs, "parallel processes, " + Range(1, tl::kMaxJobs))
        ->capture_default_str();
    app->add_option("--from-buffer", s.from_buffer,
                    "learn from this merged buffer instead of collecting (e.g. cmlcen from cml's)");
    app->add_option("--out", out,
                    "the procedure's directory: new, empty, or one of this procedure to resume")
        ->required();
  }
  void Run() {
    if (s.scenario.empty() && s.scenarios.empty())
      throw InputError("--scenario or --scenarios: give the scenario (or a family of them)");
    s.rates = Numbers("--rates", rates);
    s.validation_rates = Numbers("--validation-rates", validation_rates);
    s.phases = static_cast<int>(Integer("--phases", phases, 1, tl::kMaxPhases));
    s.policies = static_cast<int>(Integer("--policies", policies, 1, tl::kMaxPolicies));
    s.iterations = static_cast<long>(Integer("--iterations", iterations, 1, tl::kMaxIterations));
    s.seed = Seed("--seed", seed, 1, tl::kMaxCmlSeed);
    s.validation_streams =
        static_cast<int>(Integer("--validation-streams", streams, 1, tl::kMaxStreams));
    s.jobs = static_cast<int>(Integer("--jobs", jobs, 1, tl::kMaxJobs));
    if (app->count("--from-buffer") > 0 && s.from_buffer.empty())
      throw InputError("--from-buffer: an empty file name");
    s.kind = KindOf(shared.kind);
    s.critic = CriticOf(shared.critic);
    s.reward = RewardOf(shared.reward);
    s.features = shared.Features();
    if (s.ranks != nullptr && s.ranks->active() && app->count("--jobs") > 0)
      throw InputError(
          "-j: not with mpirun (each rank runs one task at a time; give the processes as "
          "mpirun -np N)");
    RunCml(s, out);
  }
};

struct FinetuneCommand {
  CLI::App* app = nullptr;
  FinetuneSettings s;
  Shared shared;
  std::vector<std::string> rates;
  std::string phases = std::to_string(s.phases), iterations = std::to_string(s.iterations),
              every = std::to_string(s.evaluate_every), seed = std::to_string(s.seed),
              streams = std::to_string(s.validation_streams), out;

  void Add(CLI::App& parent) {
    app = parent.add_subcommand(
        "finetune",
        "adapt a policy of the junction features to a new junction, beside the same training "
        "from scratch: learning curves, the heuristics' J and the times to reach them "
        "(docs/design.md §8.5)");
    app->add_option("--policy", s.policy, "the policy file to adapt (cml, junction features)")
        ->required();
    app->add_option("--scenario", s.scenario, "the new junction's scenario preset or file")
        ->required();
    app->add_option(
           "--rates", rates,
           fmt::format("rates [robots/lane/s] to collect at and validate on, each {}", kRateBound))
        ->required()
        ->delimiter(',');
    app->add_option("--phases", phases, "phases per rate, " + Range(1, tl::kMaxPhases))
        ->capture_default_str();
    app->add_option("--iterations", iterations,
                    "learning iterations of each start, " + Range(1, tl::kMaxIterations))
        ->capture_default_str();
    app->add_option("--evaluate-every", every, "iterations between two points of the curves")
        ->capture_default_str();
    app->add_option("--validation-streams", streams,
                    "validation streams per rate, " + Range(1, tl::kMaxStreams))
        ->capture_default_str();
    app->add_option("--seed", seed, "the procedure's seed, " + Range(1, tl::kMaxCmlSeed))
        ->capture_default_str();
    shared.AddReward(app);
    app->add_option("--out", out, "the directory to write (an earlier one of finetune is replaced)")
        ->required();
  }
  void Run() {
    s.rates = Numbers("--rates", rates);
    s.phases = static_cast<int>(Integer("--phases", phases, 1, tl::kMaxPhases));
    s.iterations = static_cast<long>(Integer("--iterations", iterations, 1, tl::kMaxIterations));
    s.evaluate_every = static_cast<long>(Integer("--evaluate-every", every, 1, tl::kMaxIterations));
    s.validation_streams =
        static_cast<int>(Integer("--validation-streams", streams, 1, tl::kMaxStreams));
    s.seed = Seed("--seed", seed, 1, tl::kMaxCmlSeed);
    s.reward = RewardOf(shared.reward);
    s.progress = true;
    s.interrupted = &g_interrupted;
    InstallInterruptHandler();
    RunFinetune(s, out);
  }
};

// CLI11 answers a mistyped command with "A subcommand is required": name it,
// as intman does. Returns false (after the one line) for an unknown command.
bool KnownCommand(const CLI::App& app, int argc, char** argv) {
  if (argc < 2 || argv[1][0] == '-') return true;
  std::vector<std::string> names;
  for (const CLI::App* sub : app.get_subcommands([](const CLI::App*) { return true; })) {
    if (sub->check_name(argv[1])) return true;
    names.push_back(sub->get_name());
  }
  std::cerr << fmt::format(
      "intman-train: error: unknown command '{}' (commands of intman-train: {}; see intman-train "
      "--help)\n",
      argv[1], fmt::join(names, ", "));
  return false;
}

int Main(const TrainRanks& ranks, int argc, char** argv) {
  CLI::App app{
      "intman-train: learn crossing-order policies with MAJA-DDPG and Collect-Merge-Learn"};
  app.require_subcommand(1);
  CollectCommand collect;
  MergeCommand merge;
  LearnCommand learn;
  EvaluateCommand evaluate;
  CmlCommand cml;
  FinetuneCommand finetune;
  collect.Add(app);
  merge.Add(app);
  learn.Add(app);
  evaluate.Add(app);
  cml.Add(app);
  finetune.Add(app);
  if (!KnownCommand(app, argc, argv)) return 2;
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    const auto used = app.get_subcommands();
    if (!used.empty()) {
      std::cerr << "intman-train: error: " << e.what() << " (see intman-train "
                << used.front()->get_name() << " --help)\n";
    } else {
      // No command: CLI11 says "A subcommand is required" even for --bogus.
      const std::string what = argc < 2
                                   ? std::string("a command is required")
                                   : fmt::format("unknown option '{}' before a command", argv[1]);
      std::cerr
          << "intman-train: error: " << what
          << " (commands of intman-train: collect, merge, learn, evaluate, cml, finetune; see "
             "intman-train --help)\n";
    }
    return 2;
  }
  // Under mpirun only cml shares its work; the others would write one file from every rank.
  if (ranks.active() && !*cml.app)
    throw InputError(
        fmt::format("mpirun: only intman-train cml runs over MPI ranks; run {} "
                    "without mpirun",
                    app.get_subcommands().front()->get_name()));
  cml.s.ranks = &ranks;
  if (*collect.app) collect.Run();
  if (*merge.app) merge.Run();
  if (*learn.app) learn.Run();
  if (*evaluate.app) evaluate.Run();
  if (*cml.app) cml.Run();
  if (*finetune.app) finetune.Run();
  return 0;
}

}  // namespace

// The one place where exceptions become exit codes: bad input is one line and
// status 2; anything else that stops the work (a stream with a safety
// violation, a disk that is full) one line and status 1.
int main(int argc, char** argv) {
  // Under mpirun every rank parses the same command; rank 1 alone says what
  // stops it, and the others end with its status (train_ranks.hpp).
  const TrainRanks ranks;
  if (ranks.rank() != 0) {
    std::cerr.setstate(std::ios::badbit);
    std::cout.setstate(std::ios::badbit);
  }
  try {
    return Main(ranks, argc, argv);
  } catch (const RankStopped& e) {
    return e.status();
  } catch (const InputError& e) {
    std::cerr << "intman-train: error: " << e.what() << '\n';
    return 2;
  } catch (const Interrupted& e) {
    std::cerr << "intman-train: interrupted (signal " << e.signal() << "): --out is not written\n";
    return 128 + e.signal();
  } catch (const std::exception& e) {
    std::cerr << "intman-train: error: " << e.what() << '\n';
    return 1;
  } catch (...) {
    std::cerr << "intman-train: error: an unknown failure\n";
    return 1;
  }
}
