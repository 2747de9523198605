#pragma once
// What the renderer reads of a run directory (docs/design.md §10), besides the
// trajectories it streams: the network the run used (network.net.xml, which
// every run copies there, so a run renders after it has been moved), the
// controller's lanes (geometry.json), the robots (robots.csv) and the run's
// settings (summary.json) and, where the run has them, its faults (faults.csv).
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "network/lane_path_shape.hpp"
#include "network/sumo_network.hpp"

namespace intman {

struct SceneLane {
  int id = 0;
  LanePathShape shape;                 // in the path's own coordinate
  double zone_entry_offset_m = 0.0;    // a: controller x = path x + a [m]
  double approach_length_m = 0.0;      // controller d [m]
  double intersection_length_m = 0.0;  // controller w (the padded zone) [m]
  double exit_length_m = 0.0;          // controller e [m]
  double width_m = 0.0;
  std::vector<int> conflicts;
};

struct SceneRobot {
  int id = 0, lane = 0;
  double priority = 1.0;  // a number (scenarios may give 2.5)
  double length_m = 0.0, width_m = 0.0;
  std::optional<double> t_enter, t_exit;  // intersection entry, RoI exit [s]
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
  SumoIntersection net;
  std::map<int, SceneLane> lanes;
  std::map<int, SceneRobot> robots;
  std::string scenario, policy, backend;
  double coordination_period_s = 0.0;
  double sim_step_s = 0.0;
  double end_time_s = 0.0;         // the run's last step [s]
  std::vector<SceneFault> faults;  // empty without faults.csv
};

// Throws InputError (one line naming the file and the problem) when a file is
// missing or malformed (faults.csv may be missing: a run without faults).
RunScene LoadRunScene(const std::filesystem::path& run_dir);

}  // namespace intman
