// Can the safety checker's pose footprints (tools/safety_checker) of robots
// that the controller lets move at once ever overlap? On the built networks,
// every robot is placed at every position along its whole path (approach,
// internal lanes, exit) in 1 cm steps, posed as SUMO poses it, and every pair
// of positions is tested:
//  - compatible lanes (not in each other's conflicts): any positions;
//  - conflicting lanes: positions where not both are inside their conflict
//    zones, which (4) allows;
//  - followers on one lane: at least L behind the leader, which (6) allows.
// A robot's pose is SUMO's: Vehicle.getPosition is the front on the lane
// shape (lane position p lies p * shape length / lane length along the
// lane's shape, MSLane::geometryPositionAtOffset), Vehicle.getAngle the
// direction from its back position (L behind the front along the lanes, or
// the start of its first lane) to the front (MSVehicle::computeAngle, SUMO
// 1.15). On a bend that body is a straight rectangle along the chord, and it
// leaves the band its lane sweeps: these tests measure by how much. The 1-D
// model alone (zones 0 < x < w + L, gap >= 0) lets such bodies overlap on the
// warehouse; with the footprint clearances of src/network/footprint_clearance
// applied (padded zones, rear-end gap >= g, robots 5 mm narrower per side
// than the lanes) they never do.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <intman_check/checker.hpp>
#include <iostream>
#include <limits>
#include <numbers>
#include <pugixml.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "network/footprint_clearance.hpp"
#include "network/sumo_network.hpp"
#include "run_helpers.hpp"

namespace intman {
namespace {

namespace fs = std::filesystem;
using intman_check::Footprint;
using intman_check::FootprintFromPose;
using intman_check::PenetrationDepth;

constexpr double kSampleStepM = 0.01;
// The checker's default: robots on adjacent lanes touch exactly.
const double kPoseTolM = intman_check::CheckOptions{}.pose_tol_m;

// A path from RoI entry to RoI exit, by lane coordinate x (x = -d at the
// RoI entry): each SUMO lane of it places lane position p at
// p * shape length / lane length along its own shape.
class Centreline {
 public:
  struct Lane {
    Polyline points;
    std::vector<double> cum;    // arc length at each point [m]
    double x0 = 0, length = 0;  // lane coordinate of its start, lane length [m]
  };
  void Add(Polyline points, double length) {
    Lane l;
    l.x0 = lanes_.empty() ? x_min_ : lanes_.back().x0 + lanes_.back().length;
    l.length = length;
    l.cum.push_back(0.0);
    for (size_t k = 1; k < points.size(); ++k)
      l.cum.push_back(l.cum.back() +
                      std::hypot(points[k].x - points[k - 1].x, points[k].y - points[k - 1].y));
    l.points = std::move(points);
    lanes_.push_back(std::move(l));
  }
  explicit Centreline(double x_min) : x_min_(x_min) {}
  double x_min() const { return x_min_; }
  double x_max() const { return lanes_.back().x0 + lanes_.back().length; }
  Point2 At(double x) const {
    x = std::clamp(x, x_min(), x_max());
    size_t i = 0;
    while (i + 1 < lanes_.size() && x > lanes_[i].x0 + lanes_[i].length) ++i;
    const Lane& l = lanes_[i];
    const double s = std::clamp((x - l.x0) * l.cum.back() / l.length, 0.0, l.cum.back());
    size_t k = static_cast<size_t>(std::upper_bound(l.cum.begin(), l.cum.end(), s) - l.cum.begin());
    k = std::clamp<size_t>(k, 1, l.points.size() - 1);
    const double seg = l.cum[k] - l.cum[k - 1];
    const double f = seg > 0 ? (s - l.cum[k - 1]) / seg : 0.0;
    return {l.points[k - 1].x + f * (l.points[k].x - l.points[k - 1].x),
            l.points[k - 1].y + f * (l.points[k].y - l.points[k - 1].y)};
  }

