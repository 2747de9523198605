#include "demand/route_file.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <iterator>
#include <limits>
#include <map>
#include <memory>
#include <numeric>
#include <optional>
#include <set>
#include <span>
#include <sstream>
#include <tuple>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <pugixml.hpp>

#include "network/sumo_contract.hpp"
#include "util/data_paths.hpp"
#include "util/input_error.hpp"
#include "util/output_directory.hpp"

namespace intman {

std::string_view to_string(DemandForm form) {
  switch (form) {
    case DemandForm::kVehicles:
      return "vehicles";
    case DemandForm::kFlows:
      return "flows";
  }
  return "?";
}

DemandForm ParseDemandForm(std::string_view text) {
  for (auto form : {DemandForm::kVehicles, DemandForm::kFlows})
    if (text == to_string(form)) return form;
  throw InputError(fmt::format("unknown demand form '{}' (expected vehicles or flows)", text));
}

namespace {

// Shortest text that reads back to the same double: route files must carry a
// stream bitwise from one backend to another.
std::string Num(double v) { return fmt::format("{}", v); }

std::string XmlEscape(std::string_view s) {
  std::string out;
  for (char ch : s) {
    switch (ch) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&apos;";
        break;
      default:
        out += ch;
    }
  }
  return out;
}

// Text for inside an XML comment, which must not contain "--".
std::string CommentSafe(std::string s) {
  for (size_t p; (p = s.find("--")) != std::string::npos;) s.replace(p, 2, "- -");
  return s;
}

// A SUMO lane id is EDGE_INDEX.
struct SumoLaneRef {
  std::string edge;
  int index = -1;
};
SumoLaneRef SplitLaneId(const std::string& lane_id) {
  const size_t us = lane_id.rfind('_');
  SumoLaneRef ref{lane_id, -1};
  if (us == std::string::npos) return ref;
  int index = 0;
  const char* begin = lane_id.data() + us + 1;
  const char* end = lane_id.data() + lane_id.size();
  auto [ptr, ec] = std::from_chars(begin, end, index);
  if (ec != std::errc() || ptr != end || begin == end) return ref;
  return {lane_id.substr(0, us), index};
}

const SumoLanePath& PathOf(const SumoIntersection& net, int lane) {
  for (const auto& p : net.paths)
    if (p.id == lane) return p;
  throw InputError(
      fmt::format("lane {} is not in the network (junction '{}')", lane, net.junction_id));
}

// The vType attributes of a robot class. SUMO's Krauss model with minGap = 0
// and decel = |umin| inserts and follows by the rear-end condition (6); it
// adds a headway of tau * v to it, and (6) has none, but SUMO rejects tau = 0
// ("must be greater than 0"), so a vanishing 1 ms stands for zero: at 1.5 m/s
// it asks for 1.5 mm more. (SUMO warns that a tau below the step length may
// cause collisions: its own car following, which the sumo backend replaces
// by the plans, is not collision-free at this tau.) speedFactor 1 and speedDev 0 make vmax the
// speed bound itself rather than a random multiple of the lane's limit; sigma
// 0 stops Krauss dawdling.
std::string VTypeAttributes(double length_m, double width_m, double vmax_mps, double umax_mps2,
                            double umin_mps2) {
  const std::string decel = Num(-umin_mps2);
  return fmt::format(
      "carFollowModel=\"Krauss\" length=\"{}\" width=\"{}\" minGap=\"0\" accel=\"{}\" "
      "decel=\"{}\" emergencyDecel=\"{}\" apparentDecel=\"{}\" maxSpeed=\"{}\" speedFactor=\"1\" "
      "speedDev=\"0\" sigma=\"0\" tau=\"0.001\"",
      Num(length_m), Num(width_m), Num(umax_mps2), decel, decel, decel, Num(vmax_mps));
}

// No xsi:noNamespaceSchemaLocation: SUMO would validate against it and, with
// SUMO_HOME unset and no network, fail to load the schema and the file.
std::string RoutesHeader(const std::string& comment) {
  return fmt::format("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<!-- {} -->\n<routes>\n",
                     CommentSafe(comment));
}

std::string RouteElements(const SumoIntersection& net) {
  std::string out;
  for (const auto& p : net.paths)
    out += fmt::format("    <route id=\"lane{}\" edges=\"{} {}\"/>\n", p.id,
                       XmlEscape(SplitLaneId(p.incoming_lane).edge),
                       XmlEscape(SplitLaneId(p.outgoing_lane).edge));
  return out;
}

// --- reading ---------------------------------------------------------------

// A value from the file as messages show it: one line, at most 40 characters.
std::string Shown(std::string_view value) {
  std::string out;
  for (unsigned char ch : value.substr(0, 40))
    out += ch < 0x20 || ch == 0x7f ? fmt::format("\\x{:02x}", ch) : std::string(1, char(ch));
  if (value.size() > 40) out += "...";
  return out;
}

std::optional<double> ParseNumber(std::string_view s) {
  double v = 0.0;
  auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || ptr != s.data() + s.size() || s.empty() || !std::isfinite(v))
    return std::nullopt;
  return v;
}

std::optional<int> ParseInt(std::string_view s) {
  int v = 0;
  auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || ptr != s.data() + s.size() || s.empty()) return std::nullopt;
  return v;
}

struct VTypeRec {
  double vmax_mps = 0, length_m = 0, umax_mps2 = 0, umin_mps2 = 0;
  std::optional<double> priority;
};

// A route's edges: the approach edge of a managed junction, then one exit
// edge per junction crossed (checked by RouteFileReader::Route).
struct RouteRec {
  std::vector<std::string> edges;
};

// The lane path a vehicle or flow departs on and its legs.
struct Departure {
  const SumoLanePath* path = nullptr;  // the first leg's
  std::vector<RouteLeg> legs;
  double speed_limit_mps = 0.0;  // the lowest along the route's paths [m/s]
};

