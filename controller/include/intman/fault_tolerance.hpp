#pragma once
// A robot off its plan and the safe reaction (docs/design.md §17.4): when a
// robot is off its plan, how far, the margins that keep every other robot
// able to avoid it whatever it does next (short of braking harder than its
// bound), and the plan that holds a robot. The controller's reaction itself
// is IntersectionController::Supervise.
#include <optional>
#include <vector>

#include "intman/robot.hpp"
#include "intman/trajectory.hpp"

namespace intman {

struct FaultTolerance {
  // Plans keep the rear-end and crossing margins below, so that a robot that
  // stops (a stall) or falls behind its plan (a lag) never causes a
  // collision; off, the paper's plans, in which such a fault is outside the
  // design (docs/design.md §17.4). Detection and the reaction work either way.
  bool enabled = false;
  double sample_period_s = 0.1;  // dt: how often the world is sampled, the detection delay [s]
  // b + tolerance: a robot whose position or stopping point is farther than
  // this from its plan's is off its plan [m].
  double off_plan_threshold_m = 1e-6;
};

// x + v^2/(2|umin|): where the robot stops when it brakes at umin now [m].
double StoppingPoint(RobotState s, double umin_mps2);

// Off its plan: |x - x_plan| or the gap between the stopping points beyond the
// threshold (the stopping point catches a wrong speed a step before the
// position shows it).
bool IsOffPlan(RobotState reported, RobotState planned, double umin_mps2, double threshold_m);

// A robot a hair off its plan (a fault left it within the threshold, but
// not on the plan to rounding) that its plan's u would make reverse in the
// next sample: off its plan too, held where it is.
bool WouldReverse(RobotState reported, RobotState planned, double u_mps2, double dt);

// The extra gap in (6) [m]: the threshold, the advance of a leader's planned
// stopping point over one sample (what the follower may have used of it before
// the leader is seen off its plan), and the rounding of braking to the
// sample grid: b + tol + vmax_l (1 + umax_l/|umin_f|) dt + |umin_f| dt^2 / 8.
double RearEndMargin(const RobotParams& leader, const RobotParams& follower,
                     const FaultTolerance& tolerance);

// The extra wait after the latest conflicting exit τ of (12) [s]: x(τ + this)
// <= 0 keeps the robot able to stop before the intersection on the sample grid
// at every sample up to two after τ, 2 dt + ceil(vmax / (|umin| dt)) dt.
double CrossingMargin(const RobotParams& robot, const FaultTolerance& tolerance);

// Braking on the sample grid u = max(umin, -v/dt) from s at t to a standstill,
// then standing: the plan of a held robot (the fastest stop a world sampled
// every dt can make; it stops at x + D_dt(v), stopping_distance.hpp).
Trajectory HoldPlan(double t, RobotState s, double umin_mps2, double dt);

// Whether the follower's plan keeps (6), gap_m being L_j plus clearances,
// against the leader's plan from t on: at every sample to the later end of
// the two, and after (constant speeds) by speed.
bool KeepsRearEnd(const Trajectory& follower, const Trajectory& leader, double gap_m,
                  double umin_mps2, double t, double dt);

}  // namespace intman
