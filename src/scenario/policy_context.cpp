#include "scenario/policy_context.hpp"

#include "util/data_paths.hpp"

namespace intman {

PolicyContext ScenarioPolicyContext(const ScenarioConfig& sc, uint64_t seed) {
  PolicyContext c;
  c.seed = seed;
  c.policy_file = sc.policy_file;
  c.general_policy_file = GeneralPolicyPath();
  return c;
}

std::string LearnedPolicyFileOf(const ScenarioConfig& sc, const PolicyEntry& entry) {
  if (!entry.needs_file) return "";
  if (!sc.policy_file.empty() || !entry.runs_general_policy) return sc.policy_file;
  return GeneralPolicyPath();
}

}  // namespace intman