// The parts of a SUMO route file that intman reads, with the line of every
// element for messages. Shared by the vehicles and the flows reader.
class RouteFileReader {
 public:
  RouteFileReader(std::string path, std::span<const SumoIntersection> junctions)
      : path_(std::move(path)), junctions_(junctions) {
    for (const SumoIntersection& j : junctions_)
      for (const auto& p : j.paths) {
        const SumoLaneRef in = SplitLaneId(p.incoming_lane);
        approaches_[in.edge].junction = &j;
        approaches_[in.edge].lanes[in.index] = &p;
      }
    std::error_code ec;
    if (!std::filesystem::is_regular_file(path_, ec))
      ThrowInputError(path_, std::filesystem::exists(path_, ec) ? "route file is not a regular file"
                                                                : "route file does not exist");
    std::ifstream in(path_, std::ios::binary);
    std::ostringstream text;
    text << in.rdbuf();
    if (!in || in.bad()) ThrowInputError(path_, "cannot read route file");
    buffer_ = text.str();
    const pugi::xml_parse_result r =
        doc_.load_buffer(buffer_.data(), buffer_.size(), pugi::parse_default, pugi::encoding_utf8);
    if (!r) Fail(r.offset, fmt::format("XML syntax error: {}", r.description()));
    pugi::xml_node top;
    for (pugi::xml_node n : doc_.children()) {
      if (n.type() != pugi::node_element) continue;
      if (top) Fail(n, fmt::format("a second top-level element <{}>", n.name()));
      top = n;
    }
    if (!top) Fail(0, "no <routes> element");
    if (std::string_view(top.name()) != "routes")
      Fail(top, fmt::format("the top-level element is <{}>, expected <routes>", top.name()));
    root_ = top;
  }

  pugi::xml_node root() const { return root_; }
  const std::string& path() const { return path_; }

  [[noreturn]] void Fail(ptrdiff_t offset, std::string message) const {
    // One line, whatever the file holds: names that reach a message unquoted too.
    for (char& ch : message)
      if (static_cast<unsigned char>(ch) < 0x20) ch = ' ';
    if (offset < 0) ThrowInputError(path_, message);
    const auto end = buffer_.begin() + std::min<ptrdiff_t>(offset, std::ssize(buffer_));
    const auto line = 1 + std::count(buffer_.begin(), end, '\n');
    ThrowInputError(fmt::format("{}:{}", path_, line), message);
  }
  [[noreturn]] void Fail(pugi::xml_node node, std::string message) const {
    Fail(node.offset_debug(), std::move(message));
  }

  // "vehicle 'r17'": an element and its id, for messages.
  static std::string What(pugi::xml_node node) {
    const pugi::xml_attribute id = node.attribute("id");
    return id ? fmt::format("{} '{}'", node.name(), Shown(id.value())) : std::string(node.name());
  }

  // Rejects repeated attributes (XML forbids them; pugixml keeps the first)
  // and text among the elements, which SUMO would skip silently.
  void CheckWellFormed(pugi::xml_node node) const {
    std::set<std::string_view> seen;
    for (pugi::xml_attribute a : node.attributes())
      if (!seen.insert(a.name()).second)
        Fail(node, fmt::format("{}: attribute '{}' is given twice", What(node), a.name()));
    for (pugi::xml_node c : node.children()) {
      if (c.type() != pugi::node_pcdata && c.type() != pugi::node_cdata) continue;
      const std::string_view text = c.value();
      const size_t first = text.find_first_not_of(" \t\r\n");
      if (first == std::string_view::npos) continue;
      const size_t last = text.find_last_not_of(" \t\r\n");
      const ptrdiff_t at = c.offset_debug() >= 0 ? c.offset_debug() + static_cast<ptrdiff_t>(first)
                                                 : node.offset_debug();
      Fail(at, fmt::format("{}: unexpected text '{}' (only elements belong here)", What(node),
                           Shown(text.substr(first, last - first + 1))));
    }
  }

  std::string Required(pugi::xml_node node, const char* attr, std::string_view meaning) const {
    const pugi::xml_attribute a = node.attribute(attr);
    if (!a) Fail(node, fmt::format("{}: {}: missing ({})", What(node), attr, meaning));
    return a.value();
  }

  std::string Id(pugi::xml_node node) const {
    const std::string id = Required(node, "id", "every element needs an id");
    if (id.empty()) Fail(node, fmt::format("{}: id: must not be empty", node.name()));
    return id;
  }

  double PositiveNumber(pugi::xml_node node, const char* attr, std::string_view meaning) const {
    const std::string text = Required(node, attr, meaning);
    const auto v = ParseNumber(text);
    if (!v || !(*v > 0))
      Fail(node, fmt::format("{}: {}: must be a number > 0 ({}), got '{}'", What(node), attr,
                             meaning, Shown(text)));
    return *v;
  }

  // An optional attribute that must equal `required` if given.
  void MustBe(pugi::xml_node node, const char* attr, double required, std::string_view why) const {
    const pugi::xml_attribute a = node.attribute(attr);
    if (!a) return;
    const auto v = ParseNumber(a.value());
    if (!v || *v != required)
      Fail(node, fmt::format("{}: {}: must be {} ({}), got '{}'", What(node), attr, Num(required),
                             why, Shown(a.value())));
  }

  // The intman.priority param among `node`'s children, if any.
  std::optional<double> Priority(pugi::xml_node node) const {
    std::optional<double> priority;
    for (pugi::xml_node p : node.children("param")) {
      CheckWellFormed(p);
      if (std::string_view(p.attribute("key").value()) != kPriorityParam) continue;
      const std::string text = Required(p, "value", "the robot's priority r_i");
      const auto v = ParseNumber(text);
      if (!v || !(*v > 0) || *v > limits::kMaxPriority)
        Fail(p, fmt::format("{}: param {}: must be a number in (0, {}], got '{}'", What(node),
                            kPriorityParam, Num(limits::kMaxPriority), Shown(text)));
      priority = *v;
    }
    return priority;
  }

