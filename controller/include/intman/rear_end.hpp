#pragma once
// Rear-end safety condition (6) at one instant, for follower i behind leader j:
//   x_j - x_i >= L_j   and   x_j - x_i >= L_j + (v_i^2 - v_j^2) / (2|umin|).
// The slack is the smaller of the two margins [m]; (6) holds iff slack >= 0.
#include <algorithm>
#include <cmath>

#include "intman/robot.hpp"

namespace intman {

inline double RearEndSlack(RobotState follower, RobotState leader, double leader_length_m,
                           double umin_mps2) {
  const double gap = leader.x - follower.x - leader_length_m;
  const double braking =
      (follower.v * follower.v - leader.v * leader.v) / (2.0 * std::abs(umin_mps2));
  return std::min(gap, gap - braking);
}

}  // namespace intman
