#include "compare/compare_inputs.hpp"

#include <fstream>
#include <set>

#include <fmt/format.h>

#include "intman/policy_registry.hpp"
#include "run/world_registry.hpp"
#include "scenario/policy_context.hpp"
#include "scenario/scenario.hpp"
#include "util/data_paths.hpp"

namespace intman {
namespace fs = std::filesystem;
namespace {

// The files the comparison's learned policies named without file= load on
// `sc`: its policy_file, or the general policy (docs/design.md §8.6).
std::set<std::string> ScenarioPolicyFiles(const CompareSettings& settings,
                                          const ScenarioConfig& sc) {
  const PolicyRegistry registry = BuiltinPolicies();
  std::set<std::string> files;
  for (const std::string& p : settings.policies) {
    if (settings.Worlds().IsWorldDriven(p)) continue;
    const PolicySpec spec = PolicySpec::Parse(RegistrySpecText(p));
    const PolicyEntry* entry = registry.Find(spec.name);
    if (!entry || spec.parameters.count("file")) continue;
    if (std::string f = LearnedPolicyFileOf(sc, *entry); !f.empty()) files.insert(std::move(f));
  }
  return files;
}

// The scenario as its streams in this comparison see it: what every job sets
// itself (policy, seed; the rate when --rates is given) is left out, so that
// changing it in the file changes no stream and does not stop a resume.
nlohmann::json StreamValues(const ScenarioConfig& sc, const CompareSettings& settings) {
  nlohmann::json values = ScenarioToJson(sc);
  values.erase("policy");
  values.erase("seed");
  if (!settings.rates.empty()) {
    values["traffic"].erase("mode");
    values["traffic"].erase("rate_per_lane");
  }
  return values;
}

// "/timing/duration_s" -> "timing.duration_s"
std::string DottedKey(std::string pointer) {
  if (!pointer.empty() && pointer.front() == '/') pointer.erase(0, 1);
  for (char& c : pointer)
    if (c == '/') c = '.';
  return pointer;
}

// The first difference of two JSON objects, as "KEY was A, is B".
std::string FirstDifference(const nlohmann::json& was, const nlohmann::json& is) {
  const nlohmann::json patch = nlohmann::json::diff(was, is);
  if (patch.empty()) return "";
  const std::string path = patch[0].value("path", "");
  const nlohmann::json::json_pointer at(path);
  const std::string before = was.contains(at) ? was.at(at).dump() : "absent";
  const std::string after = is.contains(at) ? is.at(at).dump() : "absent";
  return fmt::format("{} was {}, is {}", DottedKey(path), before, after);
}

}  // namespace

std::string FileHash(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) return "unreadable";
  uint64_t h = 14695981039346656037ull;  // FNV-1a, 64 bits
  char buffer[1 << 16];
  while (in.read(buffer, sizeof buffer) || in.gcount() > 0) {
    const std::streamsize n = in.gcount();
    for (std::streamsize i = 0; i < n; ++i) {
      h ^= static_cast<unsigned char>(buffer[i]);
      h *= 1099511628211ull;
    }
    if (!in) break;
  }
  return fmt::format("{:016x}", h);
}

std::string BuildHash() {
  static const std::string hash = FileHash("/proc/self/exe");
  return hash;
}

nlohmann::json ComparisonInputs(const CompareSettings& settings) {
  nlohmann::json scenarios = nlohmann::json::object();
  for (const std::string& name : settings.scenarios) {
    const ScenarioConfig sc = LoadScenario(ResolveScenarioPath(name));
    nlohmann::json files = {{"network", FileHash(ResolveNetworkPath(sc.network))}};
    if (!sc.routes.empty()) files["routes"] = FileHash(sc.routes);
    for (const std::string& f : ScenarioPolicyFiles(settings, sc))
      files[f == sc.policy_file ? "policy_file" : "general_policy_file"] = FileHash(f);
    scenarios[name] = {{"values", StreamValues(sc, settings)}, {"files", files}};
  }
  nlohmann::json policy_files = nlohmann::json::object();
  for (const std::string& p : settings.policies) {
    if (settings.Worlds().IsWorldDriven(p)) continue;
    const PolicySpec spec = PolicySpec::Parse(RegistrySpecText(p));
    if (const auto it = spec.parameters.find("file"); it != spec.parameters.end())
      policy_files[p] = FileHash(it->second);
  }
  return {
      {"intman_executable", BuildHash()}, {"scenarios", scenarios}, {"policy_files", policy_files}};
}

std::optional<std::string> InputsChange(const nlohmann::json& recorded, const nlohmann::json& now) {
  if (recorded == now) return std::nullopt;
  if (!recorded.is_object())
    return std::string("it records none of its inputs (begun by an earlier intman)");
  if (recorded.value("intman_executable", "") != now["intman_executable"])
    return std::string("it was begun by another build of intman (its executable differs)");
  const nlohmann::json& was = recorded.value("scenarios", nlohmann::json::object());
  for (const auto& [name, is] : now["scenarios"].items()) {
    if (!was.contains(name) || was[name] == is) continue;
    const nlohmann::json& w = was[name];
    if (w.value("values", nlohmann::json()) != is["values"])
      return fmt::format(
          "scenario {}: {}", name,
          FirstDifference(w.value("values", nlohmann::json::object()), is["values"]));
    for (const auto& [file, hash] : is["files"].items())
      if (w.value("files", nlohmann::json::object()).value(file, "") != hash)
        return fmt::format("scenario {}: its {} file has changed", name, file);
    return fmt::format("scenario {} has changed", name);
  }
  const nlohmann::json& files = recorded.value("policy_files", nlohmann::json::object());
  for (const auto& [policy, hash] : now["policy_files"].items())
    if (files.value(policy, "") != hash)
      return fmt::format("the file of policy {} has changed", policy);
  return std::string("its inputs have changed");
}

}  // namespace intman
