#include "network/sumo_network.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <map>
#include <numbers>
#include <pugixml.hpp>
#include <set>
#include <stdexcept>
#include <utility>

#include "util/input_error.hpp"

namespace intman {
namespace {

// SUMO leaves `width` out of the .net.xml when a lane has the default width.
constexpr double kSumoDefaultLaneWidthM = 3.2;

struct EdgeRec {
  std::string from, to;  // junction ids; empty for internal edges
  bool internal = false;
  bool normal = false;               // neither internal nor pedestrian/connector
  std::map<int, std::string> lanes;  // SUMO lane index -> lane id
};

struct LaneRec {
  std::string edge;
  int index = 0;
  pugi::xml_node node;
};

struct ConnRec {
  std::string from, to, via, dir;
  int from_lane = 0, to_lane = 0;
  std::string Describe() const {
    return fmt::format("connection {}_{} -> {}_{}", from, from_lane, to, to_lane);
  }
};

// Reads the network's elements into indexes; every accessor throws InputError
// naming the file and the element for a missing or malformed attribute.
class NetReader {
 public:
  explicit NetReader(std::string file) : file_(std::move(file)) {}

  [[noreturn]] void Fail(const std::string& message) const { ThrowInputError(file_, message); }

  std::string Required(pugi::xml_node node, const char* attr, const std::string& what) const {
    const pugi::xml_attribute a = node.attribute(attr);
    if (!a) Fail(fmt::format("{}: missing attribute '{}'", what, attr));
    return a.value();
  }

  double Number(const std::string& text, const std::string& what) const {
    double value = 0.0;
    const char* end = text.data() + text.size();
    const auto [ptr, ec] = std::from_chars(text.data(), end, value);
    if (ec != std::errc() || ptr != end || !std::isfinite(value))
      Fail(fmt::format("{}: '{}' is not a number", what, text));
    return value;
  }

  int Integer(const std::string& text, const std::string& what) const {
    int value = 0;
    const char* end = text.data() + text.size();
    const auto [ptr, ec] = std::from_chars(text.data(), end, value);
    if (ec != std::errc() || ptr != end)
      Fail(fmt::format("{}: '{}' is not an integer", what, text));
    return value;
  }

  double NumberAttr(pugi::xml_node node, const char* attr, const std::string& what) const {
    return Number(Required(node, attr, what), fmt::format("{}, attribute '{}'", what, attr));
  }

  // SUMO shapes: "x,y[,z] x,y[,z] ..."; z is ignored (the intersection is planar).
  Polyline Shape(const std::string& text, const std::string& what) const {
    Polyline points;
    size_t pos = 0;
    while (pos < text.size()) {
      if (text[pos] == ' ') {
        ++pos;
        continue;
      }
      const size_t stop = std::min(text.find(' ', pos), text.size());
      const std::string token = text.substr(pos, stop - pos);
      const size_t c1 = token.find(',');
      if (c1 == std::string::npos) Fail(fmt::format("{}: bad shape point '{}'", what, token));
      const size_t c2 = token.find(',', c1 + 1);
      const std::string sx = token.substr(0, c1);
      const std::string sy = token.substr(c1 + 1, c2 == std::string::npos ? c2 : c2 - c1 - 1);
      points.push_back({Number(sx, what + ", shape"), Number(sy, what + ", shape")});
      pos = stop;
    }
    return points;
  }

