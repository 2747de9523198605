#include "cli/network_command.hpp"

#include <CLI/CLI.hpp>

#include <cmath>
#include <iostream>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <tuple>
#include <vector>

#include <fmt/format.h>

#include "network/grid_network.hpp"
#include "network/junction_variant.hpp"
#include "network/network.hpp"
#include "run/network_links.hpp"
#include "run/prepared_run.hpp"
#include "scenario/scenario.hpp"
#include "util/data_paths.hpp"
#include "util/input_error.hpp"
#include "util/interrupt.hpp"
#include "util/output_directory.hpp"

namespace intman {
namespace {

struct GridOptions {
  GridNetworkSpec spec;
  std::string out;
  bool quiet = false;
};

// What netconvert built is what was asked for: every junction the paper's
// (docs/design.md §2.4), with links and boundary roads of the spec's lengths (SUMO rounds to
// millimetres and keeps lanes at least 0.1 m long).
void CheckBuilt(const Network& network, const GridNetworkSpec& spec) {
  const size_t junctions = static_cast<size_t>(spec.columns) * static_cast<size_t>(spec.rows);
  if (network.junctions.size() != junctions)
    throw std::runtime_error(
        fmt::format("netconvert built {} junctions, not {}", network.junctions.size(), junctions));
  std::set<std::string> links;  // the lanes between two junctions
  for (const ChainedLink& l : ChainedLinks(network, 0.0)) links.insert(l.lane);
  for (const SumoIntersection& j : network.junctions)
    for (const SumoLanePath& p : j.paths) {
      const bool chained = links.count(p.outgoing_lane) > 0;
      const double asked = chained ? spec.link_length_m : spec.boundary_length_m;
      if (std::abs(p.exit_length_m - asked) > 2e-3)
        throw InputError(fmt::format(
            "{}: netconvert built lane '{}' {:.3f} m long, not the {} m asked for (SUMO keeps "
            "lanes at least 0.1 m long)",
            chained ? "--link-length" : "--boundary-length", p.outgoing_lane, p.exit_length_m,
            asked));
    }
}

int WriteGrid(const GridOptions& o, const volatile std::sig_atomic_t* interrupted) {
  CheckGridNetworkSpec(o.spec);
  OutputDirectory out(o.out, OutputKind::kNetwork);
  const std::string name = out.target().filename().string();
  CheckGridNetworkName(name);
  WriteGridNetwork(o.spec, out.File(""), name, interrupted);
  // What the run will load: every junction managed, the paper's (docs/design.md §2.4).
  const Network network = LoadNetwork(out.File(name + ".net.xml").string(),
                                      {.geometry = {}, .several_junctions = true});
  CheckBuilt(network, o.spec);
  ThrowIfInterrupted(interrupted);
  out.Commit();
  if (!o.quiet)
    std::cout << fmt::format(
        "{}: {} x {} grid, {} junctions, links of {} m, boundary roads of {} m\n",
        (out.target() / (name + ".net.xml")).string(), o.spec.columns, o.spec.rows,
        network.junctions.size(), o.spec.link_length_m, o.spec.boundary_length_m);
  return 0;
}

struct JunctionOptions {
  JunctionVariantSpec spec;
  std::string turns = "left";
  std::string out;
  bool quiet = false;
};

void ParseTurns(const std::string& turns, JunctionVariantSpec& spec) {
  static const std::map<std::string, std::pair<bool, bool>> kTurns = {{"none", {false, false}},
                                                                      {"left", {true, false}},
                                                                      {"right", {false, true}},
                                                                      {"left,right", {true, true}},
                                                                      {"right,left", {true, true}}};
  const auto it = kTurns.find(turns);
  if (it == kTurns.end())
    throw InputError(
        fmt::format("--turns: '{}' is not one of none, left, right, left,right", turns));
  std::tie(spec.left_turns, spec.right_turns) = it->second;
}

// What netconvert built is what was asked for: one junction of the spec's
// movements, approaches and exits of its lengths (millimetres).
void CheckBuilt(const Network& network, const JunctionVariantSpec& spec) {
  const size_t paths = network.junctions.empty() ? 0 : network.junctions.front().paths.size();
  if (network.junctions.size() != 1 || static_cast<int>(paths) != JunctionVariantPaths(spec))
    throw std::runtime_error(
        fmt::format("netconvert built {} junction(s) with {} lane paths, not one with {}",
                    network.junctions.size(), paths, JunctionVariantPaths(spec)));
  for (const SumoLanePath& p : network.junctions.front().paths) {
    if (std::abs(p.approach_length_m - spec.approach_length_m) > 2e-3)
      throw InputError(
          fmt::format("--approach-length: netconvert built lane '{}' {:.3f} m long, "
                      "not the {} m asked for",
                      p.incoming_lane, p.approach_length_m, spec.approach_length_m));
    if (std::abs(p.exit_length_m - spec.exit_length_m) > 2e-3)
      throw InputError(
          fmt::format("--exit-length: netconvert built lane '{}' {:.3f} m long, not "
                      "the {} m asked for",
                      p.outgoing_lane, p.exit_length_m, spec.exit_length_m));
  }
}

int WriteJunction(JunctionOptions o, const volatile std::sig_atomic_t* interrupted) {
  ParseTurns(o.turns, o.spec);
  CheckJunctionVariantSpec(o.spec);
  OutputDirectory out(o.out, OutputKind::kNetwork);
  const std::string name = out.target().filename().string();
  CheckGridNetworkName(name);
  WriteJunctionVariant(o.spec, out.File(""), name, interrupted);
  // What a run will load: one managed junction of the spec's movements.
  const Network network = LoadNetwork(out.File(name + ".net.xml").string());
  CheckBuilt(network, o.spec);
  ThrowIfInterrupted(interrupted);
  out.Commit();
  if (!o.quiet)
    std::cout << fmt::format(
        "{}: {} roads, {} lane paths ({} straight lane(s) per road, turns {}), approaches {} m, "
        "exits {} m\n",
        (out.target() / (name + ".net.xml")).string(), o.spec.roads,
        network.junctions.front().paths.size(), o.spec.straight_lanes, o.turns,
        o.spec.approach_length_m, o.spec.exit_length_m);
  return 0;
}

struct CheckOptions {
  std::string scenario = "default";
  std::optional<std::string> network;  // none: the scenario's
};

// The links of a network of junctions for a scenario's robots, as CSV, once
// condition (C) of docs/design.md §18.2 holds for every one of them.
int CheckLinks(const CheckOptions& o, const volatile std::sig_atomic_t* interrupted) {
  ScenarioConfig sc = LoadScenario(ResolveScenarioPath(o.scenario));
  if (o.network) {
    if (o.network->empty()) throw InputError("--network: empty (a .net.xml, or @NAME)");
    sc.network = *o.network;
  }
  sc.Validate();
  const PreparedNetwork prepared =
      PrepareNetwork(sc, ResolveNetworkPath(sc.network), true, interrupted);
  const std::vector<ChainedLink> links = ChainedLinks(prepared.network, sc.robots.length_m);
  // The links first, so that a short link is named as one; then the
  // approaches from the boundary.
  CheckChainedApproaches(sc, prepared.network, links);
  CheckBoundaryApproaches(sc, prepared.network, links);
  std::cout << "lane,from_junction,from_path,to_junction,to_path,length_m,offset_m,split_m,"
               "approach_m,needed_m\n";
  for (const ChainedLink& l : links)
    std::cout << fmt::format("{},{},{},{},{},{:.6f},{:.6f},{:.6f},{:.6f},{:.6f}\n", l.lane,
                             l.from_junction, l.from_path, l.to_junction, l.to_path, l.length_m,
                             l.offset_m, l.split_m, l.approach_m,
                             NeededApproach(sc, prepared.network, l));
  return 0;
}

}  // namespace

NetworkCommand AddNetworkCommand(CLI::App& app, const volatile std::sig_atomic_t* interrupted) {
  CLI::App* c = app.add_subcommand(
      "network", "Make SUMO networks: grids of junctions, junction variants, and check links");
  c->require_subcommand(1);
  auto o = std::make_shared<GridOptions>();
  CLI::App* grid = c->add_subcommand(
      "grid",
      "Write a warehouse grid of the paper's junction (2 + 2 lanes per road), laid out by SUMO's "
      "netgenerate and built by netconvert: DIR/NAME.net.xml and its plain sources (NAME is "
      "DIR's name; docs/design.md §18.1)");
  grid->add_option("--columns", o->spec.columns, "Junctions along x")->capture_default_str();
  grid->add_option("--rows", o->spec.rows, "Junctions along y")->capture_default_str();
  grid->add_option("--link-length", o->spec.link_length_m,
                   "Lane length between two junctions: the exit of one and the approach of the "
                   "next [m]")
      ->capture_default_str();
  grid->add_option("--boundary-length", o->spec.boundary_length_m,
                   "Lane length between a dead end of the boundary and its junction [m]")
      ->capture_default_str();
  grid->add_option("--lane-width", o->spec.lane_width_m, "Lane width [m]")->capture_default_str();
  grid->add_option("--speed-limit", o->spec.speed_limit_mps, "Lane speed limit [m/s]")
      ->capture_default_str();
  grid->add_option("--out", o->out, "Directory to write (an earlier network there is replaced)")
      ->required();
  grid->add_flag("--quiet", o->quiet, "No summary line");
  auto jo = std::make_shared<JunctionOptions>();
  CLI::App* junction = c->add_subcommand(
      "junction",
      "Write one junction of a family (3 or 4 roads, lanes straight on and turning lanes, every "
      "lane one movement), built by SUMO's netconvert: DIR/NAME.net.xml and its plain sources "
      "(NAME is DIR's name; docs/design.md §18.7)");
  junction->add_option("--roads", jo->spec.roads, "4: a crossing; 3: a T (no road to the west)")
      ->capture_default_str();
  junction
      ->add_option("--straight-lanes", jo->spec.straight_lanes,
                   "Lanes per road that go straight on")
      ->capture_default_str();
  junction
      ->add_option("--turns", jo->turns,
                   "Turning lanes on every road: none, left, right or left,right")
      ->capture_default_str();
  junction
      ->add_option("--approach-length", jo->spec.approach_length_m,
                   "Incoming lane length, from its dead end to the junction [m]")
      ->capture_default_str();
  junction
      ->add_option("--exit-length", jo->spec.exit_length_m,
                   "Outgoing lane length, from the junction to its dead end [m]")
      ->capture_default_str();
  junction->add_option("--lane-width", jo->spec.lane_width_m, "Lane width [m]")
      ->capture_default_str();
  junction->add_option("--speed-limit", jo->spec.speed_limit_mps, "Lane speed limit [m/s]")
      ->capture_default_str();
  junction
      ->add_option("--out", jo->out, "Directory to write (an earlier network there is replaced)")
      ->required();
  junction->add_flag("--quiet", jo->quiet, "No summary line");
  auto k = std::make_shared<CheckOptions>();
  CLI::App* check = c->add_subcommand(
      "check",
      "Check every link between two junctions of a network for a scenario's robots (its chained "
      "approach holds a stop from the speed bound, docs/design.md §18.2) and print the links as "
      "CSV");
  check
      ->add_option("--scenario", k->scenario,
                   "Scenario: preset name, TOML file or scenario directory (its robots and plan "
                   "step)")
      ->capture_default_str();
  check->add_option("--network", k->network,
                    "SUMO network (.net.xml, or @NAME of a built one) instead of the scenario's");
  return {c, [o, jo, k, grid, junction, interrupted] {
            if (*grid) return WriteGrid(*o, interrupted);
            if (*junction) return WriteJunction(*jo, interrupted);
            return CheckLinks(*k, interrupted);
          }};
}

}  // namespace intman
