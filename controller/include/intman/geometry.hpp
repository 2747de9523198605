#pragma once
// Intersection geometry (docs/design.md §2): per-lane approach, intersection and exit
// lengths and the conflict matrix. Built by a network loader (src/network) from
// a SUMO .net.xml; the controller only consumes it.
#include <limits>
#include <string>
#include <vector>

namespace intman {

struct LaneGeometry {
  int id = 0;                          // lane number used everywhere (1-based, paper numbering)
  std::string incoming_lane;           // SUMO id of the approach lane, e.g. "n_in_0"
  std::string internal_lane;           // SUMO id of the (first) internal lane through the junction
  std::string outgoing_lane;           // SUMO id of the exit lane
  double approach_length_m = 0.0;      // d(l): RoI entry to intersection entry [m]
  double intersection_length_m = 0.0;  // w(l): path length inside the intersection [m]
  double exit_length_m = 0.0;          // e(l): intersection exit to RoI end [m]
  double width_m = 0.0;                // lane width [m]
  // The lowest speed limit along the path (approach, internal and exit lanes
  // of the network) [m/s]; infinite when the network sets none. A robot's
  // speed bound on this lane is at most this.
  double speed_limit_mps = std::numeric_limits<double>::infinity();
  std::vector<int> conflicts;  // ids of lanes whose swept areas overlap this one's
  // Footprint clearances (src/network/footprint_clearance.hpp), 0 without
  // them. SUMO poses a robot as a rigid rectangle that, on a bend, swings out
  // of the band its lane sweeps; (4) and (6) still rule out every overlap of
  // those rectangles when the conflict zone is padded and followers keep an
  // extra gap. With x_path the front's distance past the junction entry along
  // the SUMO path (lane positions), the controller's coordinate is
  //   x = x_path + zone_entry_offset_m,
  // so that x = 0 is the padded zone's entry; approach_length_m,
  // intersection_length_m and exit_length_m above are then those of the
  // padded zone (d - a, w + a + b, e - b: they still sum to the path length),
  // a robot is inside it while 0 < x < intersection_length_m + L, and the
  // junction itself spans zone_entry_offset_m <= x <= zone_entry_offset_m + w.
  double zone_entry_offset_m = 0.0;  // a(l) >= 0: padded zone entry to junction entry [m]
  // Extra gap the rear-end condition (6) must keep on this lane, beyond L_j:
  // x_j - x_i >= L_j + rear_end_clearance_m (and the braking term on top), so
  // that followers' rectangles do not overlap on the bends [m].
  double rear_end_clearance_m = 0.0;
};

class Geometry {
 public:
  Geometry() = default;
  // Validates: ids unique and positive, lengths positive, conflicts symmetric,
  // no self conflict. Throws std::invalid_argument naming the problem.
  explicit Geometry(std::vector<LaneGeometry> lanes);

  const std::vector<LaneGeometry>& lanes() const { return lanes_; }
  const LaneGeometry& lane(int id) const;  // throws std::out_of_range for an unknown id
  bool has_lane(int id) const;
  // c(i,j) of paper eq. (1) reduced to lanes: true iff the lanes differ and intersect.
  bool Conflict(int lane_a, int lane_b) const;
  int num_lanes() const { return static_cast<int>(lanes_.size()); }

  // Lanes (lane paths) that begin on the same incoming lane of the network
  // share their approach: their robots are one queue before the zone. Lanes
  // that end on the same outgoing lane share their exit
  // (docs/design.md §18.6). A lane shares both with itself; a lane without a
  // network lane (incoming_lane or outgoing_lane empty) shares them with no
  // other.
  bool SharesApproach(int lane_a, int lane_b) const;
  bool SharesExit(int lane_a, int lane_b) const;
  // The shift that takes a point of the shared approach from the leader's
  // lane coordinate to the follower's: x_follower = x_leader + shift. Both
  // RoIs begin at the incoming lane's start, so it is d_leader - d_follower
  // [m]. The exit's shift needs each path's exit padding, which the geometry
  // does not keep yet: a chained region ends at the split w + L, not at the
  // outgoing lane's end.
  double ApproachShift(int follower, int leader) const;

 private:
  std::vector<LaneGeometry> lanes_;
  std::vector<std::vector<bool>> conflict_;  // indexed by position in lanes_
  std::vector<int> index_of_id_;             // id -> position, -1 if none
};

}  // namespace intman
