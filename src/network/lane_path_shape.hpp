#pragma once
// A lane path in the plane (lane coordinate <-> pose), placed as SUMO 1.15
// places it: a front at lane position p of a lane lies p * (shape length / lane
// length) along that lane's own shape (MSLane::geometryPositionAtOffset), and a
// robot's heading points from its back, L behind along the lanes (the start of
// the first lane when that is closer), to its front (MSVehicle::computeAngle).
// The footprint clearances, the SUMO backend's pose of a robot not yet in SUMO,
// the renderer and the lab backend all use this one map.
#include <vector>

#include "network/sumo_network.hpp"

namespace intman {

// Where a world that has a plane (SUMO, the lab) puts a robot: the centre of
// its front edge and its heading, as SUMO reports them (getPosition/getAngle).
struct PlanePose {
  double x_m = 0.0;          // [m], network frame
  double y_m = 0.0;          // [m], network frame
  double heading_deg = 0.0;  // navigational: 0 = north (+y), clockwise [deg]
};

// The path of one lane from its RoI entry (x = -d) to its RoI end (x = w + e)
// in the path's own coordinate x (SumoLanePath's d, w, e; the controller's
// coordinate is x + LaneGeometry::zone_entry_offset_m).
class LanePathShape {
 public:
  // One SUMO lane of the path: the x range it covers and its shape.
  struct Piece {
    double x0 = 0.0, x1 = 0.0;  // lane coordinate range [m]
    double factor = 1.0;        // shape length / lane length: SUMO's geometry factor
    std::vector<Point2> points;
    std::vector<double> arc;  // cumulative shape length at each point [m]
    std::vector<int> line;    // straight line (index into lines()) of each segment
  };
  // A maximal straight run of the path: collinear segments that join.
  struct Line {
    Point2 origin, dir;       // a point on it and its unit direction
    double min_factor = 0.0;  // smallest geometry factor of the pieces on it
  };
  struct Location {
    Point2 p;
    int line = -1;        // -1: a degenerate piece (no direction)
    double factor = 0.0;  // d(position)/dx there
  };

  // Throws std::invalid_argument when the path has no lane shapes (it was
  // not loaded by LoadSumoIntersection).
  explicit LanePathShape(const SumoLanePath& path);
  // The path continued past its RoI end by `continuation` (the lab's perimeter
  // ring, which SUMO does not model), whose x runs on from w + e at one metre
  // per metre of shape; it starts where the path ends.
  LanePathShape(const SumoLanePath& path, const Polyline& continuation);

  double x_min() const { return pieces_.front().x0; }
  double x_max() const { return pieces_.back().x1; }
  const std::vector<Piece>& pieces() const { return pieces_; }
  const std::vector<Line>& lines() const { return lines_; }

  // Where a front at lane coordinate x is (clamped to the path). At a joint
  // of pieces or of segments, `upper` picks the one that starts there,
  // otherwise the one that ends there.
  Location At(double x, bool upper = true) const;
  // The pose of a robot of length `length_m` with its front at x.
  PlanePose PoseAt(double x, double length_m) const;
  // The inverse: the lane coordinate of the point of the path nearest to p
  // (a measured front position), and how far p is from it.
  struct Projection {
    double x = 0.0;           // [m]
    double distance_m = 0.0;  // [m]
  };
  Projection Project(Point2 p) const;
  // The same among the points of the path with x in [x_lo, x_hi] (a path
  // that comes back near itself, as a lab leg from a lane round the ring to
  // its own entry does, is told apart by where the robot was).
  Projection Project(Point2 p, double x_lo, double x_hi) const;

 private:
  void Add(const Polyline& shape, double x0, double length);

  std::vector<Piece> pieces_;
  std::vector<Line> lines_;
  Point2 last_end_;
  bool last_end_valid_ = false;
};

}  // namespace intman