  // A positive number at most `max` (limits:: of scenario.hpp, the bounds
  // of the scenario's own keys).
  double BoundedNumber(pugi::xml_node node, const char* attr, std::string_view meaning, double max,
                       std::string_view unit) const {
    const double v = PositiveNumber(node, attr, meaning);
    if (v > max)
      Fail(node, fmt::format("{}: {}: must be at most {} {} ({}), got '{}'", What(node), attr,
                             Num(max), unit, meaning, Shown(node.attribute(attr).value())));
    return v;
  }

  // `width_m`: the width every robot is planned and posed with (the
  // scenario's robots.width_m); a vType that gives another is refused rather
  // than ignored. nullopt: not checked (a flows file, run by SUMO alone).
  VTypeRec VType(pugi::xml_node node, std::optional<double> width_m) const {
    CheckWellFormed(node);
    VTypeRec t;
    t.vmax_mps = BoundedNumber(node, "maxSpeed", "the robots' vmax", limits::kMaxSpeedMps, "m/s");
    t.length_m = BoundedNumber(node, "length", "the robot length", limits::kMaxRobotLengthM, "m");
    t.umax_mps2 = BoundedNumber(node, "accel", "the acceleration bound umax",
                                limits::kMaxAccelerationMps2, "m/s^2");
    t.umin_mps2 = -BoundedNumber(node, "decel", "the braking bound |umin|",
                                 limits::kMaxAccelerationMps2, "m/s^2");
    MustBe(node, "speedFactor", 1.0, "a robot's speed bound is maxSpeed itself");
    MustBe(node, "speedDev", 0.0, "a robot's speed bound is not random");
    if (width_m)
      MustBe(node, "width", *width_m,
             "the scenario's robots.width_m: every robot is planned and posed with it");
    t.priority = Priority(node);
    return t;
  }

  // Checks a route's edges: an approach of a managed junction, then at each
  // junction an exit that one of its lanes leads to, which is either the
  // last edge or the approach of the next junction. With one managed
  // junction a route is its approach and its exit, as before the network
  // types (and every message is unchanged): issue 32 opens longer ones.
  RouteRec Route(pugi::xml_node node, const std::string& what) const {
    CheckWellFormed(node);
    std::istringstream ss(Required(node, "edges", "the approach edge and the exit edge"));
    std::vector<std::string> edges;
    for (std::string e; ss >> e;) edges.push_back(e);
    if (edges.empty()) Fail(node, fmt::format("{}: edges: empty", what));
    if (!approaches_.count(edges.front())) NotAnApproach(node, what, edges.front());
    if (junctions_.size() == 1 && edges.size() != 2) NoPathThrough(node, what, edges);
    for (size_t k = 0; k + 1 < edges.size() || k == 0; ++k) {
      if (k + 1 == edges.size() || !ExitsOf(edges[k]).count(edges[k + 1]))
        k == 0 ? NoPathThrough(node, what, edges) : NotConnected(node, what, edges, k);
      if (k + 2 < edges.size() && !approaches_.count(edges[k + 1]))
        NotConnected(node, what, edges, k + 1);
    }
    return {edges};
  }

  // The exit edges that the lanes of approach `edge` lead to.
  std::set<std::string> ExitsOf(const std::string& edge) const {
    std::set<std::string> exits;
    for (const auto& [index, p] : approaches_.at(edge).lanes)
      exits.insert(SplitLaneId(p->outgoing_lane).edge);
    return exits;
  }

  [[noreturn]] void NotAnApproach(pugi::xml_node node, const std::string& what,
                                  const std::string& edge) const {
    std::vector<std::string> names;
    for (const auto& [name, approach] : approaches_) names.push_back(name);
    const std::string of = junctions_.size() == 1
                               ? fmt::format("junction '{}'", junctions_.front().junction_id)
                               : std::string("a managed junction");
    Fail(node, fmt::format("{}: edges: '{}' is not an approach of {} of the network "
                           "(approaches: {})",
                           what, Shown(edge), of, fmt::join(names, ", ")));
  }

  // The route's first edge, an approach, has no path to what follows it.
  [[noreturn]] void NoPathThrough(pugi::xml_node node, const std::string& what,
                                  const std::vector<std::string>& edges) const {
    const std::string& first = edges.front();
    Fail(node, fmt::format("{}: edges: expected '{} EXIT' with EXIT one of {} (a path through "
                           "junction '{}'), got '{}'",
                           what, Shown(first), fmt::join(ExitsOf(first), ", "),
                           approaches_.at(first).junction->junction_id,
                           Shown(fmt::format("{}", fmt::join(edges, " ")))));
  }

  // The first break of a route of several junctions: no connection from edge
  // `k` to edge k + 1.
  [[noreturn]] void NotConnected(pugi::xml_node node, const std::string& what,
                                 const std::vector<std::string>& edges, size_t k) const {
    const auto it = approaches_.find(edges[k]);
    const std::string why =
        it == approaches_.end()
            ? std::string("no managed junction follows it")
            : fmt::format("through junction '{}' its lanes lead to {}",
                          it->second.junction->junction_id, fmt::join(ExitsOf(edges[k]), ", "));
    Fail(node, fmt::format("{}: edges: not connected after edge {} '{}': the route goes on to "
                           "'{}', but {} (route '{}')",
                           what, k + 1, Shown(edges[k]), Shown(edges[k + 1]), why,
                           Shown(fmt::format("{}", fmt::join(edges, " ")))));
  }

  // The route of a vehicle or flow: its route attribute or a nested <route>.
  RouteRec RouteOf(pugi::xml_node node, const std::map<std::string, RouteRec>& routes) const {
    const pugi::xml_attribute ref = node.attribute("route");
    const pugi::xml_node nested = node.child("route");
    if (ref && nested)
      Fail(node, fmt::format("{}: has both a route attribute and a nested <route>", What(node)));
    if (nested) return Route(nested, What(node) + ": route");
    if (!ref)
      Fail(node, fmt::format("{}: route: missing (a route id or a nested <route edges=...>)",
                             What(node)));
    auto it = routes.find(ref.value());
    if (it == routes.end())
      Fail(node, fmt::format("{}: route: unknown route '{}' (routes must be defined before use)",
                             What(node), Shown(ref.value())));
    return it->second;
  }

