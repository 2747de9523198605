#include "scenario/baseline_policies.hpp"

#include <stdexcept>

#include <fmt/format.h>

#include "intman/policy_registry.hpp"

namespace intman {

std::optional<std::string> PolicyProblem(const std::string& policy) {
  if (policy == kSumoNativePolicy) return std::nullopt;
  try {
    const PolicyRegistry registry = BuiltinPolicies();
    const PolicySpec spec = PolicySpec::Parse(policy);
    auto why = registry.Problem(spec);
    if (why && !registry.Find(spec.name))
      return fmt::format("{}, or the baseline {}", *why, kSumoNativePolicy);
    return why;
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
}

}  // namespace intman
