#pragma once
// Sequential optimization (paper Algorithm 2): the robots of V_p(k) solve
// problem (12) one after the other in a crossing order, each against the plans
// of those before it (its leader's plan in (6), the planned exits of the
// conflicting lanes in τ), until one cannot cross; it and every robot after it
// are deferred (Remark 2 gives them a new provisional phase). Evaluate() does
// this against the controller's state without changing it, so that a policy
// can try crossing orders before the controller commits one.
#include <cstddef>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "intman/coordination_state.hpp"
#include "intman/geometry.hpp"
#include "intman/precedence_policy.hpp"
#include "intman/trajectory.hpp"
#include "intman/trajectory_problem.hpp"
#include "intman/trajectory_solver.hpp"

namespace intman {

// Called after every trajectory solve, e.g. to save problem instances.
using SolveObserver = std::function<void(const TrajectoryProblem&, const SolveResult&)>;

// The solvers that plan: the solver, a second one (e.g. Ipopt behind ipm)
// that retries every problem the first fails on (kFailed or kNumericalError,
// not a proven kInfeasible), and an observer of every solve. Not owned.
struct PlanningSolvers {
  const TrajectorySolver* solver = nullptr;
  const TrajectorySolver* fallback = nullptr;  // null: no retry
  const SolveObserver* observer = nullptr;     // null: none
};

// Solves `problem`, with the second opinion when the solver fails; counts both
// solvers' outcomes in `tally`. The fallback's plan is used when it is optimal.
SolveResult SolveWithSecondOpinion(const TrajectoryProblem& problem, const PlanningSolvers& solvers,
                                   SolverCounters& tally);

// What problems (10) and (12) of a robot share: its start s0, the controller's
// parameters, and (6) behind its leader's plan, with the lane's footprint
// clearance on top of the leader's length (geometry.hpp). Null leader: none.
TrajectoryProblem RobotProblem(const Geometry& geometry, const ControllerConfig& config,
                               const RobotParams& robot, RobotState s0, const RobotParams* leader,
                               const Trajectory* leader_plan);

// The first coordination instant of the junction a robot is handed to at or
// after its planned hand-over (where `plan` reaches onward.region_end_m; one
// within 1e-9 s of an instant counts as before it), and not before t0: until
// then no controller but this one may replace the plan (docs/design.md §18.2,
// N2). +inf when the plan never gets there.
double OnwardReplanInstant(const Trajectory& plan, const OnwardLink& onward, double t0);

// The motion of `leader` that a robot behind it plans against from t0, given
// `plan`, the plan the leader follows (docs/design.md §18.2, N2): `plan` for
// a robot that stays in this junction's region; for one that goes on, `plan`
// until OnwardReplanInstant, then braking at its u_min (GuaranteedMotion);
// for one handed over already, its assumed motion. The result is `plan`
// itself or `floored`, which holds it.
const Trajectory& LeaderMotion(const RobotRecord& leader, const Trajectory& plan, double t0,
                               Trajectory& floored);

// Whether a plan (12) of robot r that ends at t_end meets N1's reach and N4:
// a robot that goes on reaches its region's end one period of the next
// junction before t_end, so that it is handed over and re-planned before its
// plan ends, and it does not come to rest inside the zone (0 < x <
// zone_exit_m) on the way, where a queue from the next junction would hold it
// (docs/design.md §18.2). True for a robot that does not go on.
bool MeetsOnwardReach(const RobotRecord& r, const Trajectory& plan, double t_end,
                      double zone_exit_m);

// What Algorithm 2 plans against: every robot's record (its current plan) and
// the latest planned exit of each lane.
struct PlanningWorld {
  const std::map<int, RobotRecord>* robots = nullptr;
  std::map<int, double> latest_exit;  // lane -> latest planned exit [s]; +inf: held there
  // lane -> the end of a known closure of its zone or exit (+inf: for good)
  std::map<int, double> closed_until;
  // τ of problem (12) for a robot of `lane`: the latest planned exit of the
  // conflicting lanes and the end of its own lane's closure (-inf when none).
  double MinimumWait(const Geometry& geometry, int lane) const;
};

// One robot's problem (12): its plan when it leaves the intersection within
// the horizon, else why not: "horizon" (τ or the exit lies beyond it),
// "reach_bound" (ReachBound rules it out, no solve), "infeasible" (the solver
// proved it), "solver_failure" (both solvers failed); and for joint plans,
// "joint_plan" (the proposed plan failed its check).
struct CoordinatedAttempt {
  std::optional<Trajectory> plan;  // only from a solve that ended kOptimal
  double objective = 0.0;          // J of the plan (trajectory_problem.hpp)
  std::string refusal;
};

// A robot of V_p(k) in a crossing order, and its state at kT_c.
struct OrderEntry {
  int id = 0;
  RobotState state;
};

// A robot that crosses in the evaluated order.
struct CoordinatedPlan {
  int id = 0;
  Trajectory plan;
  double objective = 0.0;         // J [m]
  std::optional<double> t_enter;  // first instant past the stop line [s]
  double t_exit = 0.0;            // the rear leaves the intersection [s]
};

// A plan that a strategy proposes for one robot of V_p (joint plans).
struct JointPlan {
  int id = 0;
  Trajectory plan;
};

struct SequenceOutcome {
  std::vector<CoordinatedPlan> scheduled;  // in crossing order
  std::optional<int> refused;              // the robot that could not cross
  std::string refusal;                     // its cause (CoordinatedAttempt)
  // On a network, robots refused while waiting for room on their way on
  // (N4 of docs/design.md §18.2: only their lane waits), with their causes.
  std::map<int, std::string> waiting_for_room;
  // The refused robot and every robot after it, lane by lane (ascending),
  // front first: the order in which Remark 2 re-plans them.
  std::vector<int> deferred;
  double objective = 0.0;  // Σ J of the scheduled plans [m]
  SolverCounters solves;   // the solves it ran (AccumulateSolves)
};

class SequentialOptimizer {
 public:
  // All three must outlive the optimizer.
  SequentialOptimizer(const Geometry& geometry, const ControllerConfig& config,
                      PlanningSolvers solvers);

