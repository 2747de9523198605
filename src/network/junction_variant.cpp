#include "network/junction_variant.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <sstream>
#include <utility>
#include <vector>

#include "network/grid_network.hpp"
#include "network/sumo_tools.hpp"
#include "util/input_error.hpp"

namespace intman {
namespace {

namespace fs = std::filesystem;

// Roads by the compass direction they lie in from the junction.
enum Road { kNorth, kEast, kSouth, kWest };
constexpr std::array<const char*, 4> kRoadName = {"N", "E", "S", "W"};
constexpr std::array<std::array<int, 2>, 4> kRoadDirection = {{{0, 1}, {1, 0}, {0, -1}, {-1, 0}}};

// A movement's kind, in the order of its lanes from the right (SUMO's lane 0).
enum Turn { kRight, kStraight, kLeft };

// Where a robot coming in from `from` goes: a robot from the north heads
// south, so its left is the east.
Road Target(Road from, Turn turn) {
  switch (turn) {
    case kStraight:
      return static_cast<Road>((from + 2) % 4);
    case kLeft:
      return static_cast<Road>((from + 1) % 4);
    case kRight:
      return static_cast<Road>((from + 3) % 4);
  }
  return from;
}

struct Movement {
  Road from, to;
  Turn turn;
  int from_lane = 0, to_lane = 0;  // SUMO lane indices, 0 the rightmost
};

bool HasRoad(const JunctionVariantSpec& spec, Road r) { return spec.roads == 4 || r != kWest; }

// Every movement with its lanes: on each incoming road the right turn, the
// straight lanes, then the left turn; on each outgoing road the same order
// (right turners keep right), so that no two movements share a lane.
std::vector<Movement> Movements(const JunctionVariantSpec& spec) {
  std::vector<Movement> out;
  std::array<int, 4> incoming{}, outgoing{};
  const auto add = [&](Road from, Turn turn) {
    const Road to = Target(from, turn);
    if (!HasRoad(spec, from) || !HasRoad(spec, to)) return;
    out.push_back({from, to, turn, incoming[from]++, 0});
  };
  for (int r = 0; r < 4; ++r) {
    const Road road = static_cast<Road>(r);
    if (spec.right_turns) add(road, kRight);
    for (int i = 0; i < spec.straight_lanes; ++i) add(road, kStraight);
    if (spec.left_turns) add(road, kLeft);
  }
  // Exit lanes by kind, then by the incoming lane: deterministic and uncrossed.
  std::vector<Movement*> by_exit;
  for (Movement& m : out) by_exit.push_back(&m);
  std::stable_sort(by_exit.begin(), by_exit.end(),
                   [](const Movement* a, const Movement* b) { return a->turn < b->turn; });
  for (Movement* m : by_exit) m->to_lane = outgoing[m->to]++;
  return out;
}

std::array<int, 4> LanesInto(const std::vector<Movement>& ms) {
  std::array<int, 4> n{};
  for (const Movement& m : ms) n[m.from] = std::max(n[m.from], m.from_lane + 1);
  return n;
}

std::array<int, 4> LanesOutOf(const std::vector<Movement>& ms) {
  std::array<int, 4> n{};
  for (const Movement& m : ms) n[m.to] = std::max(n[m.to], m.to_lane + 1);
  return n;
}

std::string Comment(const JunctionVariantSpec& s) {
  return fmt::format(
      "A junction variant (docs/design.md §18.7): {} roads, {} straight lane(s) per road, "
      "left turns {}, right turns {}, lanes {} m wide, approaches {} m, exits {} m, {} m/s.",
      s.roads, s.straight_lanes, s.left_turns ? "yes" : "no", s.right_turns ? "yes" : "no",
      PlainNumber(s.lane_width_m), PlainNumber(s.approach_length_m), PlainNumber(s.exit_length_m),
      PlainNumber(s.speed_limit_mps));
}

// The square junction holds the widest road on either side of its axis.
double HalfSide(const JunctionVariantSpec& spec, const std::vector<Movement>& ms) {
  const auto in = LanesInto(ms), out = LanesOutOf(ms);
  const int widest =
      std::max(*std::max_element(in.begin(), in.end()), *std::max_element(out.begin(), out.end()));
  return widest * spec.lane_width_m;
}

std::string NodesXml(const JunctionVariantSpec& spec, const std::vector<Movement>& ms) {
  const double h = HalfSide(spec, ms);
  const auto in = LanesInto(ms), out = LanesOutOf(ms);
  std::ostringstream xml;
  xml << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<!-- " << Comment(spec) << " -->\n<nodes>\n";
  xml << fmt::format(
      "  <node id=\"C\" x=\"0.000\" y=\"0.000\" type=\"right_before_left\" shape=\"{0},{0} {1},{0} "
      "{1},{1} {0},{1}\"/>\n",
      PlainNumber(-h), PlainNumber(h));
  for (int r = 0; r < 4; ++r) {
    const auto [dx, dy] = kRoadDirection[r];
    const auto node = [&](const char* suffix, double length) {
      xml << fmt::format("  <node id=\"{}{}\" x=\"{}\" y=\"{}\" type=\"dead_end\"/>\n",
                         kRoadName[r], suffix, PlainNumber(dx * (h + length)),
                         PlainNumber(dy * (h + length)));
    };
    if (in[r] > 0) node("_in", spec.approach_length_m);
    if (out[r] > 0) node("_out", spec.exit_length_m);
  }
  xml << "</nodes>\n";
  return xml.str();
}

// Each road's incoming and outgoing edges end at dead ends of their own (the
// lengths may differ); SUMO spreads each edge's lanes to its right, so the
// two lie side by side.
std::string EdgesXml(const JunctionVariantSpec& spec, const std::vector<Movement>& ms) {
  const auto in = LanesInto(ms), out = LanesOutOf(ms);
  std::ostringstream xml;
  xml << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<edges>\n";
  const auto edge = [&](const std::string& id, const std::string& from, const std::string& to,
                        int lanes) {
    xml << fmt::format(
        "  <edge id=\"{}\" from=\"{}\" to=\"{}\" numLanes=\"{}\" width=\"{}\" speed=\"{}\" "
        "spreadType=\"right\"/>\n",
        id, from, to, lanes, PlainNumber(spec.lane_width_m), PlainNumber(spec.speed_limit_mps));
  };
  for (int r = 0; r < 4; ++r) {
    const std::string n = kRoadName[r];
    if (in[r] > 0) edge(n + "C", n + "_in", "C", in[r]);
    if (out[r] > 0) edge("C" + n, "C", n + "_out", out[r]);
  }
  xml << "</edges>\n";
  return xml.str();
}

// The centre of lane `lane` of `lanes` where it meets the junction's side, on
// road `r`'s edge heading `inward` or out: SUMO spreads an edge's lanes to the
// right of its line, lane 0 outermost.
std::pair<double, double> LaneAtSide(Road r, bool inward, int lane, int lanes, double h, double w) {
  const auto [dx, dy] = kRoadDirection[r];
  const double hx = inward ? -dx : dx, hy = inward ? -dy : dy;  // heading
  const double right = (lanes - 1 - lane + 0.5) * w;
  return {dx * h + hy * right, dy * h - hx * right};
}

// A left turn follows the straight chord between its lanes (the warehouse's,
// docs/design.md §2.4); right turns take netconvert's curve.
std::string ConnectionsXml(const JunctionVariantSpec& spec, const std::vector<Movement>& ms) {
  const auto in = LanesInto(ms), out = LanesOutOf(ms);
  const double h = HalfSide(spec, ms), w = spec.lane_width_m;
  std::ostringstream xml;
  xml << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
         "<!-- One movement per incoming lane and one per exit lane; left turns along the "
         "straight chord. -->\n<connections>\n";
  for (const Movement& m : ms) {
    xml << fmt::format("  <connection from=\"{}C\" to=\"C{}\" fromLane=\"{}\" toLane=\"{}\"",
                       kRoadName[m.from], kRoadName[m.to], m.from_lane, m.to_lane);
    if (m.turn == kLeft) {
      const auto [ax, ay] = LaneAtSide(m.from, true, m.from_lane, in[m.from], h, w);
      const auto [bx, by] = LaneAtSide(m.to, false, m.to_lane, out[m.to], h, w);
      xml << fmt::format(" shape=\"{},{} {},{}\"", PlainNumber(ax), PlainNumber(ay),
                         PlainNumber(bx), PlainNumber(by));
    }
    xml << "/>\n";
  }
  xml << "</connections>\n";
  return xml.str();
}

}  // namespace

void CheckJunctionVariantSpec(const JunctionVariantSpec& spec) {
  if (spec.roads != 3 && spec.roads != 4)
    throw InputError(fmt::format("--roads: must be 3 (a T) or 4, got {}", spec.roads));
  if (spec.straight_lanes < 0 || spec.straight_lanes > 4)
    throw InputError(fmt::format("--straight-lanes: must be 0 ... 4 lanes per road, got {}",
                                 spec.straight_lanes));
  CheckSpecRange("--approach-length", spec.approach_length_m, 0.1, 10000.0, "m");
  CheckSpecRange("--exit-length", spec.exit_length_m, 0.1, 10000.0, "m");
  CheckSpecRange("--lane-width", spec.lane_width_m, 0.05, 10.0, "m");
  CheckSpecRange("--speed-limit", spec.speed_limit_mps, 0.01, 50.0, "m/s");
  if (JunctionVariantPaths(spec) < 2)
    throw InputError(fmt::format(
        "--turns: with {} roads, {} straight lane(s) and turns '{}' the junction has fewer than "
        "two movements",
        spec.roads, spec.straight_lanes,
        spec.left_turns ? (spec.right_turns ? "left,right" : "left")
                        : (spec.right_turns ? "right" : "none")));
}

int JunctionVariantPaths(const JunctionVariantSpec& spec) {
  return static_cast<int>(Movements(spec).size());
}

void WriteJunctionVariant(const JunctionVariantSpec& spec, const fs::path& dir,
                          const std::string& name, const volatile std::sig_atomic_t* interrupted) {
  CheckJunctionVariantSpec(spec);
  CheckGridNetworkName(name);
  const std::vector<Movement> ms = Movements(spec);
  fs::create_directories(dir / ".netconvert");
  BuildWithNetconvert(dir, name, {NodesXml(spec, ms), EdgesXml(spec, ms), ConnectionsXml(spec, ms)},
                      "a junction variant (docs/design.md §18.7)", ".netconvert/netconvert.log",
                      interrupted);
  fs::remove_all(dir / ".netconvert");
}

}  // namespace intman
