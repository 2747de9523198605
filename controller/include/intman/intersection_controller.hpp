#pragma once
// The overall framework (paper Algorithm 1) with sequential optimization
// (Algorithm 2, with Remark 2's re-provisioning). It owns the robots' plans and
// knows nothing of the world: a run loop admits robots, calls Coordinate() at
// every kT_c, and makes the world follow PlanOf(id).
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "intman/coordination_state.hpp"
#include "intman/coordination_strategy.hpp"
#include "intman/geometry.hpp"
#include "intman/precedence_policy.hpp"
#include "intman/robot.hpp"
#include "intman/sequential_optimizer.hpp"
#include "intman/trajectory.hpp"
#include "intman/trajectory_problem.hpp"
#include "intman/trajectory_solver.hpp"

namespace intman {

struct CoordinationStats {
  int k = 0;
  double t = 0.0;
  int n_provisional = 0;              // |V_p(k)|
  int n_scheduled = 0;                // robots that entered the coordinated phase
  int n_deferred = 0;                 // robots given a new provisional phase (Remark 2)
  double precedence_s = 0.0;          // wall time of the policy (the strategy's decision) [s]
  double objective = 0.0;             // Σ J of the robots scheduled [m]
  std::optional<double> upper_bound;  // the strategy's bound on Σ J over V_p, if any [m]
  double solve_s = 0.0;               // wall time of all trajectory solves [s]
  int orders_evaluated = 0;           // by a strategy that searches orders (bestseq)
  bool search_capped = false;         // its search stopped at its cap
};

class IntersectionController {
 public:
  // The strategy decides each coordinated phase (coordination_strategy.hpp);
  // a precedence policy is the strategy of its indices. Both must outlive the
  // controller.
  IntersectionController(const Geometry& geometry, ControllerConfig config,
                         const TrajectorySolver& solver, CoordinationStrategy& strategy);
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

  // The id of the junction it manages, which each robot admitted after
  // carries in its record (none by default).
  void SetJunction(std::string junction) { junction_ = std::move(junction); }
  const std::string& junction() const { return junction_; }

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
  using SolveObserver = intman::SolveObserver;
  void SetSolveObserver(SolveObserver observer) { observer_ = std::move(observer); }
  // A second solver (e.g. Ipopt behind ipm) that retries every problem the
  // solver fails on (kFailed or kNumericalError, not a proven kInfeasible)
  // before the robot falls back or is deferred; its plan is used when it is
  // optimal. Null: no retry. The solver must outlive the controller.
  void SetFallbackSolver(const TrajectorySolver* solver) { fallback_solver_ = solver; }
  // Algorithm 2 and problem (12) (sequential_optimizer.hpp) on the
  // controller's solvers, and its state to evaluate crossing orders against
  // (valid until the next Admit or Coordinate): for policies that try orders.
  SequentialOptimizer Optimizer() const;
  PlanningWorld World() const;
  const ControllerConfig& config() const { return config_; }
  const Geometry& geometry() const { return geometry_; }
  const CoordinationStrategy& strategy() const { return strategy_; }

 private:
  // Problem (10) from t0 to the next coordination instant; falls back to
  // maximum braking within (9) when the solver fails.
  void PlanProvisional(RobotRecord& r, double t0, RobotState s0);
  void CommitCoordinated(RobotRecord& r, double t0, Trajectory plan);
  void ReplacePlan(RobotRecord& r, double t0, Trajectory plan);

  const Geometry& geometry_;
  ControllerConfig config_;
  const TrajectorySolver& solver_;
  std::unique_ptr<CoordinationStrategy> owned_strategy_;  // for a policy given directly
  CoordinationStrategy& strategy_;
  std::string junction_;
  std::map<int, RobotRecord> robots_;
  std::map<int, std::vector<int>> lane_order_;  // lane -> robot ids in arrival order
  std::map<int, double> latest_exit_;           // lane -> latest planned exit time
  SolverCounters counters_;
  SolveObserver observer_;
  const TrajectorySolver* fallback_solver_ = nullptr;
};

}  // namespace intman
