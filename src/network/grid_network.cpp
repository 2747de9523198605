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

#include "util/input_error.hpp"
#include "util/interrupt.hpp"
#include "util/output_directory.hpp"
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

void CheckRange(const char* field, double value, double low, double high, const char* unit) {
  if (!(value >= low && value <= high && std::isfinite(value)))
    throw InputError(
        fmt::format("{}: must be in [{}, {}] {}, got {}", field, low, high, unit, value));
}

// Runs one of SUMO's tools in `dir`; an interrupt that ended it ends the command.
void RunTool(const std::vector<std::string>& argv, const fs::path& dir, const std::string& log,
             const volatile std::sig_atomic_t* interrupted) {
  const ProgramEnd end = RunProgram(argv, dir, log, interrupted);
  ThrowIfInterrupted(interrupted);
  if (end.spawn_errno != 0)
    throw InputError(fmt::format("{}: cannot be started: {} (is SUMO installed?)", argv[0],
                                 std::strerror(end.spawn_errno)));
  if (end.signal == SIGINT || end.signal == SIGTERM) throw Interrupted(end.signal);
  if (!end.ok()) {
    const std::string said = ErrorLineOf(dir / log);
    throw InputError(fmt::format("{} failed ({} {}){}{}", argv[0], end.signal ? "signal" : "exit",
                                 end.signal ? end.signal : end.exit_code, said.empty() ? "" : ": ",
                                 said));
  }
}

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

std::string Number(double v) { return fmt::format("{:.3f}", std::abs(v) < 5e-4 ? 0.0 : v); }

std::string NodesXml(const std::vector<GridNode>& nodes, double w) {
  std::ostringstream out;
  out << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
         "<!-- A warehouse grid of the paper's junction (docs/design.md §18.1), laid out by\n"
         "     netgenerate. Every junction is the 4w x 4w square of the warehouse's. -->\n"
         "<nodes>\n";
  for (const GridNode& n : nodes) {
    out << fmt::format("  <node id=\"{}\" x=\"{}\" y=\"{}\" type=\"{}\"", n.id, Number(n.x),
                       Number(n.y), n.dead_end ? "dead_end" : "right_before_left");
    if (!n.dead_end)
      out << fmt::format(" shape=\"{0},{1} {2},{1} {2},{3} {0},{3}\"", Number(n.x - 2 * w),
                         Number(n.y - 2 * w), Number(n.x + 2 * w), Number(n.y + 2 * w));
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
        e.id, e.from, e.to, Number(spec.lane_width_m), Number(spec.speed_limit_mps));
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
      return fmt::format("{},{}", Number(j.x + x * dy + y * dx), Number(j.y - x * dx + y * dy));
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

std::string ConfigXml(const std::string& name) {
  return fmt::format(R"(<?xml version="1.0" encoding="UTF-8"?>
<!-- netconvert options for the grid (docs/design.md §18.1):
     netconvert -c {0}.netccfg -o {0}.net.xml -->
<configuration>
  <input>
    <node-files value="{0}.nod.xml"/>
    <edge-files value="{0}.edg.xml"/>
    <connection-files value="{0}.con.xml"/>
  </input>
  <processing>
    <offset.disable-normalization value="true"/>
    <no-turnarounds value="true"/>
  </processing>
  <output>
    <precision value="3"/>
  </output>
  <report>
    <xml-validation value="never"/>
  </report>
</configuration>
)",
                     name);
}

// SUMO heads what it writes with the date and its options, paths made
// absolute (the staging directory's); the same spec must give the same bytes.
void DropHeader(const fs::path& file, const std::string& name) {
  std::ifstream in(file);
  std::stringstream text;
  text << in.rdbuf();
  in.close();
  std::string xml = text.str();
  const size_t begin = xml.find("<!-- generated on ");
  const size_t end = begin == std::string::npos ? begin : xml.find("-->", begin);
  if (end == std::string::npos)
    throw std::runtime_error(file.string() + ": no netconvert header to replace");
  xml.replace(begin, end + 3 - begin,
              fmt::format("<!-- built by netconvert from {}.netccfg -->", name));
  WriteTextFile(file, xml);
}

}  // namespace

void CheckGridNetworkSpec(const GridNetworkSpec& spec) {
  if (spec.columns < 1 || spec.columns > 100)
    throw InputError(fmt::format("--columns: must be 1 ... 100 junctions, got {}", spec.columns));
  if (spec.rows < 1 || spec.rows > 100)
    throw InputError(fmt::format("--rows: must be 1 ... 100 junctions, got {}", spec.rows));
  // SUMO keeps a lane at least 0.1 m long, and the files hold millimetres.
  CheckRange("--link-length", spec.link_length_m, 0.1, 10000.0, "m");
  CheckRange("--boundary-length", spec.boundary_length_m, 0.1, 10000.0, "m");
  CheckRange("--lane-width", spec.lane_width_m, 0.05, 10.0, "m");
  CheckRange("--speed-limit", spec.speed_limit_mps, 0.01, 50.0, "m/s");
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
  RunTool({"netgenerate",
           "--grid",
           "--grid.x-number",
           std::to_string(spec.columns),
           "--grid.y-number",
           std::to_string(spec.rows),
           "--grid.x-length",
           Number(GridSpacing(spec)),
           "--grid.y-length",
           Number(GridSpacing(spec)),
           "--grid.attach-length",
           Number(spec.boundary_length_m + 2 * w),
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
  WriteTextFile(dir / (name + ".nod.xml"), NodesXml(nodes, w));
  WriteTextFile(dir / (name + ".edg.xml"), EdgesXml(edges, spec));
  WriteTextFile(dir / (name + ".con.xml"), ConnectionsXml(nodes, edges, w));
  WriteTextFile(dir / (name + ".netccfg"), ConfigXml(name));
  RunTool(
      {"netconvert", "--configuration-file", name + ".netccfg", "--output-file", name + ".net.xml"},
      dir, ".netgenerate/netconvert.log", interrupted);
  DropHeader(dir / (name + ".net.xml"), name);
  fs::remove_all(dir / ".netgenerate");
}

}  // namespace intman
