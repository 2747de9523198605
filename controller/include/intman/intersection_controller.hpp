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
  std::string junction;               // SetJunction's id (on a network: whose phase)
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

// A stretch of a lane closed during [start_s, end_s) as the controller knows
// it (from its announcement, or from when a robot found it): docs/design.md §17.4.
struct ClosedStretch {
  int lane = 0;
  double from_m = 0.0;  // lane coordinate of docs/design.md §2.1 [m]
  double to_m = 0.0;
  double start_s = 0.0;
  std::optional<double> end_s;  // none: for good
};

// What one Supervise call did (docs/design.md §17.4).
struct Supervision {
  std::vector<int> off_plan;   // robots found off their plan, each then held
  std::vector<int> held;       // robots held (the off-plan ones included)
  std::vector<int> replanned;  // robots given a new provisional plan to keep clear
  std::vector<int> released;   // held robots given a plan again (at a coordination instant)
  bool empty() const { return held.empty() && replanned.empty() && released.empty(); }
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
  // On a network, `onward` says where it goes on after this junction
  // (docs/design.md §18.2).
  void Admit(const RobotParams& params, double t_tentative, double t, RobotState state,
             std::optional<OnwardLink> onward = std::nullopt);

  // Hand-over on a network (docs/design.md §18.2, N3): a robot that left the
  // previous junction's region enters this one's at t in `state`, following
  // `plan` (its previous junction's, in this one's coordinate), which it keeps
  // as its provisional plan until the next coordination instant.
  void AdmitHandedOver(const RobotParams& params, double t_tentative, double t, RobotState state,
                       Trajectory plan, std::optional<OnwardLink> onward);
  // The robot left this junction's region at t for the next junction, which
  // plans it from now on; its followers here plan against `assumed_motion`
  // (N2), which UpdateAssumedMotion replaces when the next junction re-plans it.
  void HandOut(int id, double t, Trajectory assumed_motion);
  void UpdateAssumedMotion(int id, Trajectory assumed_motion);

  // Coordinated phase at t = offset + kT_c (Algorithm 2) on every provisional robot that
  // arrived before t. `observed` gives the world's state of a robot at t (the
  // plans start from it); robots not found there start from their plan.
  // Held robots at rest are released first (docs/design.md §17.4).
  CoordinationStats Coordinate(int k, double t,
                               const std::function<std::optional<RobotState>(int)>& observed = {});
  // The robots released by the last Coordinate.
  const Supervision& last_release() const { return last_release_; }

  // Each sample at t, before Coordinate (docs/design.md §17.4): a robot whose
  // reported state is off its plan is held (braked to a standstill from where
  // it is); every robot whose plan no longer keeps clear of a held robot, or
  // of a known closure, gets a provisional plan when it can still stop before
  // the intersection, else is held too, and so on down the lanes. Robots not
  // reported keep their plans. Nothing happens while every robot is on its
  // plan and no closure is known.
  Supervision Supervise(double t, const std::map<int, RobotState>& reported,
                        std::vector<ClosedStretch> closures);

  // A closed stretch of an approach as a stop line (docs/design.md §17.4): a
  // robot before it whose plan would take its stopping point past it by the
  // next sample is held. Called last in each step, once every plan is made.
  Supervision GuardClosedApproaches(double t, const std::map<int, RobotState>& reported);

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
                        const RobotParams& leader_params) const;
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
  RobotRecord& AddRecord(const RobotParams& params, double t_tentative, double t, RobotState state,
                         std::optional<OnwardLink> onward);
  // Problem (10) from t0 to the next coordination instant; falls back to
  // maximum braking within (9) when the solver fails.
  void PlanProvisional(RobotRecord& r, double t0, RobotState s0);
  TrajectoryProblem ProvisionalProblem(const RobotRecord& r, double t0, RobotState s0) const;
  PlanningSolvers Solvers() const;
  void CommitCoordinated(RobotRecord& r, double t0, Trajectory plan);
  void ReplacePlan(RobotRecord& r, double t0, Trajectory plan);
  // The reaction of Supervise and the release of Coordinate (supervision.cpp).
  void Hold(RobotRecord& r, double t, RobotState s, Supervision& out);
  void KeepClear(RobotRecord& r, double t, RobotState s, Supervision& out);
  void ReplaceFrom(RobotRecord& r, double t, Trajectory plan);
  void Uncross(RobotRecord& r, RobotState s);
  void Settle(double t, Supervision& out, std::vector<int>& changed);
  bool FollowsClear(const RobotRecord& f, const RobotRecord& leader, double t) const;
  Trajectory FollowedFrom(const RobotRecord& r, double t) const;
  std::optional<double> ExecutedReach(const RobotRecord& r, double x, bool strictly,
                                      double t) const;
  bool TryProvisional(RobotRecord& r, double t, RobotState s);
  bool TryExit(RobotRecord& r, double t, RobotState s);
  void Propagate(int id, double t, Supervision& out, std::vector<int>& changed);
  bool MeetsClosure(const RobotRecord& r, const ClosedStretch& c, double t, RobotState s) const;
  bool ClosedAhead(const RobotRecord& r, RobotState s) const;
  bool Blocks(const RobotRecord& r) const;
  bool WaitsForHeld(const RobotRecord& r, const PlanningWorld& world, double t) const;
  void ReplanWaiting(const std::vector<int>& waiting, double t,
                     const std::function<std::optional<RobotState>(int)>& observed);
  void RecomputeLatestExit();
  Supervision ReleaseHeld(double t, const std::function<std::optional<RobotState>(int)>& observed);
  RobotState StateOf(const RobotRecord& r, double t) const;

  const Geometry& geometry_;
  ControllerConfig config_;
  const TrajectorySolver& solver_;
  std::unique_ptr<CoordinationStrategy> owned_strategy_;  // for a policy given directly
  CoordinationStrategy& strategy_;
  std::string junction_;
  std::map<int, RobotRecord> robots_;
  std::map<int, std::vector<int>> lane_order_;  // lane -> robot ids in arrival order
  std::map<int, double> latest_exit_;           // lane -> latest planned exit time (+inf: held)
  std::vector<ClosedStretch> closures_;         // known and not over (Supervise)
  SolverCounters counters_;
  SolveObserver observer_;
  const TrajectorySolver* fallback_solver_ = nullptr;
  Supervision last_release_;
  int last_coordination_k_ = -1;  // the last phase computed (with a lead, before its instant)
};

}  // namespace intman