  // Problem (12) of robot r from (t0, s0) over `horizon` in `world`, behind
  // `leader_plan` (null: its leader's current plan). Counts its solve in `tally`.
  CoordinatedAttempt PlanCoordinated(const PlanningWorld& world, const RobotRecord& r, double t0,
                                     RobotState s0, double horizon, const Trajectory* leader_plan,
                                     SolverCounters& tally) const;

  // Algorithm 2 at t = kT_c on `order`, over the horizon T_h. Each lane's
  // robots must come front first (a leader of V_p before its followers);
  // throws std::invalid_argument otherwise. Changes nothing in `world`.
  // A robot that goes on to the next junction of a network and is refused
  // behind a leader that is not in V_p (its way on is full: N4 of
  // docs/design.md §18.2) stops only its own lane: the order goes on without
  // the robots behind it on its lane.
  SequenceOutcome Evaluate(const PlanningWorld& world, double t,
                           const std::vector<OrderEntry>& order) const;

  // Robot e's problem (12) at its place in an order, in `world` (the exits of
  // the robots before it) behind `leader_plan` (its leader's plan of that
  // order; null: its current plan): the plan with its entry and exit, or
  // nothing, with the refusal in `attempt`. One step of Evaluate.
  std::optional<CoordinatedPlan> PlanInOrder(const PlanningWorld& world, double t,
                                             const OrderEntry& e, const Trajectory* leader_plan,
                                             SolverCounters& tally,
                                             CoordinatedAttempt& attempt) const;

  // Joint plans for robots of `pending` (V_p at t), checked one by one in the
  // order of their intersection entry against each robot's problem (12), built
  // as PlanCoordinated builds it (behind the plans accepted before it, τ from
  // their exits): a plan is accepted only on the problem's node grid, starting
  // at the robot's state, meeting every constraint (EvaluateConstraints, to
  // 1e-9) and leaving the intersection within T_h. The first that is not is
  // refused ("joint_plan"); it and every robot after it, and every robot
  // without a plan, are deferred. Runs no solve; changes nothing.
  SequenceOutcome VerifyJointPlans(const PlanningWorld& world, double t,
                                   const std::vector<OrderEntry>& pending,
                                   const std::vector<JointPlan>& plans) const;

  // Problem (12) of robot r from (t0, s0) over `horizon` in `world` behind
  // `leader_plan` (its leader's current plan when null), as PlanCoordinated
  // poses it, and the x at which it has left the intersection.
  TrajectoryProblem CoordinatedProblem(const PlanningWorld& world, const RobotRecord& r, double t0,
                                       RobotState s0, double horizon, const Trajectory* leader_plan,
                                       double* exit_x) const;
  const Geometry& geometry() const { return geometry_; }

 private:
  double WaitUntil(const PlanningWorld& world, const RobotParams& robot) const;
  const Geometry& geometry_;
  const ControllerConfig& config_;
  PlanningSolvers solvers_;
};

// Algorithm 2 one robot at a time, for a search over crossing orders that
// share prefixes (bestseq): each prefix is planned once, not once for every
// order that starts with it. Push plans the next robot as Evaluate does at
// that place of an order, from the same inputs, so pushing an order's robots
// until one is refused gives Evaluate's plans and objective bit for bit.
// `optimizer` and `world` must outlive it.
class SequenceBuilder {
 public:
  SequenceBuilder(const SequentialOptimizer& optimizer, const PlanningWorld& world, double t);
  // Plans robot e after those pushed; false, pushing nothing, when it cannot cross.
  bool Push(const OrderEntry& e);
  void Pop();  // takes the last pushed robot back
  size_t size() const { return scheduled_.size(); }
  double objective() const { return objectives_.empty() ? 0.0 : objectives_.back(); }  // Σ J [m]

 private:
  struct Undo {
    int lane = 0;
    std::optional<double> latest_exit;  // the lane's value before the push
  };
  const SequentialOptimizer& optimizer_;
  double t_;
  PlanningWorld trial_;
  std::vector<CoordinatedPlan> scheduled_;
  std::vector<Undo> undo_;
  std::vector<double> objectives_;  // Σ J after each push, summed in order as Evaluate sums
  SolverCounters solves_;           // PlanInOrder's tally; a search does not report it
};

// Algorithm 2's crossing order from precedence indices: repeatedly, among the
// front robots of each lane, the one with the largest index (ties: earlier
// arrival, then lower lane id). `pending` in lane order, front first; returns
// positions in it.
std::vector<size_t> PrecedenceOrder(const std::vector<PendingRobot>& pending,
                                    const std::vector<double>& indices);

}  // namespace intman
