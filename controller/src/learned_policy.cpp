// Learned policies evaluated with Eigen, their files, and their registry
// entries (learned_policy.hpp).
#include "intman/learned_policy.hpp"

#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "intman/policy_registry.hpp"

namespace intman {
namespace {

using nlohmann::json;

constexpr int kFormatVersion = 1;
constexpr long kMaxWeights = 10'000'000;  // far above any policy; bounds a hostile file
constexpr int kMaxRobots = 10'000;

[[noreturn]] void Fail(const std::string& source, const std::string& field,
                       const std::string& problem) {
  throw std::invalid_argument(source + ": " + field + ": " + problem);
}

const json& Member(const json& object, const char* key, const std::string& source,
                   const std::string& where) {
  const auto it = object.find(key);
  if (it == object.end()) Fail(source, where + key, "missing");
  return *it;
}

double Number(const json& j, const std::string& source, const std::string& field) {
  if (!j.is_number()) Fail(source, field, "not a number");
  const double v = j.get<double>();
  if (!std::isfinite(v)) Fail(source, field, "not finite");
  return v;
}

}  // namespace

Eigen::VectorXd PolicyNetwork::Evaluate(const Eigen::VectorXd& input) const {
  Eigen::VectorXd a = input;
  for (const DenseLayer& l : layers) {
    Eigen::VectorXd z = l.weight * a + l.bias;
    if (l.activation == Activation::kRelu) z = z.cwiseMax(0.0);
    a = std::move(z);
  }
  return a;
}

std::vector<double> LearnedPolicyModel::Indices(const std::vector<FeatureVector>& raw) const {
  std::vector<double> p;
  p.reserve(raw.size());
  if (kind == LearnedPolicyKind::kShared) {
    Eigen::VectorXd f(kFeatureCount);
    for (const FeatureVector& r : raw) {
      const FeatureVector s = scales.Apply(r);
      for (int i = 0; i < kFeatureCount; ++i) f[i] = s[i];
      p.push_back(network.Evaluate(f)[0]);
    }
    return p;
  }
  const std::vector<double> state = JointState(raw, scales, n_r);
  const Eigen::VectorXd out =
      network.Evaluate(Eigen::Map<const Eigen::VectorXd>(state.data(), state.size()));
  for (size_t i = 0; i < raw.size(); ++i) p.push_back(out[static_cast<long>(i)]);
  return p;
}

std::vector<double> LearnedPrecedencePolicy::Indices(const CoordinationSnapshot& snapshot) {
  return model_.Indices(RobotFeatures(snapshot, model_.scales.layout));
}

namespace {

// The file's text as JSON (its parse error on one line).
json ParsePolicyJson(const std::string& text, const std::string& source) {
  try {
    return json::parse(text);
  } catch (const json::exception& e) {
    std::string what = e.what();
    for (char& c : what)
      if (c == '\n' || c == '\r') c = ' ';
    Fail(source, "(file)", "not JSON: " + what);
  }
}

// format and version: a policy file of the format this build reads.
void CheckFormat(const json& doc, const std::string& source) {
  const json& format = Member(doc, "format", source, "");
  if (format != "intman-policy") Fail(source, "format", "not \"intman-policy\"");
  const json& version = Member(doc, "version", source, "");
  if (!version.is_number_integer() || version.get<long long>() != kFormatVersion)
    Fail(source, "version",
         "version " + version.dump() + " of the format; this build reads " +
             std::to_string(kFormatVersion));
}

// kind: shared (cml, one robot's features in) or central (cmlcen, N_r robots').
LearnedPolicyKind ReadKind(const json& doc, const std::string& source) {
  const json& kind = Member(doc, "kind", source, "");
  if (kind == "shared") return LearnedPolicyKind::kShared;
  if (kind == "central") return LearnedPolicyKind::kCentral;
  Fail(source, "kind", "\"shared\" or \"central\", not " + kind.dump());
}

// feature_layout and features: one of this build's layouts, its names in order.
FeatureLayout ReadFeatures(const json& doc, const std::string& source) {
  const json& id = Member(doc, "feature_layout", source, "");
  FeatureLayout layout = FeatureLayout::kRemark6;
  try {
    layout = FeatureLayoutOf(id.is_string() ? id.get<std::string>() : id.dump());
  } catch (const std::invalid_argument& e) {
    Fail(source, "feature_layout", e.what());
  }
  const auto& expected = FeatureNames(layout);
  const json& names = Member(doc, "features", source, "");
  if (!names.is_array() || names.size() != kFeatureCount)
    Fail(source, "features", "an array of " + std::to_string(kFeatureCount) + " names");
  for (int i = 0; i < kFeatureCount; ++i)
    if (names[i] != expected[i])
      Fail(source, "features[" + std::to_string(i) + "]",
           names[i].dump() + ", expected \"" + expected[i] + "\"");
  return layout;
}

// feature_divisors: each feature's scale, > 0.
void ReadDivisors(const json& doc, const std::string& source, LearnedPolicyModel& m) {
  const json& div = Member(doc, "feature_divisors", source, "");
  if (!div.is_array() || div.size() != kFeatureCount)
    Fail(source, "feature_divisors", "an array of " + std::to_string(kFeatureCount) + " numbers");
  for (int i = 0; i < kFeatureCount; ++i) {
    const std::string field = "feature_divisors[" + std::to_string(i) + "]";
    m.scales.divisor[i] = Number(div[i], source, field);
    if (!(m.scales.divisor[i] > 0)) Fail(source, field, "must be > 0");
  }
}

// layers[li] (`at`), taking `expected_in` inputs; `weights` counts the
// weights so far, bounded by kMaxWeights.
DenseLayer ReadLayer(const json& l, const std::string& at, const std::string& source,
                     long expected_in, long& weights) {
  if (!l.is_object()) Fail(source, at, "not an object");
  DenseLayer layer;
  const json& act = Member(l, "activation", source, at + ".");
  if (act == "relu")
    layer.activation = Activation::kRelu;
  else if (act == "linear")
    layer.activation = Activation::kLinear;
  else
    Fail(source, at + ".activation", "\"relu\" or \"linear\", not " + act.dump());
  const json& w = Member(l, "weight", source, at + ".");
  if (!w.is_array() || w.empty()) Fail(source, at + ".weight", "a non-empty array of rows");
  const long rows = static_cast<long>(w.size());
  weights += rows * expected_in;
  if (weights > kMaxWeights) Fail(source, at + ".weight", "too many weights");
  layer.weight.resize(rows, expected_in);
  for (long r = 0; r < rows; ++r) {
    const json& row = w[static_cast<size_t>(r)];
    const std::string rat = at + ".weight[" + std::to_string(r) + "]";
    if (!row.is_array() || static_cast<long>(row.size()) != expected_in)
      Fail(source, rat,
           "a row of " + std::to_string(expected_in) + " numbers (the layer's inputs)");
    for (long c = 0; c < expected_in; ++c)
      layer.weight(r, c) = Number(row[static_cast<size_t>(c)], source, rat);
  }
  const json& b = Member(l, "bias", source, at + ".");
  if (!b.is_array() || static_cast<long>(b.size()) != rows)
    Fail(source, at + ".bias", "an array of " + std::to_string(rows) + " numbers");
  layer.bias.resize(rows);
  for (long r = 0; r < rows; ++r)
    layer.bias[r] = Number(b[static_cast<size_t>(r)], source, at + ".bias");
  return layer;
}

// layers: the network, each layer taking the previous one's outputs, the
// last giving one index (shared) or one per robot (central).
void ReadLayers(const json& doc, const std::string& source, LearnedPolicyModel& m) {
  const json& layers = Member(doc, "layers", source, "");
  if (!layers.is_array() || layers.empty()) Fail(source, "layers", "a non-empty array");
  long expected_in = m.kind == LearnedPolicyKind::kShared
                         ? kFeatureCount
                         : static_cast<long>(m.n_r) * kFeatureCount;
  long weights = 0;
  for (size_t li = 0; li < layers.size(); ++li) {
    m.network.layers.push_back(
        ReadLayer(layers[li], "layers[" + std::to_string(li) + "]", source, expected_in, weights));
    expected_in = m.network.layers.back().weight.rows();
  }
  const long outputs = m.kind == LearnedPolicyKind::kShared ? 1 : m.n_r;
  if (m.network.outputs() != outputs)
    Fail(source, "layers",
         "the last layer gives " + std::to_string(m.network.outputs()) + " outputs, a " +
             Member(doc, "kind", source, "").get<std::string>() + " policy " +
             std::to_string(outputs));
}

}  // namespace

LearnedPolicyModel ParseLearnedPolicy(const std::string& text, const std::string& source) {
  const json doc = ParsePolicyJson(text, source);
  if (!doc.is_object()) Fail(source, "(file)", "not a JSON object");
  LearnedPolicyModel m;
  CheckFormat(doc, source);
  m.kind = ReadKind(doc, source);
  const FeatureLayout layout = ReadFeatures(doc, source);
  ReadDivisors(doc, source, m);
  m.scales.layout = layout;
  const json& n_r = Member(doc, "n_r", source, "");
  if (!n_r.is_number_integer() || n_r.get<long long>() < 1 || n_r.get<long long>() > kMaxRobots)
    Fail(source, "n_r", "an integer in 1 ... " + std::to_string(kMaxRobots));
  m.n_r = n_r.get<int>();
  const json& meta = Member(doc, "metadata", source, "");
  if (!meta.is_object()) Fail(source, "metadata", "not an object");
  m.metadata_json = meta.dump();
  ReadLayers(doc, source, m);
  return m;
}

LearnedPolicyModel LoadLearnedPolicy(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) Fail(path, "(file)", "cannot be read");
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) Fail(path, "(file)", "read error");
  return ParseLearnedPolicy(text.str(), path);
}

