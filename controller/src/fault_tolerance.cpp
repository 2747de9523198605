#include "intman/fault_tolerance.hpp"

#include <algorithm>
#include <cmath>

#include "intman/stopping_distance.hpp"

namespace intman {
namespace {

constexpr double kSlack_m = 1e-9;  // rounding of the comparisons below

}  // namespace

double StoppingPoint(RobotState s, double umin_mps2) {
  return s.x + StoppingDistance(std::max(0.0, s.v), umin_mps2);
}

bool IsOffPlan(RobotState reported, RobotState planned, double umin_mps2, double threshold_m) {
  return std::abs(reported.x - planned.x) > threshold_m ||
         std::abs(StoppingPoint(reported, umin_mps2) - StoppingPoint(planned, umin_mps2)) >
             threshold_m;
}

bool WouldReverse(RobotState reported, RobotState planned, double u_mps2, double dt) {
  return std::abs(reported.v - planned.v) > 1e-9 && reported.v + u_mps2 * dt < 0.0;
}

double RearEndMargin(const RobotParams& leader, const RobotParams& follower,
                     const FaultTolerance& tolerance) {
  if (!tolerance.enabled) return 0.0;
  const double dt = tolerance.sample_period_s, brake = -follower.umin_mps2;
  const double advance = leader.vmax_mps * (1.0 + leader.umax_mps2 / brake) * dt;
  return tolerance.off_plan_threshold_m + advance + brake * dt * dt / 8.0;
}

double CrossingMargin(const RobotParams& robot, const FaultTolerance& tolerance) {
  if (!tolerance.enabled) return 0.0;
  const double dt = tolerance.sample_period_s;
  const double stop_steps = std::ceil(robot.vmax_mps / (-robot.umin_mps2 * dt) - 1e-9);
  return (2.0 + stop_steps) * dt;
}

Trajectory HoldPlan(double t, RobotState s, double umin_mps2, double dt) {
  s.v = std::max(0.0, s.v);
  // Nodes where a simulated world's clock is, n dt (a sum t + k dt drifts off
  // it and the world would brake one step too many).
  const double n0 = std::round(t / dt);
  const bool on_grid = std::abs(n0 * dt - t) <= 1e-9;
  std::vector<double> times{t};
  for (double v = s.v, k = 1; times.size() == 1 || v > 0.0; ++k) {
    v = std::max(0.0, v + std::max(umin_mps2, -v / dt) * dt);
    times.push_back(on_grid ? (n0 + k) * dt : t + k * dt);
  }
  return GridBrakingPlan(times, s, umin_mps2);
}

bool KeepsRearEnd(const Trajectory& follower, const Trajectory& leader, double gap_m,
                  double umin_mps2, double t, double dt) {
  const double end = std::max({t, follower.end_time(), leader.end_time()});
  for (double tk = t;; tk = std::min(end, tk + dt)) {
    const RobotState f = follower.At(tk), l = leader.At(tk);
    if (f.x > l.x - gap_m + kSlack_m) return false;
    if (StoppingPoint(f, umin_mps2) > StoppingPoint(l, umin_mps2) - gap_m + kSlack_m) return false;
    if (tk >= end) return f.v <= l.v + kSlack_m;  // then both at constant speed
  }
}

}  // namespace intman
