#pragma once
// The per-robot trajectory problems of the paper (docs/design.md §4.5):
//   Problem (10), provisional phase: max ∫v dt  s.t. (2), (3), (6), (9);
//   Problem (12), coordinated phase: max ∫v dt  s.t. (2), (3), (6), x(τ) <= 0
//   (and, for a robot that goes on to the next junction of a network, (9) at
//   that junction's stop line: docs/design.md §18.2, N1).
// Decision variables are the accelerations u_k on the plan nodes; states follow
// from the exact dynamics. Objective (to MAXIMIZE), with the tie-break of docs/design.md §4.4:
//   J = (x_N - x_0) + tie_break_weight / T * ∫_{t_0}^{t_N} (x(t) - x_0) dt,
// where T = t_N - t_0 and the integral is exact for piecewise-constant u.
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "intman/robot.hpp"
#include "intman/trajectory.hpp"

namespace intman {

enum class ProblemKind { kProvisional, kCoordinated };
std::string to_string(ProblemKind kind);

// Rear-end safety (6) against a robot j ahead on the same physical lane:
//   x_j - x_i >= L_j   and   x_j - x_i >= L_j + (v_i^2 - v_j^2) / (2|umin|),
// with x_j in the follower's coordinate. It binds at the check instants inside
// [active_from_s, active_until_s] (within 1e-9 s), by default all of them. A
// leader whose lane path shares only the approach with the follower's binds
// until it has left its conflict zone, one that shares only the exit from then
// on (docs/design.md §18.6).
struct LeaderConstraint {
  Trajectory trajectory;  // the leader's plan (constant-speed extension past its end)
  double length_m = 0.0;  // L_j [m]
  double active_from_s = -std::numeric_limits<double>::infinity();  // [s]
  double active_until_s = std::numeric_limits<double>::infinity();  // [s]
  bool ActiveAt(double t) const { return t >= active_from_s - 1e-9 && t <= active_until_s + 1e-9; }
  bool BindsThroughout() const {
    return active_from_s == -std::numeric_limits<double>::infinity() &&
           active_until_s == std::numeric_limits<double>::infinity();
  }
};

struct TrajectoryProblem {
  ProblemKind kind = ProblemKind::kProvisional;
  RobotParams robot;
  RobotState start;                // state at node_times.front()
  std::vector<double> node_times;  // plan nodes t_0 < ... < t_N (see PlanNodeTimes)
  // (6) against each of these; a robot's leaders on a lane of one movement
  // are the one robot directly ahead (none: empty).
  std::vector<LeaderConstraint> leaders;
  // (9): v_k^2 <= 2|umin| (stop_line_m - x_k) at every node k >= 1
  // (provisional phase; and N1's plans (12)).
  bool stop_before_intersection = false;
  // Where (9) stops the robot: x_k + v_k^2/(2|umin|) <= stop_line_m (or its
  // grid form). 0, the intersection's own stop line; a plan (12) for a robot
  // that goes on to the next junction of a network stops before that one's
  // (docs/design.md §18.2, N1). Only with stop_before_intersection [m].
  double stop_line_m = 0.0;
  // When > 0 (the plan step h), (9) and the second inequality of (6) are imposed
  // at the nodes k >= 1 with the grid stopping distance D_h(v) of
  // stopping_distance.hpp in place of v^2/(2|umin|): x_k + D_h(v_k) <= stop_line_m and
  // x_k + D_h(v_k) <= x_j + v_j^2/(2|umin|) - L_j. This is what keeps the next
  // provisional problem feasible (recursive feasibility, paper Theorem 1) on a
  // coarse grid. Between nodes (6) keeps its continuous form.
  double grid_stopping_step_s = 0.0;
  // Minimum wait τ of (12): x(τ) <= 0, imposed exactly at τ inside its step.
  // Ignored when τ <= t_0; a τ > t_N makes the robot unable to cross.
  std::optional<double> min_wait_time;
  // (6) is imposed at every node and, when > 0, also at every multiple of this
  // interval inside the horizon (the simulation step), so that it holds at every
  // instant a backend or checker samples. [s]
  double rear_end_check_interval_s = 0.0;
  // Terminal speed bound v_N <= this [m/s]. Set when the leader's plan has ended
  // by t_N: both then continue at constant speed, and a follower no faster than
  // its leader keeps (6) for ever after the horizon.
  std::optional<double> terminal_speed_max_mps;
  // Further instants at which (6) is imposed (a solver's constraint generation
  // adds the ones its relaxed plans violate) [s].
  std::vector<double> extra_rear_end_check_times;
  // Constraints are tightened by this much inside the solver so that the plan
  // rebuilt by exact forward simulation still meets them untightened. [m]
  double safety_margin_m = 1e-7;
  double tie_break_weight = 1e-3;