  // The lane path a vehicle or flow departs on, and the lanes its route
  // takes through every junction from there: each leg's exit lane is the
  // next leg's approach lane.
  Departure Lane(pugi::xml_node node, const RouteRec& route) const {
    const std::vector<std::string>& edges = route.edges;
    const Approach& first = approaches_.at(edges.front());
    const std::string text = Required(node, "departLane", "the index of the approach lane");
    const auto index = ParseInt(text);
    std::vector<int> indices;
    for (const auto& [i, p] : first.lanes) indices.push_back(i);
    if (!index || !first.lanes.count(*index))
      Fail(node, fmt::format("{}: departLane: edge '{}' has no lane '{}' that crosses the junction "
                             "(its lanes: {})",
                             What(node), edges.front(), Shown(text), fmt::join(indices, ", ")));
    Departure d;
    d.path = first.lanes.at(*index);
    const SumoLanePath* path = d.path;
    for (size_t k = 0; k + 1 < edges.size(); ++k) {
      if (k > 0) path = approaches_.at(edges[k]).lanes.at(SplitLaneId(path->outgoing_lane).index);
      const std::string exit = SplitLaneId(path->outgoing_lane).edge;
      if (exit != edges[k + 1]) WrongLane(node, *d.path, *path, edges, k);
      d.legs.push_back({approaches_.at(edges[k]).junction->junction_id, path->id});
      d.speed_limit_mps =
          k == 0 ? path->speed_limit_mps : std::min(d.speed_limit_mps, path->speed_limit_mps);
    }
    return d;
  }

  // The departure lane `first` reaches edge k on lane path `path`, which does
  // not lead to edge k + 1.
  [[noreturn]] void WrongLane(pugi::xml_node node, const SumoLanePath& first,
                              const SumoLanePath& path, const std::vector<std::string>& edges,
                              size_t k) const {
    const std::string exit = SplitLaneId(path.outgoing_lane).edge;
    if (k == 0)
      Fail(node, fmt::format("{}: departLane: lane {} ({}) leads to edge '{}', but the route "
                             "{} '{}'",
                             What(node), first.id, first.incoming_lane, exit,
                             edges.size() == 2 ? "ends on" : "continues on", edges[1]));
    Fail(node, fmt::format("{}: departLane: lane {} ({}) reaches junction '{}' on lane '{}', "
                           "which leads to edge '{}', but the route continues on '{}'",
                           What(node), first.id, first.incoming_lane,
                           approaches_.at(edges[k]).junction->junction_id, path.incoming_lane, exit,
                           edges[k + 1]));
  }

  // departPos must put the robot's front at the start of the approach.
  void DepartPosZero(pugi::xml_node node) const {
    const pugi::xml_attribute a = node.attribute("departPos");
    if (!a) return;
    const auto v = ParseNumber(a.value());
    if (!v || *v != 0.0)
      Fail(node, fmt::format("{}: departPos: must be 0 (robots enter with their front at the "
                             "start of the approach), got '{}'",
                             What(node), Shown(a.value())));
  }

  // Checks the children of a vehicle or flow: params and a nested route only.
  void OnlyParamsAndRoute(pugi::xml_node node) const {
    for (pugi::xml_node c : node.children()) {
      if (c.type() != pugi::node_element) continue;
      const std::string_view name = c.name();
      if (name != "param" && name != "route")
        Fail(c,
             fmt::format("{}: <{}> is not supported (only <param> and <route>)", What(node), name));
    }
    if (std::distance(node.children("route").begin(), node.children("route").end()) > 1)
      Fail(node, fmt::format("{}: more than one nested <route>", What(node)));
  }

 private:
  // The managed junction an approach edge leads into and its lanes' paths.
  struct Approach {
    const SumoIntersection* junction = nullptr;
    std::map<int, const SumoLanePath*> lanes;  // SUMO lane index -> path
  };
  std::string path_;
  std::span<const SumoIntersection> junctions_;
  std::map<std::string, Approach> approaches_;  // by edge id
  std::string buffer_;
  pugi::xml_document doc_;
  pugi::xml_node root_;
};

// "r17" or "17" -> 17.
std::optional<int> RobotIdOf(std::string_view vehicle_id) {
  if (!vehicle_id.empty() && vehicle_id.front() == 'r') vehicle_id.remove_prefix(1);
  const auto n = ParseInt(vehicle_id);
  if (!n || *n <= 0) return std::nullopt;
  return n;
}

void SortLikeGenerateStream(std::vector<TentativeRobot>& robots) {
  std::stable_sort(robots.begin(), robots.end(),
                   [](const TentativeRobot& a, const TentativeRobot& b) {
                     if (a.t_tentative != b.t_tentative) return a.t_tentative < b.t_tentative;
                     return a.params.lane < b.params.lane;
                   });
}

}  // namespace

// --- explicit vehicles -------------------------------------------------------

namespace {

// A robot's first lane path. With one junction it is its lane's, as before
// the network types, whatever its route says.
const SumoLanePath& FirstPath(const Network& network, const TentativeRobot& r) {
  if (network.junctions.size() == 1) return PathOf(network.junctions.front(), r.params.lane);
  if (r.route.empty()) throw InputError(fmt::format("robot {} has no route", r.params.id));
  try {
    return network.PathOf(r.route.front());
  } catch (const std::out_of_range& e) {
    throw InputError(fmt::format("robot {}: {}", r.params.id, e.what()));
  }
}

// A <vehicle>: by reference to its lane's route where the network has one
// junction and the robot crosses it once, else with its edges nested.
std::string VehicleElement(const Network& network, const TentativeRobot& r,
                           const std::string& type) {
  const SumoLanePath& path = FirstPath(network, r);
  const int depart_lane = SplitLaneId(path.incoming_lane).index;
  const std::string param = fmt::format("        <param key=\"{}\" value=\"{}\"/>\n",
                                        kPriorityParam, Num(r.params.priority));
  if (network.junctions.size() == 1 && r.route.size() <= 1)
    return fmt::format(
        "    <vehicle id=\"r{}\" type=\"{}\" route=\"lane{}\" depart=\"{}\" departLane=\"{}\" "
        "departPos=\"0\" departSpeed=\"{}\">\n{}    </vehicle>\n",
        r.params.id, type, r.params.lane, Num(r.t_tentative), depart_lane, Num(r.v_initial), param);
  std::vector<std::string> edges;
  try {
    edges = RouteEdges(network, r.route);
  } catch (const std::exception& e) {
    throw InputError(fmt::format("robot {}: route: {}", r.params.id, e.what()));
  }
  for (std::string& e : edges) e = XmlEscape(e);
  return fmt::format(
      "    <vehicle id=\"r{}\" type=\"{}\" depart=\"{}\" departLane=\"{}\" departPos=\"0\" "
      "departSpeed=\"{}\">\n        <route edges=\"{}\"/>\n{}    </vehicle>\n",
      r.params.id, type, Num(r.t_tentative), depart_lane, Num(r.v_initial), fmt::join(edges, " "),
      param);
}

}  // namespace

