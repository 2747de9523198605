#pragma once
// What the controller knows and how it is configured: its parameters, the
// record of each robot, and the tally of its trajectory solves. Shared by
// IntersectionController (which owns them) and SequentialOptimizer (which
// reads them).
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "intman/fault_tolerance.hpp"
#include "intman/robot.hpp"
#include "intman/trajectory.hpp"

namespace intman {

enum class Phase { kProvisional, kCoordinated };
std::string to_string(Phase phase);

struct ControllerConfig {
  double plan_step_s = 1.0;            // h: plan grid [s]
  double coordination_period_s = 6.0;  // T_c [s]
  // The instants of the coordinated phase are offset + kT_c: a junction of a
  // network may coordinate out of phase with the others; in [0, T_c), a
  // multiple of h (docs/design.md §18.2). One junction coordinates at kT_c.
  double coordination_offset_s = 0.0;
  double horizon_s = 60.0;  // T_h of problem (12) [s]
  // (6) is also imposed at every multiple of this inside a plan (the
  // simulation step), so that it holds at every sampled instant; 0: nodes only.
  double rear_end_check_interval_s = 0.1;
  // FCFS extends its horizon by T_h up to this many times until the robot crosses.
  int fcfs_max_horizon_multiples = 10;
  double safety_margin_m = 1e-7;
  double tie_break_weight = 1e-3;
  FaultTolerance fault_tolerance;  // docs/design.md §17.4
  void Validate() const;           // throws std::invalid_argument
};

// Where a robot goes on from this junction to the next of a network
// (docs/design.md §18.2), in this junction's coordinate: its plans (12) keep
// (9) at the next junction's stop line (N1), reach the end of this
// junction's region in time for the next one to re-plan it, and its
// followers plan against its plan only until the next junction may replace
// it, then against braking (N2, guaranteed_motion.hpp).
struct OnwardLink {
  double next_stop_line_m = 0.0;  // Δ: the next junction's stop line [m]
  double region_end_m = 0.0;      // the split w + L, where it is handed over [m]
  // The next junction's coordination instants, offset + n * period [s]: a
  // plan (12) reaches region_end_m one period before it ends (N1), so that
  // one of them comes after its hand-over and before its end, whatever the
  // offset.
  double next_period_s = 0.0;
  double next_offset_s = 0.0;
};

// Everything the controller knows about one robot.
struct RobotRecord {
  RobotParams params;
  std::string junction;  // the junction whose controller keeps it (SetJunction)
  double t_tentative = 0.0;
  double t_arrival = 0.0;  // t^A: admission into the RoI [s]
  RobotState arrival_state;
  std::optional<int> leader;  // robot directly ahead on its lane at arrival
  Phase phase = Phase::kProvisional;
  Trajectory plan;                  // the plan being executed, from plan.start_time()
  std::vector<Trajectory> history;  // earlier plans, each cut where it was replaced
  std::optional<double> t_coord;    // start of the coordinated phase
  std::optional<double> t_enter;    // planned intersection entry (coordinated plan)
  std::optional<double> t_exit;     // planned intersection exit (rear leaves)
  int provisional_phases = 0;
  int fallbacks = 0;  // plans replaced by the safe fallback
  // Deferrals (Remark 2) since its last coordinated attempt succeeded, in a
  // row, and how many of them had each cause (see SolverCounters).
  int deferral_streak = 0;
  std::map<std::string, int> deferral_streak_causes;
  // Held (docs/design.md §17.4): braking to a standstill and standing, its
  // future unknown (it was off its plan) or kept clear of one that is, until
  // a coordination instant releases it; and how many times it was.
  bool held = false;
  int holds = 0;
  // Re-planned or held by the reaction at least once; and, while held, the
  // entry it was scheduled for when it was (none: it was not coordinated).
  bool reacted = false;
  std::optional<double> scheduled_entry;
  // The last time it was found off its plan, and where the world saw its
  // front then: its executed plans had it farther on than it was.
  double found_off_plan_s = -std::numeric_limits<double>::infinity();
  double found_off_plan_x = -std::numeric_limits<double>::infinity();
  // State at any time t >= t_arrival from the executed plans (constant-speed
  // extension past the last one).
  RobotState StateAt(double t) const;
  // On a network (docs/design.md §18.2): where it goes on after this
  // junction, and, once it has been handed to that junction (N3), when, and
  // the motion this junction's robots behind it plan against from then on
  // (its new junction's plan in this one's coordinate, floored by N2). A
  // handed-over robot is no longer planned here; `plan` then is the one it
  // left with.
  std::optional<OnwardLink> onward;
  std::optional<double> handed_over_s;
  Trajectory assumed_motion;
};

struct SolverCounters {
  int solves = 0;
  int skipped = 0;           // coordinated problems not solved: ReachBound rules the robot out
  int failures = 0;          // solver returned no usable plan (kFailed)
  int infeasible = 0;        // solver reported infeasibility
  int fallbacks = 0;         // times a robot was given the safe fallback plan
  int unsafe_fallbacks = 0;  // fallback plans that themselves violated a constraint
  double solve_time_s = 0.0;
  std::string first_failure;  // the solver's message for the first kFailed
  // The second opinion (SetFallbackSolver) on the problems the solver failed
  // on: retries, retries that gave the plan used, retries that proved the
  // problem infeasible, and their time.
  int fallback_solver_solves = 0;
  int fallback_solver_successes = 0;
  int fallback_solver_infeasible = 0;
  double fallback_solver_time_s = 0.0;
  // Liveness: the most consecutive deferrals of one robot (the first robot to
  // reach that many), and their causes: "horizon" (τ or the exit lies beyond
  // the horizon), "reach_bound" (ReachBound refused it without a solve),
  // "solver_failure" (both solvers failed), "infeasible" (the solver proved
  // it), "queued" (not tried: Algorithm 2 stopped at a robot before it).
  int max_deferral_streak = 0;
  int max_deferral_streak_robot = -1;
  std::map<std::string, int> max_deferral_streak_causes;
};

// Adds the solve counts of `more` (solves, skipped, failures, infeasible, the
// fallback solver's, and their times) to `into`; the first failure stays the
// earliest. The rest of `more` describes a controller, not a set of solves.
void AccumulateSolves(SolverCounters& into, const SolverCounters& more);

}  // namespace intman