  // Throws std::invalid_argument describing the first inconsistency.
  void Validate() const;
  int num_steps() const { return static_cast<int>(node_times.size()) - 1; }
  double horizon_s() const { return node_times.back() - node_times.front(); }
};

// Times at which (6) is imposed: every node after t_0, every multiple of
// rear_end_check_interval_s in (t_0, t_N] and the extra instants inside it,
// sorted, duplicates (within 1e-9) removed.
std::vector<double> RearEndCheckTimes(const TrajectoryProblem& problem);
// The same into `times`, in storage kept from call to call: no allocation
// once `times` and `scratch` have seen as many instants (docs/design.md §6.2).
struct CheckTimeScratch {
  std::vector<double> multiples, extra, merged;
};
void RearEndCheckTimes(const TrajectoryProblem& problem, CheckTimeScratch& scratch,
                       std::vector<double>& times);

// The objective J above, evaluated on a trajectory over the problem's nodes.
double PlanObjective(const TrajectoryProblem& problem, const Trajectory& trajectory);

// Upper envelope, at a time t in the horizon, of every plan that meets the
// bounds (3) and the minimum wait x(τ) <= 0 of (12), found without solving:
//   v(t) <= v_max: the speed is linear between nodes, within (3) at them, and
//     grows at most at rate umax;
//   x(t) <= x_max: the distance those speeds cover, and x(t) <= x(τ) <= 0 for
//     t <= τ (x never decreases) or x(τ) plus the distance from τ for t > τ;
//   x(t) + v(t)^2 / (2|umin|) <= stop_max: that stopping point never moves
//     back (u >= umin, v >= 0), so for t <= τ it is at most v_max(τ)^2 / (2|umin|).
// A row of (6) or (9) that the envelope already meets is implied by the
// problem's other constraints: ipm leaves it out (the feasible set is the same).
struct ReachEnvelope {
  double x_max = 0.0;     // [m]
  double v_max = 0.0;     // [m/s]
  double stop_max = 0.0;  // [m]
};
// The envelope prepared once for a problem and evaluated at many times
// (ipm checks each row of (6) and (9) against it).
class UpperEnvelope {
 public:
  explicit UpperEnvelope(const TrajectoryProblem& problem);
  ReachEnvelope At(double t) const;

 private:
  double t0_, x0_, v0_, vcap_, umax_, to_stop_;
  bool waits_;          // (12) with its minimum wait inside the horizon
  double tau_, v_tau_;  // τ (clipped to t_N) and v_max(τ)
  double VMaxAt(double t) const;
};
ReachEnvelope UpperEnvelopeAt(const TrajectoryProblem& problem, double t);

// An upper bound on x(t_N) over every plan that meets the bounds (3), the
// minimum wait and the first inequality of (6) at t_N: min(envelope x_max(t_N),
// x_j(t_N) - L_j). The controller skips the solve of a robot that this bound
// already keeps from leaving the intersection by t_N.
double ReachBound(const TrajectoryProblem& problem);

// Worst violation of every constraint of the problem by a trajectory on its nodes
// (0 when all hold). Evaluated independently of any solver, untightened.
struct ConstraintViolation {
  double dynamics = 0.0;   // |x, v| mismatch with the exact dynamics [m, m/s]
  double bounds = 0.0;     // (3) [m/s or m/s^2]
  double rear_end = 0.0;   // (6) [m]
  double stop_line = 0.0;  // (9) [m^2/s^2]
  double min_wait = 0.0;   // x(τ) <= 0 [m]
  double initial_state = 0.0;
  double max() const;
  std::string Describe() const;  // names the worst one, e.g. "rear-end (6) by 3.2e-05 m"
};
ConstraintViolation EvaluateConstraints(const TrajectoryProblem& problem,
                                        const Trajectory& trajectory);
// The same, in storage kept from call to call (the check instants of (6) and
// both robots' states there).
struct EvaluationScratch {
  CheckTimeScratch check;
  std::vector<double> times;
  std::vector<RobotState> mine, lead;
};
ConstraintViolation EvaluateConstraints(const TrajectoryProblem& problem,
                                        const Trajectory& trajectory, EvaluationScratch& scratch);

}  // namespace intman
