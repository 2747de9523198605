#include "intman/intersection_controller.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "intman/stopping_distance.hpp"

namespace intman {
namespace {

double SecondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

bool IsMultiple(double a, double b) {
  const double r = a / b;
  return std::abs(r - std::round(r)) < 1e-9 && std::round(r) >= 1;
}

}  // namespace

std::string to_string(Phase phase) {
  return phase == Phase::kProvisional ? "provisional" : "coordinated";
}

void ControllerConfig::Validate() const {
  if (!(plan_step_s > 0)) throw std::invalid_argument("plan step must be positive");
  if (!IsMultiple(coordination_period_s, plan_step_s))
    throw std::invalid_argument("plan step must divide the coordination period");
  if (!IsMultiple(horizon_s, plan_step_s))
    throw std::invalid_argument("plan step must divide the horizon T_h");
  if (!(coordination_offset_s >= 0 && coordination_offset_s < coordination_period_s - 1e-9) ||
      (coordination_offset_s > 0 && !IsMultiple(coordination_offset_s, plan_step_s)))
    throw std::invalid_argument(
        "the coordination offset must lie in [0, T_c) and be a multiple of the plan step");
  if (rear_end_check_interval_s < 0) throw std::invalid_argument("check interval must be >= 0");
  if (fcfs_max_horizon_multiples < 1) throw std::invalid_argument("fcfs horizon multiples >= 1");
}

RobotState RobotRecord::StateAt(double t) const {
  if (t < t_arrival) return arrival_state;
  for (const auto& seg : history)
    if (t >= seg.start_time() && t < seg.end_time()) return seg.At(t);
  if (!plan.empty() && t >= plan.start_time()) return plan.At(t);
  if (!history.empty()) return history.back().At(t);
  return arrival_state;
}

IntersectionController::IntersectionController(const Geometry& geometry, ControllerConfig config,
                                               const TrajectorySolver& solver,
                                               CoordinationStrategy& strategy)
    : geometry_(geometry), config_(config), solver_(solver), strategy_(strategy) {
  config_.Validate();
}

IntersectionController::IntersectionController(const Geometry& geometry, ControllerConfig config,
                                               const TrajectorySolver& solver,
                                               PrecedencePolicy& policy)
    : geometry_(geometry),
      config_(config),
      solver_(solver),
      owned_strategy_(std::make_unique<PrecedenceOrderStrategy>(policy)),
      strategy_(*owned_strategy_) {
  config_.Validate();
}

double IntersectionController::AdmissionSlack(const RobotParams& params, double t, RobotState entry,
                                              RobotState leader,
                                              const RobotParams& leader_params) const {
  // (6) with the follower's stopping distance on its first plan's grid (a
  // short first step to the next multiple of h, then steps of h), so that its
  // first provisional problem is feasible; see stopping_distance.hpp.
  const double h = config_.plan_step_s;
  const double next_node = (std::floor(t / h + 1e-9) + 1.0) * h;
  const double stop = GridBrakingDistance(entry.v, {next_node - t}, h, params.umin_mps2);
  const double gap = leader.x - entry.x - leader_params.length_m -
                     geometry_.lane(params.lane).rear_end_clearance_m -
                     RearEndMargin(leader_params, params, config_.fault_tolerance);
  return std::min(gap, gap + StoppingDistance(leader.v, params.umin_mps2) - stop);
}

std::optional<int> IntersectionController::LastOnLane(int lane) const {
  auto it = lane_order_.find(lane);
  if (it == lane_order_.end() || it->second.empty()) return std::nullopt;
  return it->second.back();
}

PlanningSolvers IntersectionController::Solvers() const {
  return {&solver_, fallback_solver_, observer_ ? &observer_ : nullptr};
}

SequentialOptimizer IntersectionController::Optimizer() const {
  return SequentialOptimizer(geometry_, config_, Solvers());
}

PlanningWorld IntersectionController::World() const {
  PlanningWorld world{&robots_, latest_exit_, {}};
  // A closed zone or exit: its lane's robots wait before the intersection (docs/design.md §17.4).
  for (const ClosedStretch& c : closures_) {
    if (!(c.to_m > 0)) continue;
    double& until = world.closed_until.try_emplace(c.lane, -std::numeric_limits<double>::infinity())
                        .first->second;
    until = std::max(until, c.end_s.value_or(std::numeric_limits<double>::infinity()));
  }
  return world;
}

void IntersectionController::ReplacePlan(RobotRecord& r, double t0, Trajectory plan) {
  if (!r.plan.empty() && t0 > r.plan.start_time() + 1e-12)
    r.history.push_back(r.plan.TruncatedAt(t0));
  r.plan = std::move(plan);
}

// Problem (10) of robot r from (t0, s0) to the next coordination instant
// whose phase is not computed yet: with a lead (paper §VI), a robot re-planned
// between phase k's computation and kT_c is not in V_p(k) and must keep (9)
// until (k+1)T_c.
TrajectoryProblem IntersectionController::ProvisionalProblem(const RobotRecord& r, double t0,
                                                             RobotState s0) const {
  const double tc = config_.coordination_period_s, offset = config_.coordination_offset_s;
  const double next_k =
      std::max(std::floor((t0 - offset) / tc + 1e-9), static_cast<double>(last_coordination_k_)) +
      1.0;
  const double t_end = offset + next_k * tc;
  const RobotRecord* leader = r.leader ? &robots_.at(*r.leader) : nullptr;
  Trajectory floored;
  TrajectoryProblem p =
      RobotProblem(geometry_, config_, r.params, s0, leader ? &leader->params : nullptr,
                   leader ? &LeaderMotion(*leader, leader->plan, t0, floored) : nullptr);
  p.kind = ProblemKind::kProvisional;
  p.stop_before_intersection = true;
  p.grid_stopping_step_s = config_.plan_step_s;
  p.node_times = PlanNodeTimes(t0, t_end, config_.plan_step_s);
  return p;
}

void IntersectionController::PlanProvisional(RobotRecord& r, double t0, RobotState s0) {
  const TrajectoryProblem p = ProvisionalProblem(r, t0, s0);
  SolveResult result = SolveWithSecondOpinion(p, Solvers(), counters_);
  if (result.ok()) {
    ReplacePlan(r, t0, std::move(result.trajectory));
  } else {
    // Grid braking keeps (9) and (6) when they held at the start (paper Lemma 1
    // in its grid form, stopping_distance.hpp).
    Trajectory fallback = GridBrakingPlan(p.node_times, p.start, r.params.umin_mps2);
    ++counters_.fallbacks;
    ++r.fallbacks;
    if (EvaluateConstraints(p, fallback).max() > 1e-9) ++counters_.unsafe_fallbacks;
    ReplacePlan(r, t0, std::move(fallback));
  }
  r.phase = Phase::kProvisional;
  ++r.provisional_phases;
}

void IntersectionController::CommitCoordinated(RobotRecord& r, double t0, Trajectory plan) {
  const auto& lane = geometry_.lane(r.params.lane);
  r.t_enter = plan.FirstTimeBeyond(0.0);
  r.t_exit = plan.FirstTimeAtOrBeyond(lane.intersection_length_m + r.params.length_m);
  ReplacePlan(r, t0, std::move(plan));
  r.phase = Phase::kCoordinated;
  r.t_coord = t0;
  r.deferral_streak = 0;
  r.deferral_streak_causes.clear();
  double& latest = latest_exit_.try_emplace(r.params.lane, *r.t_exit).first->second;
  latest = std::max(latest, *r.t_exit);
}

RobotRecord& IntersectionController::AddRecord(const RobotParams& params, double t_tentative,
                                               double t, RobotState state,
                                               std::optional<OnwardLink> onward) {
  if (robots_.count(params.id)) throw std::invalid_argument("robot id admitted twice");
  if (!geometry_.has_lane(params.lane)) throw std::invalid_argument("robot on unknown lane");
  if (onward && !(onward->next_period_s > 0 && onward->region_end_m > 0))
    throw std::invalid_argument("onward link without a region end or a next period");
  // Handed over at the split, its rear must have left the zone by then.
  if (onward && params.length_m > onward->region_end_m -
                                      geometry_.lane(params.lane).intersection_length_m + 1e-12)
    throw std::invalid_argument("a robot longer than its region's end leaves room behind the zone");
  RobotRecord rec;
  rec.params = params;
  rec.junction = junction_;
  rec.t_tentative = t_tentative;
  rec.t_arrival = t;
  rec.arrival_state = state;
  rec.leader = LastOnLane(params.lane);
  rec.onward = onward;
  auto& r = robots_.emplace(params.id, std::move(rec)).first->second;
  lane_order_[params.lane].push_back(params.id);
  return r;
}

void IntersectionController::AdmitHandedOver(const RobotParams& params, double t_tentative,
                                             double t, RobotState state, Trajectory plan,
                                             std::optional<OnwardLink> onward) {
  if (plan.empty() || plan.start_time() > t + 1e-9)
    throw std::invalid_argument("a robot handed over needs the plan it follows at t");
  RobotRecord& r = AddRecord(params, t_tentative, t, state, onward);
  r.plan = std::move(plan);
  r.phase = Phase::kProvisional;
  ++r.provisional_phases;
}

void IntersectionController::HandOut(int id, double t, Trajectory assumed_motion) {
  RobotRecord& r = robots_.at(id);
  if (r.handed_over_s) throw std::logic_error("robot handed over twice");
  r.handed_over_s = t;
  r.assumed_motion = std::move(assumed_motion);
}

void IntersectionController::UpdateAssumedMotion(int id, Trajectory assumed_motion) {
  RobotRecord& r = robots_.at(id);
  if (!r.handed_over_s) throw std::logic_error("robot not handed over");
  r.assumed_motion = std::move(assumed_motion);
}

void IntersectionController::Admit(const RobotParams& params, double t_tentative, double t,
                                   RobotState state, std::optional<OnwardLink> onward) {
  RobotRecord& r = AddRecord(params, t_tentative, t, state, onward);

  // FCFS coordinates on arrival, but never behind a leader that is not
  // coordinated (one it could not schedule, or one re-planned or held after a
  // fault, docs/design.md §17.4): the leader's provisional plan ends at the
  // next coordination instant, and its next one may stop where the follower's
  // plan assumed it goes on at constant speed.
  const RobotRecord* leader = r.leader ? &robots_.at(*r.leader) : nullptr;
  const bool behind_uncoordinated =
      leader && (leader->held || leader->phase != Phase::kCoordinated);
  if (strategy_.schedules_on_arrival() && !behind_uncoordinated) {
    // FCFS: solve (12) with V_p = {i} and every earlier robot in V_s,
    // extending the horizon until the robot crosses. The horizon also covers
    // the leader's plan, so that both are in constant-speed extension after it.
    double min_horizon = 0.0;
    if (r.leader) min_horizon = robots_.at(*r.leader).plan.end_time() - t;
    const SequentialOptimizer optimizer = Optimizer();
    for (int m = 1; m <= config_.fcfs_max_horizon_multiples; ++m) {
      const double horizon = std::max(m * config_.horizon_s, min_horizon);
      SolverCounters tally;
      CoordinatedAttempt a =
          optimizer.PlanCoordinated(World(), r, t, state, horizon, nullptr, tally);
      AccumulateSolves(counters_, tally);
      if (a.plan) {
        CommitCoordinated(r, t, std::move(*a.plan));
        return;
      }
    }
  }
  PlanProvisional(r, t, state);
}

// A robot behind a held one, or of a lane that a held robot or a closure
// (for good, or beyond the horizon) keeps out of the intersection, is not in V_p: its plan would
// assume a standing leader, and Remark 2 would defer every robot after it in the order
// (docs/design.md §17.4).
bool IntersectionController::WaitsForHeld(const RobotRecord& r, const PlanningWorld& world,
                                          double t) const {
  if (r.leader && robots_.at(*r.leader).held) return true;
  const double tau = world.MinimumWait(geometry_, r.params.lane);
  if (tau == std::numeric_limits<double>::infinity()) return true;  // held, or for good
  const auto closed = world.closed_until.find(r.params.lane);       // longer than the horizon
  return closed != world.closed_until.end() && closed->second >= t + config_.horizon_s;
}

CoordinationStats IntersectionController::Coordinate(
    int k, double t, const std::function<std::optional<RobotState>(int)>& observed) {
  CoordinationStats stats;
  stats.k = k;
  stats.t = t;
  stats.junction = junction_;
  last_coordination_k_ = k;
  const double solve_before = counters_.solve_time_s;
  last_release_ = ReleaseHeld(t, observed);

  // V_p(k): provisional robots that arrived before kT_c, per lane, front first.
  CoordinationSnapshot snapshot;
  snapshot.k = k;
  snapshot.t = t;
  snapshot.geometry = &geometry_;
  snapshot.plan_step_s = config_.plan_step_s;
  snapshot.horizon_s = config_.horizon_s;
  for (const auto& [id, r] : robots_) {
    // V_s(k): coordinated robots still in the RoI.
    if (r.phase != Phase::kCoordinated || r.handed_over_s) continue;
    const auto& lane = geometry_.lane(r.params.lane);
    if (r.plan.At(t).x >= lane.intersection_length_m + lane.exit_length_m) continue;
    snapshot.scheduled.push_back({r.params, &r.plan, r.t_exit});
  }
  std::vector<int> ids;
  const PlanningWorld blockers = World();
  std::vector<int> waiting;  // provisional robots kept out of V_p, re-planned below
  for (const auto& [lane, order] : lane_order_) {
    bool lane_waits = false;  // behind one that waits, a robot waits too
    for (int id : order) {
      const RobotRecord& r = robots_.at(id);
      if (r.phase != Phase::kProvisional || r.held || !(r.t_arrival < t - 1e-9)) continue;
      if (lane_waits || WaitsForHeld(r, blockers, t)) {
        lane_waits = true;
        waiting.push_back(id);
        continue;
      }
      std::optional<RobotState> s = observed ? observed(id) : std::nullopt;
      snapshot.pending.push_back(
          {r.params, s ? *s : r.plan.At(t), r.t_arrival, r.provisional_phases});
      ids.push_back(id);
    }
  }
  stats.n_provisional = static_cast<int>(ids.size());
  if (ids.empty()) {
    ReplanWaiting(waiting, t, observed);
    return stats;
  }

  const auto t_policy = std::chrono::steady_clock::now();
  const SequentialOptimizer optimizer = Optimizer();
  const PlanningWorld world = World();
  const CoordinationDecision decision = strategy_.Decide(snapshot, optimizer, world);
  stats.precedence_s = SecondsSince(t_policy);
  stats.upper_bound = decision.upper_bound;
  stats.orders_evaluated = decision.orders_evaluated;
  stats.search_capped = decision.search_capped;

  // Algorithm 2 on the strategy's order, or the check of its joint plans; then
  // the plans are committed, and Remark 2 gives the robot that could not cross
  // and every robot after it a new provisional phase, leaders first, since
  // followers plan against them.
  std::vector<OrderEntry> order;
  SequenceOutcome outcome;
  if (decision.joint_plans) {
    for (size_t i = 0; i < ids.size(); ++i) order.push_back({ids[i], snapshot.pending[i].state});
    outcome = optimizer.VerifyJointPlans(world, t, order, *decision.joint_plans);
  } else {
    if (decision.order.size() != ids.size())
      throw std::logic_error("the coordination strategy ordered " +
                             std::to_string(decision.order.size()) + " of " +
                             std::to_string(ids.size()) + " robots");
    for (size_t i : decision.order) {
      if (i >= ids.size())
        throw std::logic_error("the coordination strategy's order is out of range");
      order.push_back({ids[i], snapshot.pending[i].state});
    }
    outcome = optimizer.Evaluate(world, t, order);
  }
  stats.objective = outcome.objective;
  AccumulateSolves(counters_, outcome.solves);
  for (CoordinatedPlan& c : outcome.scheduled) {
    CommitCoordinated(robots_.at(c.id), t, std::move(c.plan));
    ++stats.n_scheduled;
  }
  std::map<int, RobotState> state_at_t;
  for (const OrderEntry& e : order) state_at_t[e.id] = e.state;
  for (int id : outcome.deferred) {
    RobotRecord& r = robots_.at(id);
    ++r.deferral_streak;
    const auto waits = outcome.waiting_for_room.find(id);
    ++r.deferral_streak_causes[outcome.refused == id                     ? outcome.refusal
                               : waits != outcome.waiting_for_room.end() ? waits->second
                                                                         : std::string("queued")];
    if (r.deferral_streak > counters_.max_deferral_streak) {
      counters_.max_deferral_streak = r.deferral_streak;
      counters_.max_deferral_streak_robot = id;
      counters_.max_deferral_streak_causes = r.deferral_streak_causes;
    }
    PlanProvisional(r, t, state_at_t.at(id));
    ++stats.n_deferred;
  }
  ReplanWaiting(waiting, t, observed);
  stats.solve_s = counters_.solve_time_s - solve_before;
  return stats;
}

// A provisional phase again for the robots kept out of V_p, front first,
// behind their leaders' plans of this phase.
void IntersectionController::ReplanWaiting(
    const std::vector<int>& waiting, double t,
    const std::function<std::optional<RobotState>(int)>& observed) {
  for (int id : waiting) {
    RobotRecord& r = robots_.at(id);
    const std::optional<RobotState> s = observed ? observed(id) : std::nullopt;
    PlanProvisional(r, t, s ? *s : r.plan.At(t));
  }
}

}  // namespace intman
