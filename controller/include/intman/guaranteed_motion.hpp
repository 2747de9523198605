#pragma once
// The least a robot is sure to move (docs/design.md §18.2): its plan until the
// next instant at which another controller may replace it, then braking at its
// own bound u_min to a standstill. Every plan that robot can follow from then
// on meets (3), so its acceleration is never below u_min and its speed never
// below 0: its position and speed never fall below this trajectory's. (6) is
// increasing in the leader's position and speed, so a follower that keeps (6)
// against this trajectory keeps it against whatever the leader is given
// after that instant. That is how a follower planned by one junction stays
// safe behind a leader that the next junction re-plans (chained regions).
#include "intman/trajectory.hpp"

namespace intman {

// `plan` up to t_replan (its start, if t_replan is earlier), then u = u_min
// until v = 0, then standing (the constant-speed extension past the end, at
// v = 0); `plan` itself for t_replan = +inf (never replaced). `umin_mps2` < 0
// is the robot's braking bound (std::invalid_argument otherwise).
Trajectory GuaranteedMotion(const Trajectory& plan, double t_replan, double umin_mps2);

}  // namespace intman
