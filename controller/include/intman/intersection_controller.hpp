#pragma once
// The overall framework (paper Algorithm 1) with sequential optimization
// (Algorithm 2, with Remark 2's re-provisioning). It owns the robots' plans and
// knows nothing of the world: a run loop admits robots, calls Coordinate() at
// every kT_c, and makes the world follow PlanOf(id).
#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "intman/geometry.hpp"
#include "intman/precedence_policy.hpp"
#include "intman/robot.hpp"
#include "intman/trajectory.hpp"
#include "intman/trajectory_problem.hpp"
#include "intman/trajectory_solver.hpp"

namespace intman {

enum class Phase { kProvisional, kCoordinated };
std::string to_string(Phase phase);

struct ControllerConfig {
  double plan_step_s = 1.0;            // h: plan grid [s]
  double coordination_period_s = 6.0;  // T_c [s]
  double horizon_s = 60.0;             // T_h of problem (12) [s]
  // (6) is also imposed at every multiple of this inside a plan (the
  // simulation step), so that it holds at every sampled instant; 0: nodes only.
  double rear_end_check_interval_s = 0.1;
  // FCFS extends its horizon by T_h up to this many times until the robot crosses.
  int fcfs_max_horizon_multiples = 10;
  double safety_margin_m = 1e-7;
  double tie_break_weight = 1e-3;
  void Validate() const;  // throws std::invalid_argument
};

// Everything the controller knows about one robot.
struct RobotRecord {
  RobotParams params;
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
  // State at any time t >= t_arrival from the executed plans (constant-speed
  // extension past the last one).
  RobotState StateAt(double t) const;
};

struct CoordinationStats {
  int k = 0;
  double t = 0.0;
  int n_provisional = 0;      // |V_p(k)|
  int n_scheduled = 0;        // robots that entered the coordinated phase
  int n_deferred = 0;         // robots given a new provisional phase (Remark 2)
  double precedence_s = 0.0;  // wall time of the policy [s]
  double solve_s = 0.0;       // wall time of all trajectory solves [s]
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

class IntersectionController {
 public:
  IntersectionController(const Geometry& geometry, ControllerConfig config,
                         const TrajectorySolver& solver, PrecedencePolicy& policy);

  // A robot enters the RoI at time t in `state` (x = -d(lane)). Gives it a
  // provisional plan to the next coordination instant (or, for FCFS, a
  // coordinated plan). Robot ids must be unique.
  void Admit(const RobotParams& params, double t_tentative, double t, RobotState state);

  // Coordinated phase at t = kT_c (Algorithm 2) on every provisional robot that
  // arrived before t. `observed` gives the world's state of a robot at t (the
  // plans start from it); robots not found there start from their plan.
  CoordinationStats Coordinate(int k, double t,
                               const std::function<std::optional<RobotState>(int)>& observed = {});

  const RobotRecord& robot(int id) const { return robots_.at(id); }
  const std::map<int, RobotRecord>& robots() const { return robots_; }
  // Admission test of a robot entering at time t in `entry` behind a leader in
  // state `leader`: the rear-end condition (6) with the follower's stopping
  // distance on its plan grid; admit when >= 0 [m].
  double AdmissionSlack(const RobotParams& params, double t, RobotState entry, RobotState leader,
                        double leader_length_m) const;
  // Last robot admitted on a lane (the leader of the next arrival), if any.
  std::optional<int> LastOnLane(int lane) const;
  const SolverCounters& counters() const { return counters_; }
  // Called after every trajectory solve, e.g. to save problem instances.
  using SolveObserver = std::function<void(const TrajectoryProblem&, const SolveResult&)>;
  void SetSolveObserver(SolveObserver observer) { observer_ = std::move(observer); }
  // A second solver (e.g. Ipopt behind ipm) that retries every problem the
  // solver fails on (kFailed or kNumericalError, not a proven kInfeasible)
  // before the robot falls back or is deferred; its plan is used when it is
  // optimal. Null: no retry. The solver must outlive the controller.
  void SetFallbackSolver(const TrajectorySolver* solver) { fallback_solver_ = solver; }
  const ControllerConfig& config() const { return config_; }
  const Geometry& geometry() const { return geometry_; }
  const PrecedencePolicy& policy() const { return policy_; }

 private:
  TrajectoryProblem BaseProblem(const RobotRecord& r, RobotState s0) const;
  // Problem (10) from t0 to the next coordination instant; falls back to
  // maximum braking within (9) when the solver fails.
  void PlanProvisional(RobotRecord& r, double t0, RobotState s0);
  // Problem (12) from t0 over `horizon`; returns the plan if the robot exits
  // the intersection within it.
  std::optional<Trajectory> PlanCoordinated(const RobotRecord& r, double t0, RobotState s0,
                                            double horizon);
  void CommitCoordinated(RobotRecord& r, double t0, Trajectory plan);
  void ReplacePlan(RobotRecord& r, double t0, Trajectory plan);
  double MinimumWait(int lane) const;  // τ: latest planned exit on conflicting lanes
  SolveResult RunSolver(const TrajectoryProblem& problem);

  const Geometry& geometry_;
  ControllerConfig config_;
  const TrajectorySolver& solver_;
  PrecedencePolicy& policy_;
  std::map<int, RobotRecord> robots_;
  std::map<int, std::vector<int>> lane_order_;  // lane -> robot ids in arrival order
  std::map<int, double> latest_exit_;           // lane -> latest planned exit time
  SolverCounters counters_;
  SolveObserver observer_;
  const TrajectorySolver* fallback_solver_ = nullptr;
  // Why the last PlanCoordinated returned no plan (a cause of SolverCounters).
  std::string refusal_;
};

}  // namespace intman
