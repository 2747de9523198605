#include "cli/network_command.hpp"

#include <CLI/CLI.hpp>

#include <iostream>
#include <memory>
#include <string>

#include <fmt/format.h>

#include "network/grid_network.hpp"
#include "network/network.hpp"
#include "util/output_directory.hpp"

namespace intman {
namespace {

struct GridOptions {
  GridNetworkSpec spec;
  std::string out;
  bool quiet = false;
};

int WriteGrid(const GridOptions& o) {
  CheckGridNetworkSpec(o.spec);
  OutputDirectory out(o.out, OutputKind::kNetwork);
  const std::string name = out.target().filename().string();
  WriteGridNetwork(o.spec, out.File(""), name);
  // What the run will load: every junction managed, the paper's (§2.4).
  NetworkOptions load;
  load.several_junctions = true;
  const Network network = LoadNetwork(out.File(name + ".net.xml").string(), load);
  out.Commit();
  if (!o.quiet)
    std::cout << fmt::format(
        "{}: {} x {} grid, {} junctions, links of {} m, boundary roads of {} m\n",
        (out.target() / (name + ".net.xml")).string(), o.spec.columns, o.spec.rows,
        network.junctions.size(), o.spec.link_length_m, o.spec.boundary_length_m);
  return 0;
}

}  // namespace

NetworkCommand AddNetworkCommand(CLI::App& app) {
  CLI::App* c = app.add_subcommand("network", "Make SUMO networks of several junctions");
  c->require_subcommand(1);
  auto o = std::make_shared<GridOptions>();
  CLI::App* grid = c->add_subcommand(
      "grid",
      "Write a warehouse grid of the paper's junction (2 + 2 lanes per road, docs/design.md "
      "§18.1), laid out by SUMO's netgenerate and built by netconvert: DIR/NAME.net.xml and its "
      "plain sources (NAME is DIR's name)");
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
  return {c, [o] { return WriteGrid(*o); }};
}

}  // namespace intman
