#pragma once
// A learned crossing-order policy (paper §IV, docs/design.md §7.4) as the controller
// runs it: a small network evaluated with Eigen on the scaled features of
// robot_features.hpp. `cml` is the shared policy p_i = g(f_i) of (13), one
// network applied to each robot; `cmlcen` the central one, a network of the
// joint state (V_p padded to N_r) giving all N_r indices at once. The training
// program (training/, libtorch) writes the policy files; this side only reads
// them, and must give the indices libtorch gives.
//
// A policy file is JSON:
//   {"format": "intman-policy", "version": 1, "kind": "shared" | "central",
//    "feature_layout": "remark6-v1" | "junction-v1", "features": [10 names],
//    "feature_divisors": [10 numbers > 0], "n_r": N_r,
//    "layers": [{"activation": "relu" | "linear",
//                "weight": [[row], ...] (out x in), "bias": [out]}, ...],
//    "metadata": {scenario, rates, iterations, seed, library versions, ...}}
#include <string>
#include <vector>

#include <Eigen/Core>

#include "intman/precedence_policy.hpp"
#include "intman/robot_features.hpp"

namespace intman {

enum class Activation { kLinear, kRelu };

struct DenseLayer {
  Eigen::MatrixXd weight;  // out x in
  Eigen::VectorXd bias;    // out
  Activation activation = Activation::kLinear;
};

struct PolicyNetwork {
  std::vector<DenseLayer> layers;
  Eigen::VectorXd Evaluate(const Eigen::VectorXd& input) const;
  long inputs() const { return layers.empty() ? 0 : layers.front().weight.cols(); }
  long outputs() const { return layers.empty() ? 0 : layers.back().weight.rows(); }
};

enum class LearnedPolicyKind { kShared, kCentral };

struct LearnedPolicyModel {
  LearnedPolicyKind kind = LearnedPolicyKind::kShared;
  int n_r = 0;  // N_r the joint state is padded to
  FeatureScales scales;
  PolicyNetwork network;
  // The metadata object, as compact JSON text (kept verbatim): what trained it.
  std::string metadata_json = "{}";

  // p_i for every robot of `raw` (RobotFeatures of V_p, in its order).
  // Throws std::length_error when a central policy gets more than N_r robots.
  std::vector<double> Indices(const std::vector<FeatureVector>& raw) const;
};

// Parses a policy file's text; `source` names it in errors. Throws
// std::invalid_argument with one line "SOURCE: FIELD: problem".
LearnedPolicyModel ParseLearnedPolicy(const std::string& text, const std::string& source);
// Reads and parses the file at `path` (errors as above, naming the path).
LearnedPolicyModel LoadLearnedPolicy(const std::string& path);
// The file's text; ParseLearnedPolicy(SerializeLearnedPolicy(m)) == m, weights
// bit for bit.
std::string SerializeLearnedPolicy(const LearnedPolicyModel& model);

// The model as a precedence policy; `name` is cml or cmlcen.
class LearnedPrecedencePolicy final : public PrecedencePolicy {
 public:
  LearnedPrecedencePolicy(std::string name, LearnedPolicyModel model)
      : name_(std::move(name)), model_(std::move(model)) {}
  std::string name() const override { return name_; }
  std::vector<double> Indices(const CoordinationSnapshot& snapshot) override;
  const LearnedPolicyModel& model() const { return model_; }

 private:
  std::string name_;
  LearnedPolicyModel model_;
};

}  // namespace intman
