#pragma once
// The capacity bound (docs/design.md §11.4) of a scenario: its prepared
// junction and its robots, the most favourable per lane (the smallest length,
// the largest speed bound: the scenario's own robots and, for a route file,
// every robot in it).
#include <map>
#include <string>
#include <vector>

#include "intman/capacity_bound.hpp"
#include "run/prepared_run.hpp"
#include "scenario/scenario.hpp"

namespace intman {

// Per lane of the prepared junction, the robots the bound assumes.
std::vector<LaneRobots> ScenarioLaneRobots(const ScenarioConfig& scenario,
                                           const PreparedNetwork& network);

// The bound of a validated scenario. Throws InputError (one line naming the
// scenario file) on a network or route file it cannot read.
CapacityBound ScenarioCapacity(const ScenarioConfig& scenario, NetworkCache& networks);

// The bound of each named scenario (preset, TOML file or scenario directory,
// as intman compare takes them), by name; one that does not load
// (a merged shard's scenario directory that is not on this machine) is left
// out, with a warning on stderr naming it.
std::map<std::string, CapacityBound> ScenarioCapacities(const std::vector<std::string>& scenarios);

}  // namespace intman
