#pragma once
// Baselines that are not crossing-order policies of the controller (those are
// in the policy registry, controller/include/intman/policy_registry.hpp): a
// run with one of these names does not run IntMan's controller at all.
#include <optional>
#include <string>
#include <string_view>

namespace intman {

// SUMO's own junction logic and car following drive the robots (src/run/native_run.hpp).
inline constexpr std::string_view kSumoNativePolicy = "sumo-native";
inline constexpr std::string_view kSumoNativeDescription =
    "no IntMan control: SUMO's own junction logic and car following drive the robots "
    "(--backend sumo only; a baseline)";

// Why `policy` (a registry spec such as "bestseq:max_orders=60", or a
// baseline's name) names nothing a run can use, in one line; nullopt when it does.
std::optional<std::string> PolicyProblem(const std::string& policy);

}  // namespace intman
