#pragma once
// What the renderer reads of a run directory (docs/design.md §10), besides the
// trajectories it streams: the network the run used (network.net.xml, which
// every run copies there, so a run renders after it has been moved), the
// controller's lanes (geometry.json), the robots (robots.csv) and the run's
// settings (summary.json) and, where the run has them, its faults (faults.csv).
// A run on a network of junctions (junctions.json, docs/design.md §18.4) is
// one scene of every junction's lanes, each robot with its legs (legs.csv);
// JunctionScene takes one junction of it as a scene of its own.
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "network/lane_path_shape.hpp"
#include "network/sumo_network.hpp"

namespace intman {

struct SceneLane {
  int id = 0;                          // the scene's (one junction: the lane path's own id)
  std::string junction;                // its junction's id
  int path = 0;                        // its lane path's id at that junction
  LanePathShape shape;                 // in the path's own coordinate
  double zone_entry_offset_m = 0.0;    // a: controller x = path x + a [m]
  double approach_length_m = 0.0;      // controller d [m]
  double intersection_length_m = 0.0;  // controller w (the padded zone) [m]
  double exit_length_m = 0.0;          // controller e [m]
  double width_m = 0.0;
  std::vector<int> conflicts;  // scene lane ids
};

// One crossing of a junction by a robot of a network run (legs.csv).
struct SceneLeg {
  int lane = 0;  // scene lane id
  std::optional<double> t_enter, t_exit;
};

struct SceneRobot {
  int id = 0, lane = 0;
  double priority = 1.0;  // a number (scenarios may give 2.5)
  double length_m = 0.0, width_m = 0.0;
  std::optional<double> t_enter, t_exit;  // intersection entry, RoI exit [s]
  std::vector<SceneLeg> legs;             // on a network: every junction it crossed
};

struct SceneJunction {
  std::string id;
  std::vector<Point2> shape;  // the junction's polygon (SUMO's)
};

// A robot with its front at x occupies the (padded) intersection of its lane:
// from the front at 0 to the back at w.
inline bool InsideIntersection(const SceneLane& lane, const SceneRobot& robot, double x) {
  return x > 0 && x - robot.length_m < lane.intersection_length_m;
}

// A fault of faults.csv (docs/design.md §17.3), as the frames draw it.
enum class SceneFaultKind { kStall, kLag, kClosure };

// A closed stretch of a lane, in the controller's lane coordinate (docs/design.md §2.1).
struct ClosedStretch {
  int lane = 0;
  double from_m = 0.0, to_m = 0.0;
};

struct SceneFault {
  int id = 0;
  SceneFaultKind kind = SceneFaultKind::kStall;
  std::optional<int> robot;           // a stall's or lag's, once known
  std::vector<ClosedStretch> region;  // a closure's
  // When it took effect (nullopt: never), ended (nullopt: for good) and, for
  // a closure, became known [s].
  std::optional<double> t_begin, t_end, t_known;
  bool announced = false;
  // In effect at t: t in [t_begin, t_end).
  bool ActiveAt(double t) const { return t_begin && *t_begin <= t && (!t_end || t < *t_end); }
  // A closure known at t that has not begun yet (an announced one).
  bool AnnouncedAt(double t) const {
    return t_known && *t_known <= t && (!t_begin || t < *t_begin);
  }
};

struct RunScene {
  std::filesystem::path dir;
  std::vector<SceneJunction> junctions;  // one, or a network's every managed junction
  std::map<int, SceneLane> lanes;
  // A network's rows name their junction: the scene lane of (junction, lane
  // path); empty on one junction, whose rows' lanes are the scene's.
  std::map<std::pair<std::string, int>, int> lane_of;
  std::string focus;  // JunctionScene's junction
  std::map<int, SceneRobot> robots;
  std::string scenario, policy, backend;
  double coordination_period_s = 0.0;  // 0: no instants shared by the whole scene
  double sim_step_s = 0.0;
  double end_time_s = 0.0;         // the run's last step [s]
  std::vector<SceneFault> faults;  // empty without faults.csv
};

// Throws InputError (one line naming the file and the problem) when a file is
// missing or malformed (faults.csv may be missing: a run without faults).
RunScene LoadRunScene(const std::filesystem::path& run_dir);

// The scene lane of a trajectory row's (junction, lane), or nullopt where it
// is not in the scene.
std::optional<int> SceneLaneOf(const RunScene& scene, const std::string& junction, int lane);

// The robot's planned entry into the intersection of scene lane `lane`.
std::optional<double> EnterTimeOn(const SceneRobot& robot, int lane);

// One junction of a run as a scene of its own: its lanes by their lane path
// ids, the robots that crossed it with their leg there, and rows of other
// junctions left out. Throws InputError naming the junctions the run has.
RunScene JunctionScene(const RunScene& scene, const std::string& junction);

}  // namespace intman