std::string VehicleRouteFileText(const ScenarioConfig& config, const SumoIntersection& net,
                                 const std::vector<TentativeRobot>& robots) {
  return VehicleRouteFileText(config, NetworkOf(net), robots);
}

std::string VehicleRouteFileText(const ScenarioConfig& config, const Network& network,
                                 const std::vector<TentativeRobot>& robots) {
  std::vector<TentativeRobot> sorted = robots;
  SortLikeGenerateStream(sorted);

  // One vType per robot class; ids name the speed bound, which is what
  // distinguishes the classes of the paper's scenarios.
  using Class = std::tuple<double, double, double, double, double>;  // L, width, vmax, umax, umin
  std::map<Class, std::string> type_of;
  std::vector<std::pair<std::string, Class>> types;  // in order of first use
  std::set<std::string> used_ids;
  std::vector<const std::string*> robot_type;
  for (const auto& r : sorted) {
    FirstPath(network, r);  // the robot's lane must be in the network
    const Class c{r.params.length_m, config.robots.width_m, r.params.vmax_mps, r.params.umax_mps2,
                  r.params.umin_mps2};
    auto it = type_of.find(c);
    if (it == type_of.end()) {
      std::string id = "robot_vmax" + Num(r.params.vmax_mps);
      for (int k = 2; used_ids.count(id); ++k)
        id = fmt::format("robot_vmax{}_{}", Num(r.params.vmax_mps), k);
      used_ids.insert(id);
      it = type_of.emplace(c, id).first;
      types.emplace_back(id, c);
    }
    robot_type.push_back(&it->second);
  }

  std::string out = RoutesHeader(fmt::format(
      "intman scenario '{}', seed {}: {} robots as explicit vehicles. depart is the tentative "
      "arrival time, written so that it reads back exactly; SUMO itself rounds it to its time "
      "resolution (1 ms), the kinematic backend keeps it as written.",
      config.name, config.seed, sorted.size()));
  for (const auto& [id, c] : types) {
    const auto& [length, width, vmax, umax, umin] = c;
    out += fmt::format("    <vType id=\"{}\" {}/>\n", id,
                       VTypeAttributes(length, width, vmax, umax, umin));
  }
  // Lane path ids are per junction: one route per lane where there is one.
  if (network.junctions.size() == 1) out += RouteElements(network.junctions.front());
  for (size_t i = 0; i < sorted.size(); ++i)
    out += VehicleElement(network, sorted[i], *robot_type[i]);
  out += "</routes>\n";
  return out;
}

namespace {

std::vector<TentativeRobot> ReadVehicles(const std::string& path,
                                         std::span<const SumoIntersection> junctions,
                                         const ScenarioConfig& config) {
  const RouteFileReader rd(path, junctions);
  rd.CheckWellFormed(rd.root());
  std::map<std::string, VTypeRec> vtypes;
  std::map<std::string, RouteRec> routes;
  std::set<std::string> vehicle_ids;
  std::set<int> robot_ids;
  std::vector<TentativeRobot> robots;
  // A flows file is told apart first, whatever else it holds.
  if (const pugi::xml_node flow = rd.root().child("flow"))
    rd.Fail(flow, fmt::format("{}: SUMO-native flows are run by SUMO's own tools (sumo -c "
                              "scenario.sumocfg); intman run needs explicit vehicles (intman "
                              "scenario generate --form vehicles)",
                              RouteFileReader::What(flow)));
  for (pugi::xml_node node : rd.root().children()) {
    if (node.type() != pugi::node_element) continue;
    const std::string_view kind = node.name();
    if (kind == "vType") {
      const std::string id = rd.Id(node);
      if (vtypes.count(id)) rd.Fail(node, RouteFileReader::What(node) + ": id defined twice");
      vtypes[id] = rd.VType(node, config.robots.width_m);
    } else if (kind == "route") {
      const std::string id = rd.Id(node);
      if (routes.count(id)) rd.Fail(node, RouteFileReader::What(node) + ": id defined twice");
      routes[id] = rd.Route(node, RouteFileReader::What(node));
    } else if (kind == "vehicle") {
      rd.CheckWellFormed(node);
      rd.OnlyParamsAndRoute(node);
      const std::string id = rd.Id(node);
      const std::string what = RouteFileReader::What(node);
      if (!vehicle_ids.insert(id).second) rd.Fail(node, what + ": id defined twice");
      const auto robot_id = RobotIdOf(id);
      if (!robot_id)
        rd.Fail(node, what + ": id: must be rN or N with N a positive integer (the robot id)");
      if (!robot_ids.insert(*robot_id).second)
        rd.Fail(node, fmt::format("{}: robot id {} is used by another vehicle", what, *robot_id));

      const std::string type = rd.Required(node, "type", "the id of a vType of this file");
      auto vt = vtypes.find(type);
      if (vt == vtypes.end())
        rd.Fail(node, fmt::format("{}: type: unknown vType '{}' (vTypes must be defined before "
                                  "use)",
                                  what, Shown(type)));
      const RouteRec route = rd.RouteOf(node, routes);
      const Departure departure = rd.Lane(node, route);
      const SumoLanePath& lane = *departure.path;

      const std::string depart = rd.Required(node, "depart", "the tentative arrival time [s]");
      const auto t = ParseNumber(depart);
      if (!t || !(*t >= 0) || !(*t < config.timing.duration_s))
        rd.Fail(node, fmt::format("{}: depart: must be a number in [0, timing.duration_s = {}) "
                                  "[s], got '{}'",
                                  what, Num(config.timing.duration_s), Shown(depart)));
      rd.DepartPosZero(node);
      // The robot's speed bound: its vType's, capped by the lowest speed
      // limit along its path (the network's limits are part of the geometry).
      const double vmax = std::min(vt->second.vmax_mps, departure.speed_limit_mps);
      // SUMO's default departSpeed is 0, and so is ours.
      double v = 0.0;
      if (const pugi::xml_attribute a = node.attribute("departSpeed")) {
        const auto parsed = ParseNumber(a.value());
        if (!parsed || !(*parsed >= 0) || !(*parsed <= vmax))
          rd.Fail(node, fmt::format(
                            "{}: departSpeed: must be a number in [0, vmax = {}{}], got "
                            "'{}'",
                            what, Num(vmax),
                            vmax < vt->second.vmax_mps
                                ? departure.legs.size() == 1
                                      ? fmt::format(", the speed limit of lane {}'s path", lane.id)
                                      : std::string(", the lowest speed limit along its route")
                                : std::string(),
                            Shown(a.value())));
        v = *parsed;
      }
      TentativeRobot r{};
      r.params.id = *robot_id;
      r.params.lane = lane.id;
      r.params.length_m = vt->second.length_m;
      r.params.vmax_mps = vmax;
      r.params.umin_mps2 = vt->second.umin_mps2;
      r.params.umax_mps2 = vt->second.umax_mps2;
      r.params.priority = rd.Priority(node).value_or(vt->second.priority.value_or(1.0));
      r.t_tentative = *t;
      r.v_initial = v;
      r.route = departure.legs;
      robots.push_back(std::move(r));
    } else {
      rd.Fail(node, fmt::format("<{}> is not supported in an explicit-vehicles route file "
                                "(expected vType, route or vehicle)",
                                kind));
    }
  }
  SortLikeGenerateStream(robots);
  return robots;
}

}  // namespace

