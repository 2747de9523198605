#pragma once
// Where the constraints of problems (10) and (12) are imposed, as linear maps of
// one plan step's variables (docs/design.md §4.2). A solver with variables x_k, v_k, u_k
// (or any condensed form of them) builds its rows from these; the leader's state
// is data. EvaluateConstraints (trajectory_problem.hpp) does not use this file:
// it checks a rebuilt trajectory through Trajectory::At, independently.
#include <optional>
#include <vector>

#include "intman/stopping_distance.hpp"
#include "intman/trajectory_problem.hpp"

namespace intman {

// A time t of the plan, inside step `step` at offset s = t - t_step:
//   x(t) = x_k + v_k s + u_k s^2 / 2,   v(t) = v_k + u_k s   (k = step).
// A time within 1e-9 s of a node n is that node (s = 0, step = n; n may be N, in
// which case there is no u_N and the u coefficient is zero anyway).
struct PlanPoint {
  int step = 0;
  double offset_s = 0.0;  // s [s]
  bool at_node() const { return offset_s == 0.0; }
};
// t must lie in [t_0, t_N] (within 1e-9 s); throws std::invalid_argument otherwise.
PlanPoint LocatePlanPoint(const std::vector<double>& node_times, double t);

// Rear-end safety (6) at one check instant t, with the leader's data:
//   x_i(t) <= x_limit_m                               (first inequality of (6))
//   x_i(t) + v_i(t)^2 / (2|umin|) <= stop_limit_m     (second inequality of (6))
// where x_limit_m = x_j(t) - L_j and stop_limit_m = x_j(t) + v_j(t)^2/(2|umin|) - L_j.
// Untightened: a solver subtracts its safety margin itself.
struct RearEndPoint {
  double t = 0.0;  // [s]
  PlanPoint point;
  double x_limit_m = 0.0;     // [m]
  double stop_limit_m = 0.0;  // [m]
};
// One entry per RearEndCheckTimes instant; empty when the problem has no leader.
std::vector<RearEndPoint> RearEndPoints(const TrajectoryProblem& problem);
// The same into `points`, in storage kept from call to call (the instants and
// the leader's states there): no allocation once it has seen as many.
struct RearEndScratch {
  CheckTimeScratch check;
  std::vector<double> times;
  std::vector<RobotState> lead;
};
void RearEndPoints(const TrajectoryProblem& problem, RearEndScratch& scratch,
                   std::vector<RearEndPoint>& points);

// The instant of the minimum-wait constraint x(τ) <= 0 of (12), if it applies
// (t_0 < τ <= t_N; a τ within 1e-9 s of t_N is t_N). A τ beyond t_N is not
// representable: the caller reports it as infeasible (see MinWaitBeyondHorizon).
std::optional<PlanPoint> MinWaitPoint(const TrajectoryProblem& problem);
bool MinWaitBeyondHorizon(const TrajectoryProblem& problem);

// The inequality rows of (10) and (12) other than the bounds (3), tightened by
// the problem's safety margin: the one list that every solver poses (Ipopt adds
// the dynamics (2) as equalities; ipm leaves out the rows that its reach
// envelope implies, and adds the rear-end rows between nodes only where its
// plan breaks them). In order: per rear-end instant its position row, then its
// stopping row (or, at a node with a grid stopping step, one affine row per
// piece of D_h); then (9) at the nodes k >= 1; then the minimum wait.
enum class RowSource {
  kRearEnd,   // (6)
  kStopLine,  // (9)
  kMinWait,   // x(τ) <= 0 of (12)
};
enum class RowForm {
  kPosition,  // x(t) <= upper
  kStopping,  // x(t) + v(t)^2 / (2|umin|) <= upper
  kAffine,    // x_k + slope v_k <= upper, at a node (one piece of x_k + D_h(v_k))
};
struct ConstraintRow {
  RowSource source = RowSource::kRearEnd;
  RowForm form = RowForm::kPosition;
  PlanPoint point;
  double upper_m = 0.0;  // right-hand side, tightened [m]
  double slope_s = 0.0;  // kAffine only [s]
};
std::vector<ConstraintRow> ProblemRows(const TrajectoryProblem& problem);
// The same rows into `rows`, in storage kept from call to call: no allocation
// once it has posed as many (docs/design.md §6.2).
struct RowScratch {
  RearEndScratch rear_end;
  std::vector<RearEndPoint> points;
  std::vector<AffinePiece> pieces;  // of D_h (stopping_distance.hpp)
};
void ProblemRows(const TrajectoryProblem& problem, RowScratch& scratch,
                 std::vector<ConstraintRow>& rows);

}  // namespace intman
