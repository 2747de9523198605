#include "cli/capacity_command.hpp"

#include <CLI/CLI.hpp>

#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <nlohmann/json.hpp>

#include "run/scenario_capacity.hpp"
#include "util/data_paths.hpp"
#include "util/input_error.hpp"

namespace intman {
namespace {

// A clique row binds the clique bound when its dual price is above this.
constexpr double kBinding = 1e-9;

struct CapacityOptions {
  std::string scenario = "default";
  std::vector<std::string> sets;  // KEY=VALUE
  bool json = false;
};

ScenarioConfig CapacityScenario(const CapacityOptions& o) {
  ScenarioConfig sc = LoadScenario(ResolveScenarioPath(o.scenario));
  std::vector<ScenarioOverride> overrides;
  for (const std::string& s : o.sets) {
    const size_t eq = s.find('=');
    if (eq == std::string::npos || eq == 0)
      throw InputError(fmt::format("--set: expected KEY=VALUE, got '{}'", s));
    overrides.push_back({s.substr(0, eq), s.substr(eq + 1)});
  }
  if (!overrides.empty()) sc = ApplyOverrides(sc, overrides);
  sc.Validate();
  return sc;
}

nlohmann::json ToJson(const ScenarioConfig& sc, const Geometry& g,
                      const std::vector<LaneRobots>& robots, const CapacityBound& b) {
  nlohmann::json j = {{"scenario", sc.name},
                      {"network", sc.network},
                      {"lane_count", b.lanes.size()},
                      {"capacity", b.capacity},
                      {"lp_value", b.lp_value},
                      {"clique_capacity", b.clique_capacity},
                      {"equal_flow_capacity", b.equal_flow_capacity},
                      {"equal_flow_clique_capacity", b.equal_flow_clique_capacity},
                      {"lanes", nlohmann::json::array()},
                      {"schedule", nlohmann::json::array()},
                      {"cliques", nlohmann::json::array()}};
  for (size_t k = 0; k < b.lanes.size(); ++k) {
    const LaneCapacity& l = b.lanes[k];
    const LaneGeometry& lane = g.lane(l.lane);
    j["lanes"].push_back({{"lane", l.lane},
                          {"length_m", robots[k].length_m},
                          {"vmax_mps", robots[k].vmax_mps},
                          {"intersection_length_m", lane.intersection_length_m},
                          {"rear_end_clearance_m", lane.rear_end_clearance_m},
                          {"headway_s", l.headway_s},
                          {"occupancy_s", l.occupancy_s},
                          {"flow", l.flow}});
  }
  for (const LaneSet& s : b.schedule)
    j["schedule"].push_back({{"lanes", s.lanes}, {"share", s.weight}});
  for (const LaneSet& c : b.cliques)
    j["cliques"].push_back({{"lanes", c.lanes},
                            {"load", c.load},
                            {"dual", c.weight},
                            {"binding", c.weight > kBinding}});
  return j;
}

void PrintText(const ScenarioConfig& sc, const Geometry& g, const std::vector<LaneRobots>& robots,
               const CapacityBound& b) {
  std::cout << fmt::format("capacity bound of {} ({}), docs/design.md §11.4\n", sc.name,
                           sc.network);
  std::cout << fmt::format("{:>4} {:>7} {:>10} {:>7} {:>7} {:>8} {:>8} {:>16}\n", "lane", "L [m]",
                           "vmax [m/s]", "w [m]", "c [m]", "h [s]", "tau [s]", "flow [robots/s]");
  for (size_t k = 0; k < b.lanes.size(); ++k) {
    const LaneCapacity& l = b.lanes[k];
    const LaneGeometry& lane = g.lane(l.lane);
    std::cout << fmt::format(
        "{:>4} {:>7.3f} {:>10.3f} {:>7.3f} {:>7.3f} {:>8.4f} {:>8.4f} {:>16.4f}\n", l.lane,
        robots[k].length_m, robots[k].vmax_mps, lane.intersection_length_m,
        lane.rear_end_clearance_m, l.headway_s, l.occupancy_s, l.flow);
  }
  std::cout << "a schedule at the optimum (lanes crossing together: share of time):\n";
  for (const LaneSet& s : b.schedule)
    std::cout << fmt::format("  {{{}}}: {:.4f}\n", fmt::join(s.lanes, ","), s.weight);
  std::cout << fmt::format(
      "clique bound {:.4f} robots/s; of {} maximal conflict cliques, binding "
      "(dual price > 0):\n",
      b.clique_capacity, b.cliques.size());
  for (const LaneSet& c : b.cliques)
    if (c.weight > kBinding)
      std::cout << fmt::format("  {{{}}}: load {:.4f}, price {:.4f}\n", fmt::join(c.lanes, ","),
                               c.load, c.weight);
  const double n = static_cast<double>(b.lanes.size());
  std::cout << fmt::format(
      "capacity: {:.4f} robots/s ({:.4f} robots/lane/s over {} lanes; LP primal {:.4f})\n",
      b.capacity, b.capacity / n, b.lanes.size(), b.lp_value);
  std::cout << fmt::format(
      "equal flows on every lane: {:.4f} robots/s ({:.4f} robots/lane/s; clique form {:.4f})\n",
      b.equal_flow_capacity, b.equal_flow_capacity / n, b.equal_flow_clique_capacity);
}

int Capacity(const CapacityOptions& o) {
  const ScenarioConfig sc = CapacityScenario(o);
  NetworkCache networks;
  const auto network = networks.Get(sc);
  const Geometry& g = network->intersection().geometry;
  const std::vector<LaneRobots> robots = ScenarioLaneRobots(sc, *network);
  const CapacityBound b = ScenarioCapacity(sc, networks);
  if (o.json)
    std::cout << ToJson(sc, g, robots, b).dump(2) << "\n";
  else
    PrintText(sc, g, robots, b);
  return 0;
}

}  // namespace

CapacityCommand AddCapacityCommand(CLI::App& app) {
  auto o = std::make_shared<CapacityOptions>();
  CLI::App* c = app.add_subcommand(
      "capacity",
      "Upper bound on the throughput a scenario's junction can carry with its robots: conflict "
      "zones exclusive, platoons at the smallest headway (6) allows (docs/design.md §11.4)");
  c->add_option("--scenario", o->scenario,
                "Scenario: preset name (default, sim-1 ... sim-9, lab, long-approach, grid3x3, "
                "grid3x3-heterogeneous, grid3x3-hotspot, grid3x3-staggered), TOML file "
                "or scenario directory")
      ->capture_default_str();
  c->add_option("--set", o->sets,
                "Override a scenario key, e.g. robots.vmax_mps=2.0 or "
                "robots.lane_vmax_mps.3=1.2 (repeatable)")
      ->expected(1)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  c->add_flag("--json", o->json,
              "Print JSON (capacity, lp_value, equal_flow_capacity, lanes[], cliques[]) instead "
              "of text");
  return {c, [o] { return Capacity(*o); }};
}

}  // namespace intman
