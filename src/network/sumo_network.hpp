#pragma once
// Loads the intersection geometry (docs/design.md §2.2) from a SUMO .net.xml: lanes,
// their approach, intersection and exit lengths and the conflict matrix, all
// derived from the network's lane shapes and widths, for each junction that
// incoming lanes cross (a managed junction), each incoming lane having one
// connection through it. The run takes networks of one such junction
// (LoadSumoIntersection; network/network.hpp holds several).
#include <string>
#include <vector>

#include "intman/geometry.hpp"
#include "network/swept_area.hpp"

namespace intman {

struct SumoNetworkOptions {
  // Swept areas must overlap by more than this to conflict [m]. Absorbs the
  // rounding of coordinates in the .net.xml (netconvert writes 2-3 decimals)
  // where two areas only touch, e.g. opposite straight lanes of a one-lane road.
  double overlap_tolerance_m = 1e-3;
};

// One path through the junction, as SUMO sees it.
struct SumoLanePath {
  int id = 0;                               // paper numbering, 1-based
  std::string incoming_lane;                // SUMO lane id of the approach
  std::vector<std::string> internal_lanes;  // internal lanes crossed, in order (>= 1)
  std::vector<double> internal_lengths_m;   // their lengths [m]
  std::string outgoing_lane;                // SUMO lane id of the exit
  double approach_length_m = 0.0;           // d: incoming lane length [m]
  double intersection_length_m = 0.0;       // w: sum of internal lane lengths [m]
  double exit_length_m = 0.0;               // e: outgoing lane length [m]
  double width_m = 0.0;                     // incoming lane width [m] (not the robot's:
                                            // robots.width_m, RobotConfig)
  double speed_limit_mps = 0.0;             // lowest lane `speed` along the path: approach,
                                            // internal lanes, exit [m/s]
  double approach_bearing_rad = 0.0;        // compass bearing the robot comes from, clockwise
                                            // from north (+y) [rad, 0..2pi)
  Polyline shape;                           // internal lane shapes joined [m, network frame]
  // The lane shapes one by one, for poses along the whole path: SUMO places a
  // front at lane position p at p * (shape length / lane length) along that
  // lane's own shape, so the pieces cannot be told apart in `shape`.
  Polyline incoming_shape;                // approach lane [m, network frame]
  std::vector<Polyline> internal_shapes;  // one per internal lane, in order
  Polyline outgoing_shape;                // exit lane
};

struct SumoIntersection {
  std::string junction_id;
  Point2 centre;                    // junction position [m, network frame]
  Polyline junction_shape;          // junction outline, empty if the file has none
  std::vector<SumoLanePath> paths;  // ordered by id: paths[k].id == k + 1
  Geometry geometry;                // the same lanes as the controller consumes them
};

// Lane ids: incoming edges in clockwise order of the bearing from which they
// approach, starting at north, and within an edge by SUMO lane index. Throws
// InputError("FILE: problem") for a missing or malformed file, no or several
// candidate junctions, an incoming lane with zero or several connections, a
// reference to an unknown lane or a missing or bad attribute (a lane's speed
// limit must be a positive number). Each lane of the geometry carries its
// path's speed limit (LaneGeometry::speed_limit_mps). The one junction of
// LoadSumoJunctions(..., false); LoadNetwork (network/network.hpp) is the
// network's loader.
SumoIntersection LoadSumoIntersection(const std::string& net_xml_path,
                                      const SumoNetworkOptions& options = {});

// Every managed junction (a junction that incoming lanes cross), by junction
// id, each built and checked as LoadSumoIntersection builds its one.
// `several_junctions` false refuses more than one ("several junctions that
// incoming lanes cross ('a', 'b'); expected exactly one"), before any is built.
std::vector<SumoIntersection> LoadSumoJunctions(const std::string& net_xml_path,
                                                const SumoNetworkOptions& options,
                                                bool several_junctions);

// LoadSumoIntersection(...).geometry.
Geometry LoadSumoNetwork(const std::string& net_xml_path, const SumoNetworkOptions& options = {});

}  // namespace intman