  void Index(const pugi::xml_node net) {
    for (const pugi::xml_node e : net.children("edge")) {
      const std::string id = Required(e, "id", "<edge>");
      const std::string what = fmt::format("edge '{}'", id);
      const std::string function = e.attribute("function").value();
      EdgeRec rec;
      rec.internal = function == "internal";
      rec.normal = function.empty() || function == "normal";
      if (rec.normal) {
        rec.from = Required(e, "from", what);
        rec.to = Required(e, "to", what);
      }
      for (const pugi::xml_node l : e.children("lane")) {
        const std::string lane_id = Required(l, "id", fmt::format("{}: <lane>", what));
        const std::string lane_what = fmt::format("lane '{}'", lane_id);
        const int index =
            Integer(Required(l, "index", lane_what), lane_what + ", attribute 'index'");
        if (!rec.lanes.emplace(index, lane_id).second)
          Fail(fmt::format("{}: two lanes with index {}", what, index));
        if (!lanes_.emplace(lane_id, LaneRec{id, index, l}).second)
          Fail(fmt::format("duplicate lane id '{}'", lane_id));
      }
      if (!edges_.emplace(id, std::move(rec)).second)
        Fail(fmt::format("duplicate edge id '{}'", id));
    }
    for (const pugi::xml_node j : net.children("junction")) {
      const std::string id = Required(j, "id", "<junction>");
      if (!junctions_.emplace(id, j).second) Fail(fmt::format("duplicate junction id '{}'", id));
    }
    for (const pugi::xml_node c : net.children("connection")) {
      ConnRec rec;
      rec.from = Required(c, "from", "<connection>");
      rec.to = Required(c, "to", "<connection>");
      const std::string what = fmt::format("connection from '{}' to '{}'", rec.from, rec.to);
      rec.from_lane = Integer(Required(c, "fromLane", what), what + ", attribute 'fromLane'");
      rec.to_lane = Integer(Required(c, "toLane", what), what + ", attribute 'toLane'");
      rec.via = c.attribute("via").value();
      rec.dir = c.attribute("dir").value();
      if (!edges_.count(rec.from))
        Fail(fmt::format("{} refers to unknown edge '{}'", what, rec.from));
      if (!edges_.count(rec.to)) Fail(fmt::format("{} refers to unknown edge '{}'", what, rec.to));
      by_from_lane_[{rec.from, rec.from_lane}].push_back(connections_.size());
      connections_.push_back(std::move(rec));
    }
  }

  const std::map<std::string, EdgeRec>& edges() const { return edges_; }
  const std::vector<ConnRec>& connections() const { return connections_; }

  const EdgeRec& Edge(const std::string& id) const { return edges_.at(id); }

  pugi::xml_node Junction(const std::string& id, const std::string& referrer) const {
    const auto it = junctions_.find(id);
    if (it == junctions_.end())
      Fail(fmt::format("{} refers to unknown junction '{}'", referrer, id));
    return it->second;
  }

  const LaneRec& Lane(const std::string& id, const std::string& referrer) const {
    const auto it = lanes_.find(id);
    if (it == lanes_.end()) Fail(fmt::format("{} refers to unknown lane '{}'", referrer, id));
    return it->second;
  }

  // Lane `index` of edge `edge` (already known to exist).
  std::string LaneOf(const std::string& edge, int index, const std::string& referrer) const {
    const EdgeRec& e = edges_.at(edge);
    const auto it = e.lanes.find(index);
    if (it == e.lanes.end())
      Fail(fmt::format("{} refers to unknown lane '{}_{}'", referrer, edge, index));
    return it->second;
  }

  std::vector<const ConnRec*> From(const std::string& edge, int lane) const {
    std::vector<const ConnRec*> out;
    const auto it = by_from_lane_.find({edge, lane});
    if (it != by_from_lane_.end())
      for (const size_t k : it->second) out.push_back(&connections_[k]);
    return out;
  }

  // Every lane a path uses, approach, internal or exit, has a length > 0: a
  // robot cannot stop on, or leave by, a lane of no length (SUMO's own lanes
  // are at least 0.1 m).
  double LaneLength(const std::string& id) const {
    const std::string what = fmt::format("lane '{}'", id);
    const double length = NumberAttr(lanes_.at(id).node, "length", what);
    if (!(length > 0))
      Fail(fmt::format("{}, attribute 'length': must be positive, got {}", what, length));
    return length;
  }
  double LaneWidth(const std::string& id) const {
    const pugi::xml_node node = lanes_.at(id).node;
    if (!node.attribute("width")) return kSumoDefaultLaneWidthM;
    return NumberAttr(node, "width", fmt::format("lane '{}'", id));
  }
  // SUMO's speed limit of the lane [m/s]; netconvert always writes it.
  double LaneSpeed(const std::string& id) const {
    const std::string what = fmt::format("lane '{}'", id);
    const double speed = NumberAttr(lanes_.at(id).node, "speed", what);
    if (!(speed > 0))
      Fail(fmt::format("{}, attribute 'speed': must be positive, got {}", what, speed));
    return speed;
  }
  Polyline LaneShape(const std::string& id) const {
    const std::string what = fmt::format("lane '{}'", id);
    Polyline shape = Shape(Required(lanes_.at(id).node, "shape", what), what);
    if (shape.size() < 2) Fail(fmt::format("{}: shape needs at least two points", what));
    return shape;
  }