std::vector<TentativeRobot> ReadVehicleRouteFile(const std::string& path,
                                                 const SumoIntersection& net,
                                                 const ScenarioConfig& config) {
  return ReadVehicles(path, std::span(&net, 1), config);
}

std::vector<TentativeRobot> ReadVehicleRouteFile(const std::string& path, const Network& network,
                                                 const ScenarioConfig& config) {
  return ReadVehicles(path, network.junctions, config);
}

// --- SUMO-native flows -----------------------------------------------------

std::string FlowRouteFileText(const ScenarioConfig& config, const SumoIntersection& net,
                              uint64_t seed) {
  config.Validate();
  CheckScenarioLanes(config, net.geometry);
  const RobotConfig& rc = config.robots;
  // Priorities with their probabilities, equal priorities merged, impossible ones left out.
  std::map<double, double> priorities;
  if (config.parameter_mode == ParameterMode::kHeterogeneous) {
    for (size_t i = 0; i < rc.priorities.size(); ++i)
      if (rc.priority_probabilities[i] > 0)
        priorities[rc.priorities[i]] += rc.priority_probabilities[i];
  } else {
    priorities[1.0] = 1.0;
  }

  std::string out = RoutesHeader(fmt::format(
      "intman scenario '{}', seed {}: SUMO-native Poisson flows (period=\"exp(rate)\"), one per "
      "lane and piece of the rate schedule; SUMO draws the arrivals, the initial speeds "
      "(uniform on [0, vmax]) and the priorities (the lane's vTypeDistribution). Runs with "
      "SUMO's own tools (sumo -c scenario.sumocfg); intman run needs the vehicles form.",
      config.name, seed));
  for (const auto& p : net.paths) {
    out += fmt::format("    <vTypeDistribution id=\"robots_lane{}\">\n", p.id);
    for (const auto& [priority, probability] : priorities)
      out += fmt::format(
          "        <vType id=\"robots_lane{}_prio{}\" probability=\"{}\" {}>\n"
          "            <param key=\"{}\" value=\"{}\"/>\n        </vType>\n",
          p.id, Num(priority), Num(probability),
          VTypeAttributes(rc.length_m, rc.width_m, EffectiveVmax(config, net.geometry.lane(p.id)),
                          rc.umax_mps2, rc.umin_mps2),
          kPriorityParam, Num(priority));
    out += "    </vTypeDistribution>\n";
  }
  out += RouteElements(net);

  struct Flow {
    RateSegment seg;
    int lane;
    size_t piece;
  };
  std::vector<Flow> flows;
  for (const auto& p : net.paths) {
    const auto schedule = LaneRateSchedule(config.traffic, p.id, config.timing.duration_s, seed);
    for (size_t k = 0; k < schedule.size(); ++k)
      if (schedule[k].rate > 0) flows.push_back({schedule[k], p.id, k});
  }
  // SUMO loads route files in order of departure: sort by begin, then lane.
  std::stable_sort(flows.begin(), flows.end(), [](const Flow& a, const Flow& b) {
    return std::tie(a.seg.t0, a.lane) < std::tie(b.seg.t0, b.lane);
  });
  for (const Flow& f : flows) {
    const SumoLanePath& path = PathOf(net, f.lane);
    out += fmt::format(
        "    <flow id=\"lane{}_{}\" route=\"lane{}\" type=\"robots_lane{}\" begin=\"{}\" "
        "end=\"{}\" period=\"exp({})\" departLane=\"{}\" departPos=\"0\" "
        "departSpeed=\"random\"/>\n",
        f.lane, f.piece, f.lane, f.lane, Num(f.seg.t0), Num(f.seg.t1), Num(f.seg.rate),
        SplitLaneId(path.incoming_lane).index);
  }
  out += "</routes>\n";
  return out;
}

