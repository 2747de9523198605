#pragma once
// MAJA-DDPG (paper §IV.1, docs/design.md §8.2) with libtorch, behind a header free of
// torch: the shared actor g (10 -> 4 ReLU -> 2 linear -> 1) or the central
// actor of cmlcen, a central critic Q(s, a) of the joint state and the joint
// action, their target networks with polyak averaging, and the updates (15)
// and (16), where the actor's gradient flows through the joint action
// (Remark 5). A softmax over the real robots' indices gives the joint action
// during training; the exported policy is the network before it (the softmax
// keeps the order).
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "intman/learned_policy.hpp"
#include "replay_buffer.hpp"

namespace intman::training {

// The central critic's architecture: `set` encodes each robot's (features,
// index) alike and sums over the real robots; `mlp` is the paper's code's
// (a 256-64 state branch and a 64 action branch, then 256-256-1) on the
// padded vectors.
enum class CriticKind { kSet, kMlp };

struct DdpgConfig {
  LearnedPolicyKind kind = LearnedPolicyKind::kShared;
  int n_r = 0;
  int batch = 64;
  double actor_lr = 1e-4, critic_lr = 1e-3;
  double polyak = 1e-3;  // τ: target ← (1 - τ) target + τ network
  double gamma = 0.99;
  // R is multiplied by this before learning: it keeps Q of order 1 (a
  // positive factor changes no optimal policy).
  double reward_scale = 0.01;
  int central_hidden = 64;  // cmlcen's two hidden layers
  CriticKind critic = CriticKind::kSet;
  uint64_t seed = 1;  // network initialization and mini-batch draws
};

struct UpdateStats {
  double critic_loss = 0, actor_objective = 0;  // this iteration's mini-batch
};

class MajaDdpg {
 public:
  explicit MajaDdpg(DdpgConfig config);
  ~MajaDdpg();
  MajaDdpg(const MajaDdpg&) = delete;
  MajaDdpg& operator=(const MajaDdpg&) = delete;

  const DdpgConfig& config() const { return config_; }
  // The joint action (softmax over the first n_real rows, 0 for pseudo
  // robots), without exploration noise.
  std::vector<float> Act(const std::vector<float>& state, int n_real) const;
  // The network's indices g(f_i) before the softmax (what the controller runs).
  std::vector<double> RawIndices(const std::vector<float>& state, int n_real) const;
  // One learning iteration on a mini-batch drawn from the tuples given to
  // SetData (which must hold at least one).
  UpdateStats Update();
  // The tuples to learn from (copied into tensors once).
  void SetData(const std::vector<Transition>& transitions);
  long iterations() const;

  // Starts the actor (and its target) from a policy file's network, to adapt
  // it (intman-train finetune): the critic and the optimizers stay new.
  // Throws std::invalid_argument for a model of another kind or shape.
  void InitActorFrom(const LearnedPolicyModel& model);
  // The actor as a policy file's model, with `scales` and `metadata_json`.
  LearnedPolicyModel ExportPolicy(const FeatureScales& scales,
                                  const std::string& metadata_json) const;
  // Everything needed to go on bit for bit: networks, optimizers, the
  // iteration count and the draw generator. Written atomically.
  void SaveCheckpoint(const std::string& path) const;
  void LoadCheckpoint(const std::string& path);

 private:
  struct Impl;
  DdpgConfig config_;
  std::unique_ptr<Impl> impl_;
};

// "libtorch 1.13.1"
std::string TorchVersion();

}  // namespace intman::training