std::string SerializeLearnedPolicy(const LearnedPolicyModel& m) {
  json doc;
  doc["format"] = "intman-policy";
  doc["version"] = kFormatVersion;
  doc["kind"] = m.kind == LearnedPolicyKind::kShared ? "shared" : "central";
  doc["feature_layout"] = FeatureLayoutId(m.scales.layout);
  doc["features"] = FeatureNames(m.scales.layout);
  doc["feature_divisors"] = m.scales.divisor;
  doc["n_r"] = m.n_r;
  json layers = json::array();
  for (const DenseLayer& l : m.network.layers) {
    json w = json::array();
    for (long r = 0; r < l.weight.rows(); ++r) {
      json row = json::array();
      for (long c = 0; c < l.weight.cols(); ++c) row.push_back(l.weight(r, c));
      w.push_back(std::move(row));
    }
    json b = json::array();
    for (long r = 0; r < l.bias.size(); ++r) b.push_back(l.bias[r]);
    layers.push_back({{"activation", l.activation == Activation::kRelu ? "relu" : "linear"},
                      {"weight", std::move(w)},
                      {"bias", std::move(b)}});
  }
  doc["layers"] = std::move(layers);
  doc["metadata"] = json::parse(m.metadata_json);
  return doc.dump(1) + "\n";
}

