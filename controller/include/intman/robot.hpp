#pragma once
// Robot parameters and longitudinal state (docs/design.md §2.5). x is the position of the
// robot's front along its lane: -d(l) at RoI entry, 0 at intersection entry.
namespace intman {

struct RobotParams {
  int id = 0;               // unique robot id in a stream
  int lane = 0;             // lane id (Geometry)
  double length_m = 0.75;   // L_i [m]
  double vmax_mps = 1.5;    // upper speed bound [m/s]
  double umin_mps2 = -2.0;  // braking bound, < 0 [m/s^2]
  double umax_mps2 = 2.0;   // acceleration bound, > 0 [m/s^2]
  double priority = 1.0;    // r_i > 0
};

struct RobotState {
  double x = 0.0;  // front position along the lane [m]
  double v = 0.0;  // speed along the lane [m/s]
};

}  // namespace intman