std::vector<FlowSpec> ReadFlowRouteFile(const std::string& path, const SumoIntersection& net) {
  const RouteFileReader rd(path, std::span(&net, 1));
  rd.CheckWellFormed(rd.root());
  std::map<std::string, double> type_vmax;  // vType or distribution id -> (smallest) vmax
  std::map<std::string, RouteRec> routes;
  std::set<std::string> flow_ids;
  std::vector<FlowSpec> flows;
  auto add_type = [&](pugi::xml_node node, double vmax) {
    const std::string id = rd.Id(node);
    if (!type_vmax.emplace(id, vmax).second)
      rd.Fail(node, fmt::format("{}: id defined twice", RouteFileReader::What(node)));
  };
  for (pugi::xml_node node : rd.root().children()) {
    if (node.type() != pugi::node_element) continue;
    const std::string_view kind = node.name();
    const std::string what = RouteFileReader::What(node);
    if (kind == "vType") {
      add_type(node, rd.VType(node, std::nullopt).vmax_mps);
    } else if (kind == "vTypeDistribution") {
      rd.CheckWellFormed(node);
      double vmax = std::numeric_limits<double>::infinity();
      int members = 0;
      for (pugi::xml_node c : node.children()) {
        if (c.type() != pugi::node_element) continue;
        if (std::string_view(c.name()) != "vType")
          rd.Fail(c,
                  fmt::format("{}: <{}> is not supported (only nested <vType>)", what, c.name()));
        const std::string p = rd.Required(c, "probability", "the vType's share");
        const auto prob = ParseNumber(p);
        if (!prob || !(*prob >= 0))
          rd.Fail(c, fmt::format("{}: probability: must be a number >= 0, got '{}'",
                                 RouteFileReader::What(c), Shown(p)));
        const double v = rd.VType(c, std::nullopt).vmax_mps;
        add_type(c, v);
        vmax = std::min(vmax, v);
        ++members;
      }
      if (members == 0) rd.Fail(node, what + ": no <vType> in it");
      add_type(node, vmax);
    } else if (kind == "route") {
      const std::string id = rd.Id(node);
      if (routes.count(id)) rd.Fail(node, what + ": id defined twice");
      routes[id] = rd.Route(node, what);
    } else if (kind == "flow") {
      rd.CheckWellFormed(node);
      rd.OnlyParamsAndRoute(node);
      FlowSpec f;
      f.id = rd.Id(node);
      if (!flow_ids.insert(f.id).second) rd.Fail(node, what + ": id defined twice");
      f.type = rd.Required(node, "type", "a vType or vTypeDistribution of this file");
      auto vt = type_vmax.find(f.type);
      if (vt == type_vmax.end())
        rd.Fail(node, fmt::format("{}: type: unknown vType or vTypeDistribution '{}' (define it "
                                  "before use)",
                                  what, Shown(f.type)));
      f.lane = rd.Lane(node, rd.RouteOf(node, routes)).path->id;
      const std::string begin = rd.Required(node, "begin", "the first possible departure [s]");
      const std::string end = rd.Required(node, "end", "the end of the flow [s]");
      const auto b = ParseNumber(begin);
      if (!b || !(*b >= 0))
        rd.Fail(node,
                fmt::format("{}: begin: must be a number >= 0 [s], got '{}'", what, Shown(begin)));
      const auto e = ParseNumber(end);
      if (!e || !(*e > *b))
        rd.Fail(node, fmt::format("{}: end: must be a number > begin = {} [s], got '{}'", what,
                                  Num(*b), Shown(end)));
      f.begin_s = *b;
      f.end_s = *e;
      for (const char* other : {"number", "vehsPerHour", "probability"})
        if (node.attribute(other))
          rd.Fail(node, fmt::format("{}: {}: not supported; give a Poisson rate as "
                                    "period=\"exp(RATE)\"",
                                    what, other));
      const std::string period = rd.Required(node, "period", "period=\"exp(RATE)\", Poisson");
      std::optional<double> rate;
      if (period.size() > 5 && period.starts_with("exp(") && period.back() == ')')
        rate = ParseNumber(std::string_view(period).substr(4, period.size() - 5));
      if (!rate || !(*rate > 0))
        rd.Fail(node, fmt::format("{}: period: must be exp(RATE) with RATE > 0 [robots/s] "
                                  "(Poisson arrivals), got '{}'",
                                  what, Shown(period)));
      f.rate = *rate;
      rd.DepartPosZero(node);
      if (const pugi::xml_attribute a = node.attribute("departSpeed");
          a && std::string_view(a.value()) != "random") {
        const auto v = ParseNumber(a.value());
        if (!v || !(*v >= 0) || !(*v <= vt->second))
          rd.Fail(node, fmt::format("{}: departSpeed: must be 'random' or a number in [0, vmax "
                                    "= {}], got '{}'",
                                    what, Num(vt->second), Shown(a.value())));
      }
      flows.push_back(f);
    } else {
      rd.Fail(node, fmt::format("<{}> is not supported in a flows route file (expected vType, "
                                "vTypeDistribution, route or flow)",
                                kind));
    }
  }
  return flows;
}

void ValidateFlowRouteFile(const std::string& path, const SumoIntersection& net) {
  (void)ReadFlowRouteFile(path, net);
}

// --- streams and scenario directories --------------------------------------

std::vector<TentativeRobot> LoadStream(const ScenarioConfig& config, const SumoIntersection& net) {
  if (!config.routes.empty()) return ReadVehicleRouteFile(config.routes, net, config);
  return GenerateStream(config, net.geometry, config.seed, net.junction_id);
}

std::vector<TentativeRobot> LoadStream(const ScenarioConfig& config, const Network& network) {
  if (!config.routes.empty()) return ReadVehicleRouteFile(config.routes, network, config);
  if (network.junctions.size() != 1)
    ThrowInputError(config.source_path.empty() ? "scenario" : config.source_path,
                    fmt::format("robots generated from [traffic] need a network of one junction "
                                "({} has {}); give routes",
                                network.net_file, network.junctions.size()));
  return LoadStream(config, network.junctions.front());
}