namespace {

PolicyEntry LearnedEntry(const char* name, LearnedPolicyKind kind, const char* description) {
  PolicyEntry e;
  e.name = name;
  e.description = description;
  e.needs_file = true;
  e.runs_general_policy = kind == LearnedPolicyKind::kShared;
  e.parameters = {{"file", kind == LearnedPolicyKind::kShared
                               ? "the policy file (intman-train writes it); default: the "
                                 "scenario's policy_file, else the general policy"
                               : "the policy file (intman-train writes it); default: the "
                                 "scenario's policy_file"}};
  e.make = [name = std::string(name), kind](const PolicySpec& spec, const PolicyContext& c) {
    std::string file;
    if (auto it = spec.parameters.find("file"); it != spec.parameters.end())
      file = it->second;
    else
      file = c.policy_file;
    // Only a shared policy can serve any junction: a central one's input is
    // padded to one junction's N_r (docs/design.md §8.6).
    if (file.empty() && kind == LearnedPolicyKind::kShared) file = c.general_policy_file;
    if (file.empty())
      throw std::invalid_argument(
          "policy '" + name + "' needs a policy file: name it with " + name +
          ":file=PATH or the scenario's policy_file" +
          (kind == LearnedPolicyKind::kShared
               ? " (no general policy, scenarios/policies/general.policy.json, is installed)"
               : ""));
    LearnedPolicyModel model = LoadLearnedPolicy(file);
    if (model.kind != kind)
      throw std::invalid_argument(
          file + ": kind: a " + (model.kind == LearnedPolicyKind::kShared ? "shared" : "central") +
          " policy, but '" + name + "' takes a " +
          (kind == LearnedPolicyKind::kShared ? "shared" : "central") + " one");
    return std::make_unique<LearnedPrecedencePolicy>(name, std::move(model));
  };
  return e;
}

}  // namespace

PolicyEntry CmlPolicyEntry() {
  return LearnedEntry("cml", LearnedPolicyKind::kShared,
                      "the learned shared policy p_i = g(f_i) (MAJA-DDPG, Collect-Merge-Learn)");
}
PolicyEntry CmlCentralPolicyEntry() {
  return LearnedEntry("cmlcen", LearnedPolicyKind::kCentral,
                      "a learned central policy of all robots' features (padded to N_r)");
}

}  // namespace intman
