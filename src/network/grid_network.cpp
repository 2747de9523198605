#include "network/grid_network.hpp"

#include <fmt/format.h>

#include <pugixml.hpp>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <csignal>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>
#include <vector>

#include "network/sumo_tools.hpp"
#include "util/input_error.hpp"
#include "util/interrupt.hpp"
#include "util/subprocess.hpp"

namespace intman {
namespace {

namespace fs = std::filesystem;

struct GridNode {
  std::string id;
  double x = 0, y = 0;
  bool dead_end = false;
};

struct GridEdge {
  std::string id, from, to;
};

// netgenerate's plain nodes and edges: the grid's layout and ids.
void ReadPlain(const fs::path& prefix, std::vector<GridNode>& nodes, std::vector<GridEdge>& edges) {
  pugi::xml_document nod, edg;
  if (!nod.load_file((prefix.string() + ".nod.xml").c_str()) ||
      !edg.load_file((prefix.string() + ".edg.xml").c_str()))
    throw InputError("netgenerate: wrote no plain nodes and edges");
  for (const pugi::xml_node n : nod.child("nodes").children("node"))
    nodes.push_back({n.attribute("id").value(), n.attribute("x").as_double(),
                     n.attribute("y").as_double(),
                     std::string(n.attribute("type").value()) == "dead_end"});
  for (const pugi::xml_node e : edg.child("edges").children("edge"))
    edges.push_back(
        {e.attribute("id").value(), e.attribute("from").value(), e.attribute("to").value()});
}

std::string NodesXml(const std::vector<GridNode>& nodes, double w) {
  std::ostringstream out;
  out << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
         "<!-- A warehouse grid of the paper's junction (docs/design.md §18.1), laid out by\n"
         "     netgenerate. Every junction is the 4w x 4w square of the warehouse's. -->\n"
         "<nodes>\n";
  for (const GridNode& n : nodes) {
    out << fmt::format("  <node id=\"{}\" x=\"{}\" y=\"{}\" type=\"{}\"", n.id, PlainNumber(n.x),
                       PlainNumber(n.y), n.dead_end ? "dead_end" : "right_before_left");
    if (!n.dead_end)
      out << fmt::format(" shape=\"{0},{1} {2},{1} {2},{3} {0},{3}\"", PlainNumber(n.x - 2 * w),
                         PlainNumber(n.y - 2 * w), PlainNumber(n.x + 2 * w),
                         PlainNumber(n.y + 2 * w));
    out << "/>\n";
  }
  out << "</nodes>\n";
  return out.str();
}

std::string EdgesXml(const std::vector<GridEdge>& edges, const GridNetworkSpec& spec) {
  std::ostringstream out;
  out << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<edges>\n";
  for (const GridEdge& e : edges)
    out << fmt::format(
        "  <edge id=\"{}\" from=\"{}\" to=\"{}\" numLanes=\"2\" width=\"{}\" speed=\"{}\"/>\n",
        e.id, e.from, e.to, PlainNumber(spec.lane_width_m), PlainNumber(spec.speed_limit_mps));
  out << "</edges>\n";
  return out.str();
}

// The warehouse's movements at every junction (docs/design.md §2.4): lane 0
// straight on to lane 0, lane 1 left to lane 1 along the straight chord from
// (-w/2, 2w) to (2w, -w/2), both as seen coming from the north and turned to
// the approach's own direction d (the unit vector from the junction back
// towards where the robot comes from).
std::string ConnectionsXml(const std::vector<GridNode>& nodes, const std::vector<GridEdge>& edges,
                           double w) {
  std::map<std::string, const GridNode*> by_id;
  for (const GridNode& n : nodes) by_id[n.id] = &n;
  const auto unit = [&](const GridNode& from, const GridNode& to) {
    const double dx = to.x - from.x, dy = to.y - from.y, l = std::hypot(dx, dy);
    return std::pair{dx / l, dy / l};
  };
  std::map<std::string, std::vector<const GridEdge*>> out_of;  // by the node they leave
  for (const GridEdge& e : edges) out_of[e.from].push_back(&e);
  const auto leaving = [&](const GridNode& j, double ux, double uy) -> const GridEdge* {
    for (const GridEdge* e : out_of[j.id]) {
      const auto [ex, ey] = unit(j, *by_id.at(e->to));
      if (std::abs(ex - ux) < 1e-6 && std::abs(ey - uy) < 1e-6) return e;
    }
    return nullptr;
  };
  std::ostringstream out;
  out << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
         "<!-- One movement per incoming lane, the warehouse's (docs/design.md §2.4):\n"
         "     lane 0 straight to lane 0, lane 1 left to lane 1 along a straight chord. -->\n"
         "<connections>\n";
  for (const GridEdge& e : edges) {
    const GridNode& j = *by_id.at(e.to);
    if (j.dead_end) continue;
    const auto [dx, dy] = unit(j, *by_id.at(e.from));
    const GridEdge* straight = leaving(j, -dx, -dy);
    const GridEdge* left = leaving(j, dy, -dx);
    if (!straight || !left)
      throw std::logic_error(fmt::format("grid junction '{}' lacks a road", j.id));
    const auto at = [&](double x, double y) {
      return fmt::format("{},{}", PlainNumber(j.x + x * dy + y * dx),
                         PlainNumber(j.y - x * dx + y * dy));
    };
    out << fmt::format("  <connection from=\"{}\" to=\"{}\" fromLane=\"0\" toLane=\"0\"/>\n", e.id,
                       straight->id);
    out << fmt::format(
        "  <connection from=\"{}\" to=\"{}\" fromLane=\"1\" toLane=\"1\" shape=\"{} {}\"/>\n", e.id,
        left->id, at(-w / 2, 2 * w), at(2 * w, -w / 2));
  }
  out << "</connections>\n";
  return out.str();
}

}  // namespace

void CheckGridNetworkSpec(const GridNetworkSpec& spec) {
  if (spec.columns < 1 || spec.columns > 100)
    throw InputError(fmt::format("--columns: must be 1 ... 100 junctions, got {}", spec.columns));
  if (spec.rows < 1 || spec.rows > 100)
    throw InputError(fmt::format("--rows: must be 1 ... 100 junctions, got {}", spec.rows));
  // SUMO keeps a lane at least 0.1 m long, and the files hold millimetres.
  CheckSpecRange("--link-length", spec.link_length_m, 0.1, 10000.0, "m");
  CheckSpecRange("--boundary-length", spec.boundary_length_m, 0.1, 10000.0, "m");
  CheckSpecRange("--lane-width", spec.lane_width_m, 0.05, 10.0, "m");
  CheckSpecRange("--speed-limit", spec.speed_limit_mps, 0.01, 50.0, "m/s");
}

void CheckGridNetworkName(const std::string& name) {
  const bool plain =
      !name.empty() && name.find("--") == std::string::npos && name[0] != '-' && name[0] != '.' &&
      std::all_of(name.begin(), name.end(), [](char c) {
        return std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '_' || c == '-';
      });
  if (!plain)
    throw InputError(fmt::format(
        "--out: the directory's name '{}' names the network's files: letters, digits, '.', '_' "
        "and '-' only (not first, and no '--')",
        name));
}

double GridSpacing(const GridNetworkSpec& spec) {
  return spec.link_length_m + 4 * spec.lane_width_m;
}

void WriteGridNetwork(const GridNetworkSpec& spec, const fs::path& dir, const std::string& name,
                      const volatile std::sig_atomic_t* interrupted) {
  CheckGridNetworkSpec(spec);
  CheckGridNetworkName(name);
  fs::create_directories(dir / ".netgenerate");
  const double w = spec.lane_width_m;
  RunSumoTool({"netgenerate",
               "--grid",
               "--grid.x-number",
               std::to_string(spec.columns),
               "--grid.y-number",
               std::to_string(spec.rows),
               "--grid.x-length",
               PlainNumber(GridSpacing(spec)),
               "--grid.y-length",
               PlainNumber(GridSpacing(spec)),
               "--grid.attach-length",
               PlainNumber(spec.boundary_length_m + 2 * w),
               "--precision",
               "3",
               "--no-turnarounds",
               "--xml-validation",
               "never",
               "--plain-output-prefix",
               ".netgenerate/g",
               "--output-file",
               ".netgenerate/g.net.xml"},
              dir, ".netgenerate/netgenerate.log", interrupted);
  std::vector<GridNode> nodes;
  std::vector<GridEdge> edges;
  ReadPlain(dir / ".netgenerate" / "g", nodes, edges);
  BuildWithNetconvert(
      dir, name, {NodesXml(nodes, w), EdgesXml(edges, spec), ConnectionsXml(nodes, edges, w)},
      "the grid (docs/design.md §18.1)", ".netgenerate/netconvert.log", interrupted);
  fs::remove_all(dir / ".netgenerate");
}

}  // namespace intman