 private:
  double x_min_;
  std::vector<Lane> lanes_;
};

// Navigational degrees (0 = +y, clockwise) of the direction from `from` to `to`.
double NaviDegrees(Point2 from, Point2 to) {
  return std::atan2(to.x - from.x, to.y - from.y) * 180.0 / std::numbers::pi;
}

struct LaneSamples {
  int id = 0;
  double length = 0;                // L [m]
  double zone_lo = 0, zone_hi = 0;  // (4)'s zone in path coordinates [m]
  double min_gap = 0;               // (6): x_j - x_i >= L + min_gap [m]
  std::vector<double> x;            // path coordinate of each sample [m]
  std::vector<Footprint> footprints;
  bool Inside(size_t k) const { return x[k] > zone_lo && x[k] < zone_hi; }
};

Polyline LaneShape(const pugi::xml_document& doc, const std::string& lane, double* length) {
  const pugi::xml_node node =
      doc.select_node(fmt::format("/net/edge/lane[@id='{}']", lane).c_str()).node();
  EXPECT_TRUE(node) << lane;
  *length = node.attribute("length").as_double();
  Polyline out;
  std::istringstream ss(node.attribute("shape").value());
  for (std::string p; ss >> p;) {
    const size_t comma = p.find(',');
    out.push_back({std::stod(p.substr(0, comma)), std::stod(p.substr(comma + 1))});
  }
  return out;
}

// `s` with or without the footprint clearances applied: its geometry's
// zones and rear-end clearances are the controller's.
std::vector<LaneSamples> Sample(const fs::path& net, const SumoIntersection& s, double robot_length,
                                double robot_width) {
  pugi::xml_document doc;
  EXPECT_TRUE(doc.load_file(net.c_str()));
  std::vector<LaneSamples> lanes;
  for (const SumoLanePath& p : s.paths) {
    double length = 0;
    const Polyline approach = LaneShape(doc, p.incoming_lane, &length);
    // The pieces meet where SUMO joins them (shapes are rounded to 3 decimals).
    EXPECT_LT(
        std::hypot(approach.back().x - p.shape.front().x, approach.back().y - p.shape.front().y),
        2e-3)
        << p.id;
    Centreline line(-length);
    line.Add(approach, length);
    for (const std::string& id : p.internal_lanes) {
      Polyline internal = LaneShape(doc, id, &length);
      line.Add(std::move(internal), length);
    }
    const Polyline exit = LaneShape(doc, p.outgoing_lane, &length);
    EXPECT_LT(std::hypot(exit.front().x - p.shape.back().x, exit.front().y - p.shape.back().y),
              2e-3)
        << p.id;
    line.Add(exit, length);
    const double total = p.approach_length_m + p.intersection_length_m + p.exit_length_m;
    EXPECT_NEAR(line.x_max() - line.x_min(), total, 1e-9) << p.id;

    const LaneGeometry& g = s.geometry.lane(p.id);
    LaneSamples l;
    l.id = p.id;
    l.length = robot_length;
    // Controller x = path x + zone_entry_offset_m; inside: 0 < x < w' + L.
    l.zone_lo = -g.zone_entry_offset_m;
    l.zone_hi = l.zone_lo + g.intersection_length_m + robot_length;
    l.min_gap = g.rear_end_clearance_m;
    const int n = static_cast<int>(std::floor(total / kSampleStepM + 1e-9));
    for (int k = 0; k <= n; ++k) {
      const double x = line.x_min() + k * kSampleStepM;
      const Point2 front = line.At(x);
      const Point2 back = line.At(x - robot_length);  // clamped to the start, as SUMO does
      const Point2 ahead = line.At(x + 1e-6);
      const double angle = std::hypot(front.x - back.x, front.y - back.y) > 1e-12
                               ? NaviDegrees(back, front)
                               : NaviDegrees(front, ahead);
      const Footprint f = FootprintFromPose(front.x, front.y, angle, robot_length, robot_width);
      l.x.push_back(x);
      l.footprints.push_back(f);
    }
    lanes.push_back(std::move(l));
  }
  return lanes;
}

struct Worst {
  double depth = -std::numeric_limits<double>::infinity();
  double xa = 0, xb = 0;  // lane coordinates where it happens [m]
};

// The deepest penetration over the position pairs that `allowed(ka, kb)` admits.
template <typename Allowed>
Worst Deepest(const LaneSamples& a, const LaneSamples& b, Allowed allowed) {
  Worst w;
  for (size_t ka = 0; ka < a.footprints.size(); ++ka) {
    const Footprint& fa = a.footprints[ka];
    for (size_t kb = 0; kb < b.footprints.size(); ++kb) {
      if (!allowed(ka, kb)) continue;
      // Every pair, near or far: the largest negative value is worth
      // reporting too (how close the lanes' robots come).
      const double d = PenetrationDepth(fa, b.footprints[kb]);
      if (d > w.depth) w = {d, a.x[ka], b.x[kb]};
    }
  }
  return w;
}

// What may move at once (docs/design.md §4.2, (4), (6)), one test each.
enum class Relation {
  kCompatible,   // lanes not in each other's conflicts: any positions
  kConflicting,  // conflicting lanes: positions where not both are inside
  kFollowing,    // one lane, the follower at least L behind its leader
};

struct Network {
  const char* name;
  fs::path net;
  double robot_length;  // L [m]: the paper's robots
  double robot_width;   // [m]
};

// 5 mm of lateral clearance per side in the 0.7 m lanes: robots as wide as
// the lanes overlap on compatible lanes of one approach (1.8 mm at the bends).
Network Warehouse() { return {"warehouse", intman::testing::WarehouseNetwork(), 0.75, 0.69}; }
// scenarios/lab.toml gives no width; the lab lanes are as wide as the robots'
// 0.1 m footprint (sumo_net/lab/lab.edg.xml), and their paths are straight.
Network Lab() {
  return {"lab", intman::testing::BinaryDir() / "sumo_net" / "lab.net.xml", 0.1, 0.1};
}

struct Figure {
  int a, b;  // lane ids (a == b for followers; a is the leader)
  Worst worst;
};

// The worst position pair of every lane pair in `relation`, printed as a
// table; with `clearances`, the footprint clearances are applied first.
std::vector<Figure> Investigate(const Network& n, Relation relation, bool clearances = true) {
  SumoIntersection s = LoadSumoIntersection(n.net.string());
  if (clearances)
    ApplyFootprintClearances(s, ComputeFootprintClearances(s, n.robot_length, n.robot_width));
  const Geometry& g = s.geometry;
  const std::vector<LaneSamples> lanes = Sample(n.net, s, n.robot_length, n.robot_width);
  std::vector<Figure> out;
  for (size_t i = 0; i < lanes.size(); ++i) {
    const LaneSamples& a = lanes[i];
    if (relation == Relation::kFollowing) {
      const double min_gap = a.length + a.min_gap - 1e-9;
      out.push_back({a.id, a.id, Deepest(a, a, [&](size_t leader, size_t follower) {
                       return a.x[leader] - a.x[follower] >= min_gap;
                     })});
      continue;
    }
    for (size_t j = i + 1; j < lanes.size(); ++j) {
      const LaneSamples& b = lanes[j];
      const bool conflicting = g.Conflict(a.id, b.id);
      if (conflicting != (relation == Relation::kConflicting)) continue;
      out.push_back({a.id, b.id, Deepest(a, b, [&](size_t ka, size_t kb) {
                       return !conflicting || !(a.Inside(ka) && b.Inside(kb));
                     })});
    }
  }
  const char* what = relation == Relation::kCompatible    ? "compatible lanes, any positions"
                     : relation == Relation::kConflicting ? "conflicting lanes, not both inside"
                                                          : "followers at the rear-end gap";
  std::cout << fmt::format(
      "{}: {} ({}): max penetration of the pose footprints [m] (> 0: overlap; <= 0: minus the "
      "widest separating gap), robots {} m x {} m, every {} m\n",
      n.name, what, clearances ? "footprint clearances applied" : "plain 1-D model", n.robot_length,
      n.robot_width, kSampleStepM);
  for (const Figure& f : out) {
    std::cout << fmt::format("  lanes {}-{}: {:+.6f} at x = {:.2f}, {:.2f}\n", f.a, f.b,
                             f.worst.depth, f.worst.xa, f.worst.xb);
  }
  return out;
}

void ExpectNoOverlap(const std::vector<Figure>& figures) {
  for (const Figure& f : figures) {
    EXPECT_LE(f.worst.depth, kPoseTolM)
        << "lanes " << f.a << " and " << f.b << ": pose footprints overlap by " << f.worst.depth
        << " m at x = " << f.worst.xa << " and " << f.worst.xb;
  }
}

TEST(PoseFootprint, WarehouseCompatibleLanesNeverOverlap) {
  const auto figures = Investigate(Warehouse(), Relation::kCompatible);
  ASSERT_EQ(figures.size(), 12u);  // 8 lanes with 4 conflicts each: 3 compatible per lane
  // The sampling does see how close adjacent lanes of one approach come:
  // 10 mm apart where straight, the turning body 1.8 mm closer at the bend.
  EXPECT_GT(figures.front().worst.depth, -0.0095);
  ExpectNoOverlap(figures);
}

TEST(PoseFootprint, WarehouseConflictingLanesNeverOverlapUnlessBothInside) {
  const auto figures = Investigate(Warehouse(), Relation::kConflicting);
  ASSERT_EQ(figures.size(), 16u);
  ExpectNoOverlap(figures);
}

TEST(PoseFootprint, WarehouseFollowersNeverOverlap) {
  const auto figures = Investigate(Warehouse(), Relation::kFollowing);
  ASSERT_EQ(figures.size(), 8u);
  ExpectNoOverlap(figures);
}

// Why the clearances: the plain 1-D model lets posed bodies overlap.
TEST(PoseFootprint, WarehousePlainModelLetsBodiesOverlap) {
  // Followers at gap 0 on the turning lanes (even ids), at the bends.
  for (const Figure& f : Investigate(Warehouse(), Relation::kFollowing, false))
    if (f.a % 2 == 0) {
      EXPECT_GT(f.worst.depth, 0.2) << f.a;
    }
  // A turning robot just leaving swings into the next approach's turning
  // lane, where a robot waits at x = 0.
  for (const Figure& f : Investigate(Warehouse(), Relation::kConflicting, false))
    if (f.a % 2 == 0 && f.b % 2 == 0) {
      EXPECT_GT(f.worst.depth, 0.15) << f.a << "-" << f.b;
    }
}

TEST(PoseFootprint, LabCompatibleLanesNeverOverlap) {
  const auto figures = Investigate(Lab(), Relation::kCompatible);
  ASSERT_EQ(figures.size(), 2u);  // the opposite pairs
  // Opposite lanes touch along the road's centre line.
  for (const Figure& f : figures) EXPECT_GT(f.worst.depth, -1e-9);
  ExpectNoOverlap(figures);
}

TEST(PoseFootprint, LabConflictingLanesNeverOverlapUnlessBothInside) {
  const auto figures = Investigate(Lab(), Relation::kConflicting);
  ASSERT_EQ(figures.size(), 4u);
  ExpectNoOverlap(figures);
}

TEST(PoseFootprint, LabFollowersNeverOverlap) {
  const auto figures = Investigate(Lab(), Relation::kFollowing);
  ASSERT_EQ(figures.size(), 4u);
  // Nose to tail at the minimum gap.
  for (const Figure& f : figures) EXPECT_GT(f.worst.depth, -1e-9);
  ExpectNoOverlap(figures);
}

}  // namespace
}  // namespace intman