 private:
  std::string file_;
  std::map<std::string, EdgeRec> edges_;
  std::map<std::string, LaneRec> lanes_;
  std::map<std::string, pugi::xml_node> junctions_;
  std::vector<ConnRec> connections_;
  std::map<std::pair<std::string, int>, std::vector<size_t>> by_from_lane_;
};

// A movement through a junction between two normal edges. Turnarounds are no
// path a robot takes here: netconvert builds them by default (at dead ends too),
// and counting them would make every dead end a junction.
bool IsMovement(const NetReader& net, const ConnRec& c) {
  return net.Edge(c.from).normal && net.Edge(c.to).normal && c.dir != "t";
}

// Every junction that incoming lanes cross, by id.
std::vector<std::string> FindManagedJunctions(const NetReader& net) {
  std::set<std::string> candidates;
  for (const ConnRec& c : net.connections()) {
    if (!IsMovement(net, c)) continue;
    const std::string& junction = net.Edge(c.from).to;
    const std::string type =
        net.Junction(junction, fmt::format("edge '{}'", c.from)).attribute("type").value();
    if (type != "internal" && type != "dead_end") candidates.insert(junction);
  }
  if (candidates.empty())
    net.Fail(
        "no junction that incoming lanes cross (every junction is internal, a dead end "
        "or without connections)");
  return {candidates.begin(), candidates.end()};
}

// Today's rule until issue 32: exactly one managed junction.
void RefuseSeveralJunctions(const NetReader& net, const std::vector<std::string>& junctions) {
  if (junctions.size() <= 1) return;
  std::string list;
  for (const auto& id : junctions) list += (list.empty() ? "'" : ", '") + id + "'";
  net.Fail(
      fmt::format("several junctions that incoming lanes cross ({}); expected exactly one", list));
}

// Clockwise from north (+y), in [0, 2pi).
double Bearing(Point2 from, Point2 to) {
  double b = std::atan2(to.x - from.x, to.y - from.y);
  if (b < 0) b += 2 * std::numbers::pi;
  if (b >= 2 * std::numbers::pi - 1e-9) b = 0.0;  // due north from the left
  return b;
}

// The junction's incoming edges in clockwise order of the bearing from which
// they approach (the order of the lane ids).
std::vector<std::pair<double, std::string>> IncomingEdges(const NetReader& net,
                                                          const SumoIntersection& out) {
  std::vector<std::pair<double, std::string>> incoming;
  for (const auto& [id, edge] : net.edges()) {
    if (!edge.normal || edge.to != out.junction_id || edge.lanes.empty()) continue;
    const std::string what = fmt::format("edge '{}'", id);
    const pugi::xml_node from = net.Junction(edge.from, what);
    Point2 start{net.NumberAttr(from, "x", fmt::format("junction '{}'", edge.from)),
                 net.NumberAttr(from, "y", fmt::format("junction '{}'", edge.from))};
    // A loop back to the junction has no direction; its first lane point has.
    if (std::hypot(start.x - out.centre.x, start.y - out.centre.y) < 1e-9)
      start = net.LaneShape(edge.lanes.begin()->second).front();
    incoming.emplace_back(Bearing(out.centre, start), id);
  }
  std::sort(incoming.begin(), incoming.end(), [](const auto& a, const auto& b) {
    if (std::abs(a.first - b.first) > 1e-9) return a.first < b.first;
    return a.second < b.second;
  });
  return incoming;
}

// The one movement of an incoming lane through the junction.
const ConnRec& MovementOf(const NetReader& net, const std::string& edge_id, int index,
                          const std::string& lane_id, const std::string& junction_id) {
  std::vector<const ConnRec*> moves;
  for (const ConnRec* c : net.From(edge_id, index))
    if (IsMovement(net, *c)) moves.push_back(c);
  if (moves.empty())
    net.Fail(fmt::format("incoming lane '{}' has no connection through junction '{}'", lane_id,
                         junction_id));
  if (moves.size() > 1) {
    std::string targets;
    for (const ConnRec* c : moves)
      targets += fmt::format("{}{}_{}", targets.empty() ? "" : ", ", c->to, c->to_lane);
    net.Fail(fmt::format(
        "incoming lane '{}' has {} connections through junction '{}' ({}); expected one", lane_id,
        moves.size(), junction_id, targets));
  }
  const ConnRec& move = *moves.front();
  if (move.via.empty())
    net.Fail(
        fmt::format("{} has no internal lane (via); build the network with internal "
                    "links (netconvert without --no-internal-links)",
                    move.Describe()));
  return move;
}

// Follows the chain of internal lanes of `move` into `path` (an internal lane
// that ends at an internal junction, a waiting point inside the junction,
// continues via another) and returns their swept area.
SweptArea FollowInternalLanes(const NetReader& net, const ConnRec& move, SumoLanePath& path) {
  SweptArea area;
  std::string referrer = move.Describe();
  std::string via = move.via;
  std::vector<std::pair<Polyline, double>> pieces;
  while (!via.empty()) {
    const LaneRec& lane = net.Lane(via, referrer);
    if (!net.Edge(lane.edge).internal)
      net.Fail(fmt::format("{} has via '{}', which is not an internal lane", referrer, via));
    if (std::find(path.internal_lanes.begin(), path.internal_lanes.end(), via) !=
        path.internal_lanes.end())
      net.Fail(fmt::format("internal lanes loop at '{}' (from {})", via, move.Describe()));
    path.internal_lanes.push_back(via);
    path.internal_lengths_m.push_back(net.LaneLength(via));
    path.speed_limit_mps = std::min(path.speed_limit_mps, net.LaneSpeed(via));
    pieces.emplace_back(net.LaneShape(via), net.LaneWidth(via) / 2);
    path.internal_shapes.push_back(pieces.back().first);
    std::string next;
    for (const ConnRec* c : net.From(lane.edge, lane.index))
      if (!c->via.empty()) {
        if (!next.empty()) net.Fail(fmt::format("internal lane '{}' continues via two lanes", via));
        next = c->via;
        referrer = c->Describe();
      }
    via = next;
  }
  for (size_t k = 0; k < pieces.size(); ++k) {
    area.AddPiece(pieces[k].first, pieces[k].second, k > 0, k + 1 < pieces.size());
    path.shape.insert(path.shape.end(), pieces[k].first.begin() + (k > 0 ? 1 : 0),
                      pieces[k].first.end());
  }
  for (const double len : path.internal_lengths_m) path.intersection_length_m += len;
  return area;
}

// The lane path `id` of incoming lane `lane_id`, up to its internal lanes.
SumoLanePath BuildPath(const NetReader& net, const ConnRec& move, int id, double bearing,
                       const std::string& lane_id) {
  SumoLanePath path;
  path.id = id;
  path.incoming_lane = lane_id;
  path.approach_bearing_rad = bearing;
  path.approach_length_m = net.LaneLength(lane_id);
  path.width_m = net.LaneWidth(lane_id);
  path.outgoing_lane = net.LaneOf(move.to, move.to_lane, move.Describe());
  path.exit_length_m = net.LaneLength(path.outgoing_lane);
  path.speed_limit_mps = std::min(net.LaneSpeed(lane_id), net.LaneSpeed(path.outgoing_lane));
  path.incoming_shape = net.LaneShape(lane_id);
  path.outgoing_shape = net.LaneShape(path.outgoing_lane);
  return path;
}

// The lanes as the controller consumes them; paths conflict where their
// swept areas overlap.
Geometry BuildGeometry(const NetReader& net, const std::vector<SumoLanePath>& paths,
                       const std::vector<SweptArea>& areas, const SumoNetworkOptions& options) {
  std::vector<LaneGeometry> lanes;
  for (size_t a = 0; a < paths.size(); ++a) {
    const SumoLanePath& p = paths[a];
    LaneGeometry g;
    g.id = p.id;
    g.incoming_lane = p.incoming_lane;
    g.internal_lane = p.internal_lanes.front();
    g.outgoing_lane = p.outgoing_lane;
    g.approach_length_m = p.approach_length_m;
    g.intersection_length_m = p.intersection_length_m;
    g.exit_length_m = p.exit_length_m;
    g.width_m = p.width_m;
    g.speed_limit_mps = p.speed_limit_mps;
    for (size_t b = 0; b < paths.size(); ++b)
      if (a != b && areas[a].Overlaps(areas[b], options.overlap_tolerance_m))
        g.conflicts.push_back(paths[b].id);
    lanes.push_back(std::move(g));
  }
  try {
    return Geometry(std::move(lanes));
  } catch (const std::invalid_argument& e) {
    net.Fail(e.what());  // e.g. a zero-length lane
  }
}

// The intersection of managed junction `junction_id`.
SumoIntersection BuildIntersection(const NetReader& net, const std::string& junction_id,
                                   const SumoNetworkOptions& options) {
  SumoIntersection out;
  out.junction_id = junction_id;
  const std::string junction_what = fmt::format("junction '{}'", out.junction_id);
  const pugi::xml_node junction = net.Junction(out.junction_id, "network");
  out.centre = {net.NumberAttr(junction, "x", junction_what),
                net.NumberAttr(junction, "y", junction_what)};
  if (junction.attribute("shape"))
    out.junction_shape = net.Shape(junction.attribute("shape").value(), junction_what);
  std::vector<SweptArea> areas;
  for (const auto& [bearing, edge_id] : IncomingEdges(net, out)) {
    for (const auto& [index, lane_id] : net.Edge(edge_id).lanes) {
      const ConnRec& move = MovementOf(net, edge_id, index, lane_id, out.junction_id);
      const int id = static_cast<int>(out.paths.size()) + 1;
      SumoLanePath path = BuildPath(net, move, id, bearing, lane_id);
      areas.push_back(FollowInternalLanes(net, move, path));
      out.paths.push_back(std::move(path));
    }
  }
  out.geometry = BuildGeometry(net, out.paths, areas, options);
  return out;
}

}  // namespace

std::vector<SumoIntersection> LoadSumoJunctions(const std::string& net_xml_path,
                                                const SumoNetworkOptions& options,
                                                bool several_junctions) {
  NetReader net(net_xml_path);
  std::error_code ec;
  if (!std::filesystem::is_regular_file(net_xml_path, ec)) net.Fail("no such network file");
  pugi::xml_document doc;
  const pugi::xml_parse_result parsed = doc.load_file(net_xml_path.c_str());
  if (!parsed)
    net.Fail(fmt::format("malformed XML: {} at offset {}", parsed.description(), parsed.offset));
  const pugi::xml_node root = doc.child("net");
  if (!root) net.Fail("not a SUMO network: no <net> root element");
  net.Index(root);
  const std::vector<std::string> ids = FindManagedJunctions(net);
  if (!several_junctions) RefuseSeveralJunctions(net, ids);
  std::vector<SumoIntersection> junctions;
  for (const std::string& id : ids) junctions.push_back(BuildIntersection(net, id, options));
  return junctions;
}

SumoIntersection LoadSumoIntersection(const std::string& net_xml_path,
                                      const SumoNetworkOptions& options) {
  return std::move(LoadSumoJunctions(net_xml_path, options, false).front());
}

Geometry LoadSumoNetwork(const std::string& net_xml_path, const SumoNetworkOptions& options) {
  return LoadSumoIntersection(net_xml_path, options).geometry;
}

}  // namespace intman
