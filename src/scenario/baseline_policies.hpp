#pragma once
// Baselines that are not crossing-order policies of the controller (those are
// in the policy registry, controller/include/intman/policy_registry.hpp): a
// run with one of these names does not run IntMan's controller at all; a
// world-driven entry of the world registry (run/world_registry.hpp) runs it.
// The scenario files name them as policies, so they are known here, below
// the worlds, by name only.
#include <optional>
#include <string>
#include <string_view>

namespace intman {

// SUMO's own junction logic and car following drive the robots (sumo/sumo_world_entry.hpp).
inline constexpr std::string_view kSumoNativePolicy = "sumo-native";

// Why `policy` (a registry spec such as "bestseq:max_orders=60", or a
// baseline's name) names nothing a run can use, in one line; nullopt when it does.
std::optional<std::string> PolicyProblem(const std::string& policy);

}  // namespace intman
