// The reaction to a robot off its plan and to closures, and the release of
// held robots (docs/design.md §17.4): members of IntersectionController.
#include <algorithm>
#include <cmath>
#include <limits>

#include "intman/intersection_controller.hpp"
#include "intman/stopping_distance.hpp"

namespace intman {
namespace {

constexpr double kAtRest_mps = 1e-6;
constexpr double kRounding_m = 1e-9;
constexpr double kInfinity = std::numeric_limits<double>::infinity();

bool Contains(const std::vector<int>& ids, int id) {
  return std::find(ids.begin(), ids.end(), id) != ids.end();
}

}  // namespace

// A robot on its plan (within θ of it) is re-planned from its plan's state,
// the one the other robots' plans were made against: a world that tracks
// within b reports noise (a lab robot at rest at its stop line is seen
// millimetres past it). Only a robot found off its plan is held from what the
// world reports (docs/design.md §17.4).
RobotState IntersectionController::StateOf(const RobotRecord& r, double t) const {
  return r.StateAt(t);
}

Supervision IntersectionController::Supervise(double t, const std::map<int, RobotState>& reported,
                                              std::vector<ClosedStretch> closures) {
  std::erase_if(closures, [t](const ClosedStretch& c) { return c.end_s && *c.end_s <= t + 1e-9; });
  closures_ = std::move(closures);
  const FaultTolerance& ft = config_.fault_tolerance;
  Supervision out;
  std::vector<int> changed;
  for (const auto& [id, s] : reported) {
    auto it = robots_.find(id);
    // From the sample after its arrival: at it a world that admits a robot
    // on its own may report it where its plan does not start yet.
    if (it == robots_.end() || t < it->second.t_arrival + 1e-9) continue;
    RobotRecord& r = it->second;
    const RobotState planned = r.StateAt(t);
    if (!IsOffPlan(s, planned, r.params.umin_mps2, ft.off_plan_threshold_m) &&
        !WouldReverse(s, planned, FollowedFrom(r, t).AccelAt(t), ft.sample_period_s))
      continue;
    out.off_plan.push_back(id);
    r.found_off_plan_s = t;
    r.found_off_plan_x = s.x;
    Hold(r, t, s, out);
    changed.push_back(id);
  }
  // A closed zone or exit: a robot that would be in it waits before the
  // intersection as a provisional robot does (or, past x = 0, is held); a
  // closed approach is kept by GuardClosedApproaches.
  for (const ClosedStretch& c : closures_) {
    if (!(c.to_m > 0)) continue;
    const auto lane = lane_order_.find(c.lane);
    if (lane == lane_order_.end()) continue;
    for (int id : lane->second) {
      RobotRecord& r = robots_.at(id);
      if (!reported.count(id) || r.held || Contains(changed, id)) continue;
      const RobotState s = StateOf(r, t);
      if (!MeetsClosure(r, c, t, s)) continue;
      KeepClear(r, t, s, out);
      changed.push_back(id);
    }
  }
  Settle(t, out, changed);
  return out;
}

// The followers and conflicting robots of every robot whose plan changed.
void IntersectionController::Settle(double t, Supervision& out, std::vector<int>& changed) {
  for (size_t i = 0; i < changed.size(); ++i) Propagate(changed[i], t, out, changed);
  if (!out.empty()) RecomputeLatestExit();
}

// A closed stretch of an approach is a stop line while it is known: a robot
// before it whose plan would take its stopping point (on the sample grid)
// past it by the next sample is held now, when it can still stop before it
// (docs/design.md §17.4). Called once every plan of the step is made.
Supervision IntersectionController::GuardClosedApproaches(
    double t, const std::map<int, RobotState>& reported) {
  Supervision out;
  std::vector<int> changed;
  const double dt = config_.fault_tolerance.sample_period_s;
  for (const ClosedStretch& c : closures_) {
    if (c.to_m > 0) continue;
    const auto lane = lane_order_.find(c.lane);
    if (lane == lane_order_.end()) continue;
    for (int id : lane->second) {
      RobotRecord& r = robots_.at(id);
      if (!reported.count(id) || r.held || Contains(changed, id)) continue;
      const RobotState now = StateOf(r, t);
      if (now.x - r.params.length_m >= c.to_m) continue;  // past it
      // It clears the stretch by its start on its plan (not its extension).
      const double plan_end = r.plan.end_time();
      if (c.start_s > t && plan_end >= c.start_s &&
          r.StateAt(c.start_s).x - r.params.length_m >= c.to_m)
        continue;
      const RobotState next = FollowedFrom(r, t).At(t + dt);
      const double stop =
          next.x + GridStoppingDistance(std::max(0.0, next.v), dt, r.params.umin_mps2);
      if (now.x <= c.from_m && stop <= c.from_m) continue;  // it stops short of it still
      Hold(r, t, now, out);
      changed.push_back(id);
    }
  }
  Settle(t, out, changed);
  return out;
}

// The plan a robot follows from t (a plan computed ahead starts later: until
// then, the one it replaces), as the run loop splices it.
Trajectory IntersectionController::FollowedFrom(const RobotRecord& r, double t) const {
  if (r.plan.start_time() <= t + 1e-9 || r.history.empty()) return r.plan;
  return Trajectory::Concatenate(r.history.back(), r.plan);
}

// Braking on the sample grid to a standstill from where it is (docs/design.md §17.4).
void IntersectionController::Hold(RobotRecord& r, double t, RobotState s, Supervision& out) {
  if (t < r.t_arrival) {  // granted an entry it has not reached: held from its entry
    t = r.t_arrival;
    s = r.arrival_state;
  }
  ReplaceFrom(r, t, HoldPlan(t, s, r.params.umin_mps2, config_.fault_tolerance.sample_period_s));
  if (!r.held) r.scheduled_entry = r.phase == Phase::kCoordinated ? r.t_enter : std::nullopt;
  Uncross(r, s);
  // One that stands before its zone has no crossing any more: provisional
  // (it takes part in a coordinated phase again once released).
  if (r.plan.At(r.plan.end_time()).x <= 0) r.phase = Phase::kProvisional;
  r.held = true;
  r.reacted = true;
  ++r.holds;
  out.held.push_back(r.params.id);
}

// A plan from t, also when the current one was computed ahead (the lab's
// lead): the plan followed until then is cut at t, so that the new one is
// what the robot does from t.
void IntersectionController::ReplaceFrom(RobotRecord& r, double t, Trajectory plan) {
  if (t < r.plan.start_time() - 1e-12 && !r.history.empty() &&
      r.history.back().end_time() > t + 1e-12)
    r.history.back() = r.history.back().TruncatedAt(std::max(t, r.history.back().start_time()));
  ReplacePlan(r, t, std::move(plan));
}

// A crossing that will not happen as planned is no crossing: the planned
// entry of a robot that has not entered and the planned exit of one that has
// not left are forgotten (robots.csv and the metrics are what happened).
void IntersectionController::Uncross(RobotRecord& r, RobotState s) {
  const auto& lane = geometry_.lane(r.params.lane);
  if (s.x <= 0) r.t_enter.reset();
  if (s.x < lane.intersection_length_m + r.params.length_m) r.t_exit.reset();
}

// A robot that must keep clear: a provisional plan (10) when it can still stop
// before the intersection, else held.
void IntersectionController::KeepClear(RobotRecord& r, double t, RobotState s, Supervision& out) {
  const double dt = config_.fault_tolerance.sample_period_s;
  if (t < r.t_arrival) {  // granted an entry it has not reached: from its entry
    t = r.t_arrival;
    s = r.arrival_state;
  }
  if (s.x <= 0 && s.x + GridStoppingDistance(std::max(0.0, s.v), dt, r.params.umin_mps2) <= 0 &&
      TryProvisional(r, t, s)) {
    out.replanned.push_back(r.params.id);
    return;
  }
  Hold(r, t, s, out);
}

// Problem (10) from (t, s) to the next coordination instant, kept only when
// the solver finds it (the grid braking fallback of PlanProvisional might not
// keep (9) from a state that only the sample grid's braking keeps).
bool IntersectionController::TryProvisional(RobotRecord& r, double t, RobotState s) {
  SolveResult result = SolveWithSecondOpinion(ProvisionalProblem(r, t, s), Solvers(), counters_);
  if (!result.ok()) return false;
  ReplaceFrom(r, t, std::move(result.trajectory));
  Uncross(r, s);
  r.phase = Phase::kProvisional;
  r.held = false;
  r.reacted = true;
  ++r.provisional_phases;
  return true;
}

// A held robot inside or past its intersection leaves it: problem (12)
// without the wait (every conflicting robot was kept out while it was held).
bool IntersectionController::TryExit(RobotRecord& r, double t, RobotState s) {
  // Problem (12) in a world with no exit to wait for.
  double exit_x = 0.0;
  const TrajectoryProblem p = Optimizer().CoordinatedProblem(
      PlanningWorld{&robots_, {}, {}}, r, t, s, config_.horizon_s, nullptr, &exit_x);
  const double t_end = p.node_times.back();
  SolveResult result = SolveWithSecondOpinion(p, Solvers(), counters_);
  if (!result.ok()) return false;
  const auto exit = result.trajectory.FirstTimeAtOrBeyond(exit_x);
  if (!exit || *exit > t_end + 1e-9) return false;  // it cannot leave yet (its leader stands)
  // It was coordinated and is in or past its zone: its coordination is the
  // one it had, its entry (and, past its zone, its exit) when it made them.
  const auto coordinated = r.t_coord;
  const auto entered = ExecutedReach(r, 0.0, /*strictly=*/true, t);
  const auto left = ExecutedReach(r, exit_x, /*strictly=*/false, t);
  CommitCoordinated(r, t, std::move(result.trajectory));
  if (coordinated) r.t_coord = coordinated;
  if (entered) r.t_enter = entered;
  if (left) r.t_exit = left;
  r.held = false;
  return true;
}

// When the robot's executed plans (its history) first took its front beyond
// x (or to it), if they did; not before the world last saw it short of x
// when it was found off its plan (the plans it had not followed went on).
std::optional<double> IntersectionController::ExecutedReach(const RobotRecord& r, double x,
                                                            bool strictly, double t) const {
  const bool short_of_x = strictly ? r.found_off_plan_x <= x : r.found_off_plan_x < x;
  const double after = short_of_x ? r.found_off_plan_s : -kInfinity;
  // Beyond x by more than rounding: a hold plan may come to rest 1e-12 m past
  // the stop line, which is no entry (trajectories.csv shows it at 0).
  const auto reach = [&](const Trajectory& seg, double until) -> std::optional<double> {
    const auto at = strictly ? seg.FirstTimeBeyond(x + kRounding_m) : seg.FirstTimeAtOrBeyond(x);
    if (at && *at <= until + 1e-9 && *at >= after - 1e-9) return at;
    return std::nullopt;
  };
  for (const Trajectory& seg : r.history)
    if (const auto at = reach(seg, seg.end_time())) return at;
  return reach(r.plan, t);  // the plan it followed until now
}

// A robot whose plan changed: its follower keeps clear of its new plan (again
// if it changed already in this step: its leader's plan is new), and a held
// robot that may be in its intersection keeps every robot of a conflicting
// lane that has not entered and is not scheduled before it out of it.
void IntersectionController::Propagate(int id, double t, Supervision& out,
                                       std::vector<int>& changed) {
  const RobotRecord& r = robots_.at(id);
  const std::vector<int>& lane = lane_order_.at(r.params.lane);
  const auto me = std::find(lane.begin(), lane.end(), id);
  if (me != lane.end() && me + 1 != lane.end()) {
    RobotRecord& f = robots_.at(*(me + 1));
    if (!f.held && !FollowsClear(f, r, t)) {
      // Held for good the third time in a step: the cascade ends.
      if (std::count(changed.begin(), changed.end(), f.params.id) >= 2)
        Hold(f, t, StateOf(f, t), out);
      else
        KeepClear(f, t, StateOf(f, t), out);
      changed.push_back(f.params.id);
    }
  }
  if (!r.held || !Blocks(r)) return;
  for (auto& [other, order] : lane_order_) {
    if (!geometry_.Conflict(r.params.lane, other)) continue;
    for (int j : order) {
      RobotRecord& c = robots_.at(j);
      if (c.held || c.phase != Phase::kCoordinated || Contains(changed, j)) continue;
      // One scheduled to cross before r keeps its plan: r, slower than
      // planned, enters later still (docs/design.md §17.4).
      if (c.t_exit && r.scheduled_entry && *c.t_exit <= *r.scheduled_entry + 1e-9) continue;
      const RobotState s = StateOf(c, t);
      if (s.x > 0) continue;
      KeepClear(c, t, s, out);
      changed.push_back(j);
    }
  }
}

// Whether the follower's plan still keeps clear of its leader's: (6) from t
// (or its entry) on the plans they follow, and a coordinated robot never
// follows one that is not (it planned against a coordinated leader).
bool IntersectionController::FollowsClear(const RobotRecord& f, const RobotRecord& leader,
                                          double t) const {
  if (f.phase == Phase::kCoordinated && (leader.held || leader.phase == Phase::kProvisional))
    return false;
  const double from = std::max({t, f.t_arrival, leader.t_arrival});
  const double gap =
      leader.params.length_m + geometry_.lane(leader.params.lane).rear_end_clearance_m;
  return KeepsRearEnd(FollowedFrom(f, from), FollowedFrom(leader, from), gap, f.params.umin_mps2,
                      from, config_.fault_tolerance.sample_period_s);
}

// A held robot may be in its intersection: it stops past the zone entry and
// its rear has not left the zone.
bool IntersectionController::Blocks(const RobotRecord& r) const {
  const auto& lane = geometry_.lane(r.params.lane);
  const double rest_x = r.plan.At(r.plan.end_time()).x;
  return rest_x > 0 && rest_x - r.params.length_m < lane.intersection_length_m;
}

// Its plan puts its body into the closed stretch while it is closed, and it
// is not in it already (docs/design.md §17.4).
bool IntersectionController::MeetsClosure(const RobotRecord& r, const ClosedStretch& c, double t,
                                          RobotState s) const {
  if (s.x - r.params.length_m >= c.to_m) return false;  // past it
  const double from = std::max({t, c.start_s, r.plan.start_time()});
  const RobotState at_start = r.StateAt(from);
  if (at_start.x - r.params.length_m >= c.to_m) return false;  // past it before it closes
  if (s.x > c.from_m) return true;                             // in it: it stops
  const double until = c.end_s.value_or(kInfinity);
  const double end = std::max(from, r.plan.end_time());
  return r.StateAt(std::min(until, end)).x > c.from_m;
}

bool IntersectionController::ClosedAhead(const RobotRecord& r, RobotState s) const {
  return std::any_of(closures_.begin(), closures_.end(), [&](const ClosedStretch& c) {
    return c.lane == r.params.lane && c.to_m > s.x - r.params.length_m;
  });
}

// The latest planned exit of each lane over its coordinated robots, +inf for
// a lane with a held robot that may be in its intersection.
void IntersectionController::RecomputeLatestExit() {
  latest_exit_.clear();
  for (const auto& [id, r] : robots_) {
    if (r.held && Blocks(r)) {
      latest_exit_[r.params.lane] = kInfinity;
      continue;
    }
    if (r.phase != Phase::kCoordinated || r.held || !r.t_exit) continue;
    double& latest = latest_exit_.try_emplace(r.params.lane, *r.t_exit).first->second;
    latest = std::max(latest, *r.t_exit);
  }
}

// At a coordination instant, front first on each lane: a held robot at rest
// with no closure ahead gets a provisional plan before the intersection, or
// leaves it (docs/design.md §17.4). One that is still stalled is found off that plan again.
Supervision IntersectionController::ReleaseHeld(
    double t, const std::function<std::optional<RobotState>(int)>& observed) {
  Supervision out;
  for (const auto& [lane, order] : lane_order_) {
    for (int id : order) {
      RobotRecord& r = robots_.at(id);
      if (!r.held) continue;
      const std::optional<RobotState> seen = observed ? observed(id) : std::nullopt;
      const RobotState s = seen ? *seen : r.StateAt(t);
      if (s.v > kAtRest_mps || ClosedAhead(r, s)) continue;
      if (r.leader && robots_.at(*r.leader).held) continue;  // behind one still held
      if (s.x <= 0 ? TryProvisional(r, t, s) : TryExit(r, t, s)) out.released.push_back(id);
    }
  }
  if (!out.released.empty()) RecomputeLatestExit();
  return out;
}

}  // namespace intman