std::string SumoConfigText(const ScenarioConfig& config, const std::string& net_file,
                           const std::string& route_files) {
  std::string text = fmt::format(
      "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
      "<!-- intman scenario '{}': run with 'sumo -c {}' (paths are relative to this file) -->\n"
      "<configuration>\n"
      "    <input>\n"
      "        <net-file value=\"{}\"/>\n"
      "        <route-files value=\"{}\"/>\n"
      "    </input>\n",
      CommentSafe(config.name), kScenarioSumocfg, XmlEscape(net_file), XmlEscape(route_files));
  // The options every run of intman gives SUMO (network/sumo_contract.hpp), by
  // section, in the order of their first option.
  const std::vector<SumoOption> options = SumoRunOptions(config.timing.sim_step_s, config.seed);
  std::vector<std::string> sections;
  for (const SumoOption& o : options)
    if (std::find(sections.begin(), sections.end(), o.section) == sections.end())
      sections.push_back(o.section);
  for (const std::string& section : sections) {
    text += fmt::format("    <{}>\n", section);
    if (section == "time")
      text += fmt::format(
          "        <begin value=\"0\"/>\n"
          "        <!-- the arrival window and the drain limit -->\n"
          "        <end value=\"{}\"/>\n",
          Num(config.timing.duration_s + config.timing.drain_limit_s));
    for (const SumoOption& o : options) {
      if (o.section != section) continue;
      if (!o.why.empty()) text += fmt::format("        <!-- {} -->\n", CommentSafe(o.why));
      text += fmt::format("        <{} value=\"{}\"/>\n", o.name, XmlEscape(o.value));
    }
    text += fmt::format("    </{}>\n", section);
  }
  text += "</configuration>\n";
  return text;
}

namespace {

void WriteTextFile(const std::filesystem::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
  out.close();
  if (!out) ThrowInputError(path.string(), "cannot write");
}

// "warehouse.net.xml" for ".../warehouse.net.xml"; "NAME.net.xml" for other names.
std::string NetworkCopyName(const std::filesystem::path& net_path) {
  std::string name = net_path.filename().string();
  for (std::string_view suffix : {".net.xml", ".xml"}) {
    if (name.size() > suffix.size() && name.ends_with(suffix)) {
      name.resize(name.size() - suffix.size());
      break;
    }
  }
  return name + ".net.xml";
}

}  // namespace

namespace {
void WriteScenarioFiles(const std::filesystem::path& dir, const ScenarioConfig& config,
                        const std::string& net_path, const std::string& routes_text,
                        DemandForm form, ScenarioDirectoryInfo& info);
}  // namespace

ScenarioDirectoryInfo WriteScenarioDirectory(const std::filesystem::path& dir,
                                             const ScenarioConfig& config, DemandForm form) {
  config.Validate();
  const std::string net_path = ResolveNetworkPath(config.network);
  const Network network = LoadNetwork(net_path);
  const SumoIntersection& net = network.junctions.front();
  CheckScenarioLanes(config, net.geometry);
  if (form == DemandForm::kFlows && !config.routes.empty())
    ThrowInputError(config.source_path.empty() ? "scenario" : config.source_path,
                    fmt::format("routes: the robots come from '{}', but the flows form generates "
                                "SUMO flows from [traffic]; use --form vehicles or a scenario "
                                "without routes",
                                config.routes));

  ScenarioDirectoryInfo info;
  info.net_file = NetworkCopyName(net_path);
  std::string routes_text;
  if (form == DemandForm::kVehicles) {
    const std::vector<TentativeRobot> robots = LoadStream(config, network);
    info.robots = robots.size();
    info.expected_robots = config.routes.empty() ? ExpectedRobots(config, net.geometry, config.seed)
                                                 : static_cast<double>(robots.size());
    routes_text = VehicleRouteFileText(config, network, robots);
  } else {
    info.expected_robots = ExpectedRobots(config, net.geometry, config.seed);
    routes_text = FlowRouteFileText(config, net, config.seed);
  }

  WriteScenarioFiles(dir, config, net_path, routes_text, form, info);
  return info;
}

ScenarioDirectoryInfo WriteNetworkScenarioDirectory(const std::filesystem::path& dir,
                                                    const ScenarioConfig& config,
                                                    const Network& network,
                                                    const std::vector<TentativeRobot>& robots,
                                                    double expected_robots) {
  config.Validate();
  const std::string net_path = ResolveNetworkPath(config.network);
  ScenarioDirectoryInfo info;
  info.net_file = NetworkCopyName(net_path);
  info.robots = robots.size();
  info.expected_robots =
      config.routes.empty() ? expected_robots : static_cast<double>(robots.size());
  WriteScenarioFiles(dir, config, net_path, VehicleRouteFileText(config, network, robots),
                     DemandForm::kVehicles, info);
  return info;
}

namespace {

// The directory's files: the network's copy, the routes, the SUMO
// configuration and the effective scenario, atomically.
void WriteScenarioFiles(const std::filesystem::path& dir, const ScenarioConfig& config,
                        const std::string& net_path, const std::string& routes_text,
                        DemandForm form, ScenarioDirectoryInfo& info) {
  ScenarioConfig effective = config;
  effective.network = info.net_file;
  effective.routes = std::string(kRobotsRouteFile);
  OutputDirectory out(dir.string(), OutputKind::kScenario);
  std::error_code ec;
  std::filesystem::copy_file(net_path, out.File(info.net_file), ec);
  if (ec) ThrowInputError(net_path, "cannot copy the network: " + ec.message());
  WriteTextFile(out.File(std::string(kRobotsRouteFile)), routes_text);
  WriteTextFile(out.File(std::string(kScenarioSumocfg)),
                SumoConfigText(effective, info.net_file, std::string(kRobotsRouteFile)));
  WriteTextFile(out.File(std::string(kScenarioToml)),
                fmt::format("# Written by intman scenario generate ({} form): the scenario of this "
                            "directory, with network and routes pointing at its own copies.\n{}",
                            to_string(form), ScenarioToToml(effective)));
  out.Commit();
  info.dir = out.target();
}

}  // namespace
}  // namespace intman
