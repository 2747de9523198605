#pragma once
// The lab's closed circuit (paper §VII, Fig. 15): robots cross on a lane of
// the lab network, leave the RoI, join the perimeter ring, go round it and
// turn off it into the RoI entry of the lane they re-enter on. SUMO models
// only the RoI; the ring is built here from the network's own lane ends.
//
// The ring is a square around the junction, `spur_m` outside the farthest
// lane end, traversed counter-clockwise (right-hand traffic: each side meets
// an exit lane's spur before the entry lane's spur beside it). A lane's exit
// joins it along a straight spur continuing the exit lane; an entry leaves it
// along a straight spur that runs into the entry lane.
//
// A robot's leg is one lap: lane l from its RoI entry through the RoI and
// round the ring to the RoI entry of its next lane m, as one LanePathShape in
// lane l's path coordinate x (from -d(l) at the RoI entry; the RoI ends at
// w(l) + e(l); the leg ends at LegEnd(l, m), where x = -d(m) of the next leg
// begins).
#include <map>
#include <memory>
#include <utility>
#include <vector>

#include "network/lane_path_shape.hpp"
#include "network/sumo_network.hpp"

namespace intman {

class LabCircuit {
 public:
  // Throws std::invalid_argument when a lane end does not point out of the
  // junction along an axis (the ring is a square around it).
  LabCircuit(const SumoIntersection& net, double spur_m);

  std::vector<int> lanes() const;
  const LanePathShape& Leg(int lane, int next_lane) const;
  double LegEnd(int lane, int next_lane) const;  // x of lane's path where next_lane's RoI starts
  double RoiEnd(int lane) const;                 // w + e of the lane's path
  double RoiStart(int lane) const;               // -d
  // Where the exit spur of `lane` joins the ring, and how long the spur is.
  Point2 Merge(int lane) const { return ends_.at(lane).merge; }
  double ExitSpur(int lane) const;
  // A place on the ring `before_entry_m` before the RoI entry of `next_lane`:
  // on the leg (lane, next_lane) with the longest ring part, at x. Throws
  // std::invalid_argument when that ring part is shorter.
  struct RingPlace {
    int lane = 0;
    double x = 0.0;
  };
  RingPlace BeforeEntry(int next_lane, double before_entry_m) const;
  double ring_half_size_m() const { return half_size_; }
  Point2 centre() const { return centre_; }
  // The ring's square, counter-clockwise from its south-west corner.
  Polyline RingSquare() const;

 private:
  struct LaneEnds {
    SumoLanePath path;
    Point2 exit, merge;     // end of the exit lane; where its spur meets the ring
    Point2 entry, diverge;  // start of the entry lane; where its spur leaves the ring
  };
  double RingCoordinate(Point2 p) const;  // arc length along the square from its SW corner
  Polyline RingRoute(Point2 from, Point2 to) const;

  Point2 centre_;
  double half_size_ = 0.0;
  std::map<int, LaneEnds> ends_;
  std::map<std::pair<int, int>, std::unique_ptr<LanePathShape>> legs_;
  std::map<std::pair<int, int>, double> leg_end_;
};

}  // namespace intman
