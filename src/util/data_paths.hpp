#pragma once
// Where the built-in data lives: scenario presets and built networks, found in
// the build tree when run from it and in the install tree otherwise (or in the
// directories named by INTMAN_SCENARIO_DIR / INTMAN_NETWORK_DIR).
#include <string>

namespace intman {

// A scenario argument: an existing file path, a scenario directory (its
// scenario.toml), or a preset name such as "sim-2" or "default"
// (scenarios/NAME.toml). Throws InputError if none of these.
std::string ResolveScenarioPath(const std::string& scenario);
// A network value of a scenario: "@NAME" is the built network NAME.net.xml
// (or NAME/NAME.net.xml, a grid the build made); anything else is returned
// unchanged (a file path).
std::string ResolveNetworkPath(const std::string& network);
// The shipped general policy (scenarios/policies/general.policy.json, the
// policy `--policy cml` runs on a junction whose scenario names no
// policy_file; docs/design.md §8.6), or "" when none is installed.
std::string GeneralPolicyPath();

}  // namespace intman
