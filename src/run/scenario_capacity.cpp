#include "run/scenario_capacity.hpp"

#include <algorithm>
#include <iostream>
#include <stdexcept>

#include <fmt/format.h>

#include "demand/route_file.hpp"
#include "demand/stream_generator.hpp"
#include "util/data_paths.hpp"
#include "util/input_error.hpp"

namespace intman {

std::vector<LaneRobots> ScenarioLaneRobots(const ScenarioConfig& sc,
                                           const PreparedNetwork& network) {
  const Geometry& geometry = network.intersection().geometry;
  std::vector<LaneRobots> out;
  for (const LaneGeometry& lane : geometry.lanes())
    out.push_back({lane.id, sc.robots.length_m, EffectiveVmax(sc, lane)});
  if (sc.routes.empty()) return out;
  // A route file's robots carry their own vTypes: the bound takes the
  // shortest and fastest of each lane (still a bound for every other mix).
  for (const TentativeRobot& r : LoadStream(sc, network.network))
    for (LaneRobots& l : out)
      if (l.lane == r.params.lane) {
        l.length_m = std::min(l.length_m, r.params.length_m);
        l.vmax_mps = std::max(l.vmax_mps, r.params.vmax_mps);
      }
  return out;
}

CapacityBound ScenarioCapacity(const ScenarioConfig& sc, NetworkCache& networks) {
  const auto network = networks.Get(sc);
  try {
    return ComputeCapacityBound(network->intersection().geometry, ScenarioLaneRobots(sc, *network));
  } catch (const std::invalid_argument& e) {
    throw InputError(sc.source_path + ": " + e.what());
  }
}

std::map<std::string, CapacityBound> ScenarioCapacities(const std::vector<std::string>& scenarios) {
  NetworkCache networks;
  std::map<std::string, CapacityBound> out;
  for (const std::string& name : scenarios) {
    try {
      const ScenarioConfig sc = LoadScenario(ResolveScenarioPath(name));
      // The bound is one junction's (docs/design.md §11.4): a network's
      // tables leave its columns empty, as the docs say.
      if (networks.Get(sc, /*several_junctions=*/true)->several_junctions()) continue;
      out[name] = ScenarioCapacity(sc, networks);
    } catch (const InputError& e) {  // the tables leave its capacity columns empty: said so
      std::cerr << fmt::format(
          "intman: warning: scenario {}: no capacity bound, its capacity columns are empty: {}\n",
          name, e.what());
    }
  }
  return out;
}

}  // namespace intman
