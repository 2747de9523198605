#pragma once
// What a scenario gives the policies of its runs (their PolicyContext): the
// stream's seed, its policy_file, and the shipped general policy that `cml`
// falls back to (docs/design.md §8.6).
#include <cstdint>
#include <string>

#include "intman/policy_registry.hpp"
#include "scenario/scenario.hpp"

namespace intman {

PolicyContext ScenarioPolicyContext(const ScenarioConfig& sc, uint64_t seed);
inline PolicyContext ScenarioPolicyContext(const ScenarioConfig& sc) {
  return ScenarioPolicyContext(sc, sc.seed);
}

// The file the learned policy `entry`, named without file=, loads on `sc`:
// the scenario's policy_file, else the general policy if it runs one; "" when
// neither (or `entry` is no learned policy).
std::string LearnedPolicyFileOf(const ScenarioConfig& sc, const PolicyEntry& entry);

}  // namespace intman
