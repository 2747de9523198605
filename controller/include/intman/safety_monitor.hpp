#pragma once
// Online safety checks of the controller, sample by sample: no footprint
// overlap and (6) between consecutive robots of a lane, (4) between robots of
// conflicting lanes, bounds (3). Counted into the run summary. The tests verify
// runs with an independent checker (tools/safety_checker) as well.
#include <string>
#include <vector>

#include "intman/geometry.hpp"
#include "intman/robot.hpp"

namespace intman {

struct MonitoredRobot {
  RobotParams params;
  RobotState state;
  double u = 0.0;  // acceleration being applied [m/s^2]
};

struct SafetyCounts {
  int overlap = 0;
  int rear_end = 0;
  int intersection = 0;
  int bounds = 0;
  int total() const { return overlap + rear_end + intersection + bounds; }
  std::string first_violation;  // a readable line describing the first one
};

class SafetyMonitor {
 public:
  explicit SafetyMonitor(const Geometry& geometry, double tolerance = 1e-9)
      : geometry_(geometry), tol_(tolerance) {}
  // Worlds whose robots track their plans within b (paper §VI): the geometry
  // plans with L̂ = L + 2b (each conflict zone b longer at either end, (6)
  // with 2b more), and measured states are judged with L, so that a robot b
  // off its plan is not counted unsafe.
  void SetTrackingBound(double b_m) { b_ = b_m; }
  // Robots must be given with the lane order of arrival (leader before follower).
  void Check(double t, const std::vector<MonitoredRobot>& robots);
  const SafetyCounts& counts() const { return counts_; }

 private:
  void Note(int& counter, const std::string& what);
  const Geometry& geometry_;
  double tol_;
  double b_ = 0.0;
  SafetyCounts counts_;
};

}  // namespace intman
