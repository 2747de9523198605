// intman-train: the learning program (paper §IV, DESIGN §6). It links
// libtorch; the run-time program intman does not, and runs the policy files
// this writes with Eigen (`--policy cml:file=P`).
#include <cstdio>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <CLI/CLI.hpp>

#include "cml_procedure.hpp"

using namespace intman;
using namespace intman::training;

namespace {

CriticKind CriticOf(const std::string& s) {
  return s == "mlp" ? CriticKind::kMlp : CriticKind::kSet;
}

LearnedPolicyKind KindOf(const std::string& s) {
  return s == "central" ? LearnedPolicyKind::kCentral : LearnedPolicyKind::kShared;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "intman-train: learn crossing-order policies with MAJA-DDPG and Collect-Merge-Learn"};
  app.require_subcommand(1);
  const std::vector<std::string> kinds{"shared", "central"};
  const std::vector<std::string> critics{"set", "mlp"};
  std::string critic = "set", reward = "paper-14";
  const std::vector<std::string> rewards{"paper-14", "progress"};
  const std::string reward_help =
      "reward of a phase: paper-14 (eq. 14) or progress (each robot of V_c's share of J)";
  const std::string critic_help =
      "central critic: set (a shared encoder of each robot's features and index, summed) or "
      "mlp (the paper's code's, on the padded vectors)";

  CollectSettings cs;
  std::string collect_out, collect_kind = "shared";
  bool offline = false;
  auto* collect =
      app.add_subcommand("collect", "one replay buffer at one arrival rate (Algorithm 3)");
  collect->add_option("--scenario", cs.scenario, "scenario preset or file")->required();
  collect->add_option("--rate", cs.rate, "arrival rate [robots/lane/s]")
      ->required()
      ->check(CLI::NonNegativeNumber);
  collect->add_option("--phases", cs.phases, "coordinated phases to collect")
      ->capture_default_str();
  collect->add_option("--seed", cs.seed, "collection seed (>= 10); streams S*100000+n")
      ->capture_default_str();
  collect->add_option("--reward", reward, reward_help)
      ->check(CLI::IsMember(rewards))
      ->capture_default_str();
  collect->add_option("--critic", critic, critic_help)
      ->check(CLI::IsMember(critics))
      ->capture_default_str();
  collect->add_option("--kind", collect_kind, "shared (cml) or central (cmlcen)")
      ->check(CLI::IsMember(kinds))
      ->capture_default_str();
  collect->add_flag("--offline", offline,
                    "act with the initial actor only (no learning while collecting)");
  collect->add_option("--out", collect_out, "the buffer file to write")->required();

  std::vector<std::string> merge_in;
  std::string merge_out;
  auto* merge = app.add_subcommand("merge", "merge replay buffers of one layout");
  merge->add_option("buffers", merge_in, "buffer files")->required()->check(CLI::ExistingFile);
  merge->add_option("--out", merge_out, "the merged buffer")->required();

  LearnSettings ls;
  std::string learn_out, learn_kind = "shared";
  auto* learn = app.add_subcommand("learn", "learn a policy offline from a buffer (MAJA-DDPG)");
  learn->add_option("--buffer", ls.buffer, "replay buffer")->required();
  learn->add_option("--iterations", ls.iterations, "learning iterations")->capture_default_str();
  learn->add_option("--seed", ls.seed, "initialization and mini-batch seed")->capture_default_str();
  learn->add_option("--critic", critic, critic_help)
      ->check(CLI::IsMember(critics))
      ->capture_default_str();
  learn->add_option("--kind", learn_kind, "shared (cml) or central (cmlcen)")
      ->check(CLI::IsMember(kinds))
      ->capture_default_str();
  learn->add_option("--checkpoint", ls.checkpoint, "checkpoint file: resumed from when it exists");
  learn->add_option("--checkpoint-every", ls.checkpoint_every, "iterations between checkpoints")
      ->capture_default_str();
  learn->add_option("--out", learn_out, "the policy file to write")->required();

  EvaluateSettings es;
  auto* evaluate =
      app.add_subcommand("evaluate", "mean J of a policy per rate on validation streams");
  evaluate->add_option("--scenario", es.scenario, "scenario preset or file")->required();
  evaluate->add_option("--policy", es.policy, "policy spec, e.g. cml:file=P")->required();
  evaluate->add_option("--rates", es.rates, "rates")->required()->delimiter(',');
  evaluate->add_option("--streams", es.streams, "streams per rate")->capture_default_str();
  evaluate->add_option("--first-seed", es.first_seed, "seed of the first stream")
      ->capture_default_str();

  CmlSettings cm;
  std::string cml_out, cml_kind = "shared";
  auto* cml = app.add_subcommand("cml", "the whole Collect-Merge-Learn procedure, resumable");
  cml->add_option("--scenario", cm.scenario, "scenario preset or file")->required();
  cml->add_option("--rates", cm.rates, "arrival rates, one buffer each")
      ->required()
      ->delimiter(',');
  cml->add_option("--validation-rates", cm.validation_rates,
                  "rates the best policy is chosen over (default: --rates)")
      ->delimiter(',');
  cml->add_option("--phases", cm.phases, "phases per buffer")->capture_default_str();
  cml->add_option("--policies", cm.policies, "policies from different seeds")
      ->capture_default_str();
  cml->add_option("--iterations", cm.iterations, "learning iterations per policy")
      ->capture_default_str();
  cml->add_option("--seed", cm.seed, "the procedure's seed")->capture_default_str();
  cml->add_option("--validation-streams", cm.validation_streams, "validation streams per rate")
      ->capture_default_str();
  cml->add_option("--reward", reward, reward_help)
      ->check(CLI::IsMember(rewards))
      ->capture_default_str();
  cml->add_option("--critic", critic, critic_help)
      ->check(CLI::IsMember(critics))
      ->capture_default_str();
  cml->add_option("--kind", cml_kind, "shared (cml) or central (cmlcen)")
      ->check(CLI::IsMember(kinds))
      ->capture_default_str();
  cml->add_option("-j,--jobs", cm.jobs, "parallel processes")->capture_default_str();
  cml->add_option("--from-buffer", cm.from_buffer,
                  "learn from this merged buffer instead of collecting (e.g. cmlcen from cml's)")
      ->check(CLI::ExistingFile);
  cml->add_option("--out", cml_out, "the procedure's directory")->required();

  CLI11_PARSE(app, argc, argv);
  try {
    if (*collect) {
      cs.kind = KindOf(collect_kind);
      cs.critic = CriticOf(critic);
      cs.reward = RewardOf(reward);
      cs.online = !offline;
      cs.progress = true;
      Collect(cs, collect_out);
    } else if (*merge) {
      Merge(merge_in, merge_out);
    } else if (*learn) {
      ls.kind = KindOf(learn_kind);
      ls.critic = CriticOf(critic);
      ls.progress = true;
      ls.label = fmt::format("seed {}", ls.seed);
      Learn(ls, learn_out);
    } else if (*evaluate) {
      const std::vector<double> j = Evaluate(es);
      std::printf("rate,mean_J\n");
      double sum = 0;
      for (size_t i = 0; i < j.size(); ++i) {
        std::printf("%g,%.6f\n", es.rates[i], j[i]);
        sum += j[i];
      }
      std::printf("sum,%.6f\n", sum);
    } else if (*cml) {
      cm.kind = KindOf(cml_kind);
      cm.critic = CriticOf(critic);
      cm.reward = RewardOf(reward);
      RunCml(cm, cml_out);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "intman-train: %s\n", e.what());
    return 1;
  }
  return 0;
}
