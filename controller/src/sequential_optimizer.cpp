#include "intman/sequential_optimizer.hpp"

#include <algorithm>
#include <cmath>
#include <deque>
#include <limits>
#include <set>
#include <stdexcept>

#include "intman/guaranteed_motion.hpp"

namespace intman {

void AccumulateSolves(SolverCounters& into, const SolverCounters& more) {
  if (into.failures == 0 && more.failures > 0) into.first_failure = more.first_failure;
  into.solves += more.solves;
  into.skipped += more.skipped;
  into.failures += more.failures;
  into.infeasible += more.infeasible;
  into.solve_time_s += more.solve_time_s;
  into.fallback_solver_solves += more.fallback_solver_solves;
  into.fallback_solver_successes += more.fallback_solver_successes;
  into.fallback_solver_infeasible += more.fallback_solver_infeasible;
  into.fallback_solver_time_s += more.fallback_solver_time_s;
}

SolveResult SolveWithSecondOpinion(const TrajectoryProblem& problem, const PlanningSolvers& solvers,
                                   SolverCounters& tally) {
  SolveResult result = solvers.solver->Solve(problem);
  if (solvers.observer && *solvers.observer) (*solvers.observer)(problem, result);
  ++tally.solves;
  tally.solve_time_s += result.solve_time_s;
  const bool failed =
      result.status == SolveStatus::kFailed || result.status == SolveStatus::kNumericalError;
  if (failed && tally.failures++ == 0)
    tally.first_failure =
        to_string(problem.kind) + " problem of robot " + std::to_string(problem.robot.id) +
        " at t = " + std::to_string(problem.node_times.front()) + ": " + result.message;
  if (result.status == SolveStatus::kInfeasible) ++tally.infeasible;
  if (failed && solvers.fallback) {
    // A second opinion before the robot falls back or is deferred.
    SolveResult second = solvers.fallback->Solve(problem);
    ++tally.fallback_solver_solves;
    tally.fallback_solver_time_s += second.solve_time_s;
    if (second.ok()) {
      ++tally.fallback_solver_successes;
      return second;
    }
    if (second.status == SolveStatus::kInfeasible) ++tally.fallback_solver_infeasible;
  }
  return result;
}

TrajectoryProblem RobotProblem(const Geometry& geometry, const ControllerConfig& config,
                               const RobotParams& robot, RobotState s0, const RobotParams* leader,
                               const Trajectory* leader_plan) {
  TrajectoryProblem p;
  p.robot = robot;
  p.start = s0;
  p.rear_end_check_interval_s = config.rear_end_check_interval_s;
  p.safety_margin_m = config.safety_margin_m;
  p.tie_break_weight = config.tie_break_weight;
  if (leader && leader_plan)
    p.leaders.push_back(LeaderConstraint{
        *leader_plan, leader->length_m + geometry.lane(leader->lane).rear_end_clearance_m +
                          RearEndMargin(*leader, robot, config.fault_tolerance)});
  return p;
}

double OnwardReplanInstant(const Trajectory& plan, const OnwardLink& onward, double t0) {
  const std::optional<double> hand_over = plan.FirstTimeAtOrBeyond(onward.region_end_m);
  if (!hand_over) return std::numeric_limits<double>::infinity();
  const double n = std::ceil((*hand_over - 1e-9 - onward.next_offset_s) / onward.next_period_s);
  return std::max(t0, onward.next_offset_s + n * onward.next_period_s);
}

const Trajectory& LeaderMotion(const RobotRecord& leader, const Trajectory& plan, double t0,
                               Trajectory& floored) {
  if (leader.handed_over_s) return leader.assumed_motion;
  if (!leader.onward) return plan;
  const double t_replan = OnwardReplanInstant(plan, *leader.onward, t0);
  if (std::isinf(t_replan)) return plan;
  floored = GuaranteedMotion(plan, t_replan, leader.params.umin_mps2);
  return floored;
}

bool MeetsOnwardReach(const RobotRecord& r, const Trajectory& plan, double t_end,
                      double zone_exit_m) {
  if (!r.onward) return true;
  const std::optional<double> reach = plan.FirstTimeAtOrBeyond(r.onward->region_end_m);
  if (!reach || *reach > t_end - r.onward->next_period_s + 1e-9) return false;
  // The speed is linear between nodes: its least inside the zone is at a node.
  // (Within 0.1 mm of the zone's edges a plan may creep: the solver's precision.)
  constexpr double kRest = 1e-6, kEdge = 1e-4;  // [m/s], [m]
  for (size_t k = 0; k < plan.x().size(); ++k)
    if (plan.x()[k] > kEdge && plan.x()[k] < zone_exit_m - kEdge && plan.v()[k] < kRest)
      return false;
  return true;
}

double PlanningWorld::MinimumWait(const Geometry& geometry, int lane) const {
  double tau = -std::numeric_limits<double>::infinity();
  for (const auto& [other, t_exit] : latest_exit)
    if (geometry.Conflict(lane, other)) tau = std::max(tau, t_exit);
  if (const auto it = closed_until.find(lane); it != closed_until.end())
    tau = std::max(tau, it->second);
  return tau;
}

SequentialOptimizer::SequentialOptimizer(const Geometry& geometry, const ControllerConfig& config,
                                         PlanningSolvers solvers)
    : geometry_(geometry), config_(config), solvers_(solvers) {}

TrajectoryProblem SequentialOptimizer::CoordinatedProblem(const PlanningWorld& world,
                                                          const RobotRecord& r, double t0,
                                                          RobotState s0, double horizon,
                                                          const Trajectory* leader_plan,
                                                          double* exit_x) const {
  const double h = config_.plan_step_s;
  const double t_end = std::ceil((t0 + horizon) / h - 1e-9) * h;
  const double tau = WaitUntil(world, r.params);
  const RobotRecord* leader = r.leader ? &world.robots->at(*r.leader) : nullptr;
  Trajectory floored;
  if (leader)
    leader_plan = &LeaderMotion(*leader, leader_plan ? *leader_plan : leader->plan, t0, floored);
  TrajectoryProblem p = RobotProblem(geometry_, config_, r.params, s0,
                                     leader ? &leader->params : nullptr, leader_plan);
  p.kind = ProblemKind::kCoordinated;
  p.node_times = PlanNodeTimes(t0, t_end, h);
  if (r.onward) {  // N1: it can stop before the next junction (docs/design.md §18.2)
    p.stop_before_intersection = true;
    p.stop_line_m = r.onward->next_stop_line_m;
    p.grid_stopping_step_s = h;
  }
  if (tau > t0) p.min_wait_time = std::isfinite(tau) ? tau : t_end + h;  // held: beyond reach
  // A follower no faster than each leader whose plan has ended keeps (6)
  // behind it for ever after the horizon (a leader braked to a standstill by
  // GuaranteedMotion may end a rounding below 0).
  constexpr double kNoBound = std::numeric_limits<double>::infinity();
  for (const LeaderConstraint& ahead : p.leaders)
    if (ahead.trajectory.end_time() <= t_end + 1e-9 && ahead.active_until_s >= t_end)
      p.terminal_speed_max_mps = std::min(p.terminal_speed_max_mps.value_or(kNoBound),
                                          std::max(0.0, ahead.trajectory.At(t_end).v));
  *exit_x = geometry_.lane(r.params.lane).intersection_length_m + r.params.length_m;
  return p;
}

// τ, and with fault tolerance the crossing margin after it (docs/design.md §17.4).
double SequentialOptimizer::WaitUntil(const PlanningWorld& world, const RobotParams& robot) const {
  const double tau = world.MinimumWait(geometry_, robot.lane);
  return std::isfinite(tau) ? tau + CrossingMargin(robot, config_.fault_tolerance) : tau;
}

CoordinatedAttempt SequentialOptimizer::PlanCoordinated(const PlanningWorld& world,
                                                        const RobotRecord& r, double t0,
                                                        RobotState s0, double horizon,
                                                        const Trajectory* leader_plan,
                                                        SolverCounters& tally) const {
  CoordinatedAttempt attempt;
  const double h = config_.plan_step_s;
  const double t_end = std::ceil((t0 + horizon) / h - 1e-9) * h;
  attempt.refusal = "horizon";
  // Cannot even enter within the horizon.
  if (WaitUntil(world, r.params) >= t_end) return attempt;
  double exit_x = 0.0;
  const TrajectoryProblem p = CoordinatedProblem(world, r, t0, s0, horizon, leader_plan, &exit_x);
  // No plan can leave the intersection by t_end (typically: τ is close to it):
  // the solve would end in the same refusal, so skip it.
  const double reach_x = r.onward ? std::max(exit_x, r.onward->region_end_m) : exit_x;
  if (ReachBound(p) < reach_x - 1e-6) {
    ++tally.skipped;
    attempt.refusal = "reach_bound";
    return attempt;
  }
  SolveResult result = SolveWithSecondOpinion(p, solvers_, tally);
  if (!result.ok()) {
    attempt.refusal = result.status == SolveStatus::kInfeasible ? "infeasible" : "solver_failure";
    return attempt;
  }
  const auto exit = result.trajectory.FirstTimeAtOrBeyond(exit_x);
  if (!exit || *exit > t_end + 1e-9) return attempt;  // "horizon"
  if (!MeetsOnwardReach(r, result.trajectory, t_end, exit_x)) {
    attempt.refusal = "downstream";
    return attempt;
  }
  attempt.refusal.clear();
  attempt.objective = result.objective;
  attempt.plan = std::move(result.trajectory);
  return attempt;
}

namespace {

// What an evaluation has accepted so far: the outcome, the world with the
// exits of the accepted plans, and those plans by robot (for the (6) of their
// followers).
class AcceptedPlans {
 public:
  AcceptedPlans(const PlanningWorld& world, size_t capacity) : trial_(world) {
    out_.scheduled.reserve(capacity);  // planned_ points into it
  }
  const PlanningWorld& world() const { return trial_; }
  SequenceOutcome& outcome() { return out_; }
  // The accepted plan of robot `id`, or null.
  const Trajectory* PlanOf(int id) const {
    const auto it = planned_.find(id);
    return it == planned_.end() ? nullptr : it->second;
  }
  void Accept(int lane, CoordinatedPlan c) {
    double& latest = trial_.latest_exit.try_emplace(lane, c.t_exit).first->second;
    latest = std::max(latest, c.t_exit);
    out_.objective += c.objective;
    out_.scheduled.push_back(std::move(c));
    planned_[out_.scheduled.back().id] = &out_.scheduled.back().plan;
  }
  // Defers every robot of `entries` not accepted, lane by lane (ascending),
  // front first (the entries' order within a lane): Remark 2's order.
  SequenceOutcome Finish(const std::vector<OrderEntry>& entries) {
    std::vector<const OrderEntry*> rest;
    for (const OrderEntry& e : entries)
      if (!planned_.count(e.id)) rest.push_back(&e);
    const std::map<int, RobotRecord>& robots = *trial_.robots;
    std::stable_sort(rest.begin(), rest.end(), [&](const OrderEntry* a, const OrderEntry* b) {
      return robots.at(a->id).params.lane < robots.at(b->id).params.lane;
    });
    for (const OrderEntry* e : rest) out_.deferred.push_back(e->id);
    return std::move(out_);
  }

 private:
  PlanningWorld trial_;
  SequenceOutcome out_;
  std::map<int, const Trajectory*> planned_;
};

}  // namespace

SequenceOutcome SequentialOptimizer::Evaluate(const PlanningWorld& world, double t,
                                              const std::vector<OrderEntry>& order) const {
  const std::map<int, RobotRecord>& robots = *world.robots;
  {
    // Each lane front first: a robot's leader, when it is in the order, before it.
    std::set<int> seen, all;
    for (const OrderEntry& e : order)
      if (!all.insert(e.id).second) throw std::invalid_argument("a robot twice in the order");
    for (const OrderEntry& e : order) {
      const RobotRecord& r = robots.at(e.id);
      if (r.leader && all.count(*r.leader) && !seen.count(*r.leader))
        throw std::invalid_argument("robot " + std::to_string(e.id) +
                                    " comes before its leader in the crossing order");
      seen.insert(e.id);
    }
  }
  std::set<int> in_order;
  for (const OrderEntry& e : order) in_order.insert(e.id);
  // N4: refused for want of room on its way on (no conflicting robot's
  // crossing to wait for, its leader not in V_p), a robot stops only its lane.
  // Waiting for a crossing, it stops the order as Remark 2 does, or the
  // crossings after it would push its τ back at every phase.
  AcceptedPlans accepted(world, order.size());
  auto waits_for_room = [&](const RobotRecord& r, const CoordinatedAttempt& a) {
    if (!r.onward || !r.leader || in_order.count(*r.leader)) return false;
    return a.refusal == "downstream" || WaitUntil(accepted.world(), r.params) <= t;
  };
  SequenceOutcome& out = accepted.outcome();
  std::set<int> waiting_lanes;  // N4: lanes whose front waits for room on its way on
  for (const OrderEntry& e : order) {
    const RobotRecord& r = robots.at(e.id);
    if (waiting_lanes.count(r.params.lane)) continue;
    const Trajectory* leader_plan = r.leader ? accepted.PlanOf(*r.leader) : nullptr;
    CoordinatedAttempt a;
    std::optional<CoordinatedPlan> c =
        PlanInOrder(accepted.world(), t, e, leader_plan, out.solves, a);
    if (!c) {
      if (waits_for_room(r, a)) {
        waiting_lanes.insert(r.params.lane);
        out.waiting_for_room[e.id] = a.refusal;
        continue;
      }
      out.refused = e.id;
      out.refusal = a.refusal;
      break;
    }
    accepted.Accept(r.params.lane, std::move(*c));
  }
  return accepted.Finish(order);
}

std::optional<CoordinatedPlan> SequentialOptimizer::PlanInOrder(const PlanningWorld& world,
                                                                double t, const OrderEntry& e,
                                                                const Trajectory* leader_plan,
                                                                SolverCounters& tally,
                                                                CoordinatedAttempt& a) const {
  const RobotRecord& r = world.robots->at(e.id);
  a = PlanCoordinated(world, r, t, e.state, config_.horizon_s, leader_plan, tally);
  if (!a.plan) return std::nullopt;
  const auto& lane = geometry_.lane(r.params.lane);
  CoordinatedPlan c;
  c.id = e.id;
  c.objective = a.objective;
  c.t_enter = a.plan->FirstTimeBeyond(0.0);
  c.t_exit = *a.plan->FirstTimeAtOrBeyond(lane.intersection_length_m + r.params.length_m);
  c.plan = std::move(*a.plan);
  return c;
}

SequenceBuilder::SequenceBuilder(const SequentialOptimizer& optimizer, const PlanningWorld& world,
                                 double t)
    : optimizer_(optimizer), t_(t), trial_(world) {}

bool SequenceBuilder::Push(const OrderEntry& e) {
  const RobotRecord& r = trial_.robots->at(e.id);
  const Trajectory* leader_plan = nullptr;  // as AcceptedPlans::PlanOf: pushed, or none
  if (r.leader)
    for (const CoordinatedPlan& p : scheduled_)
      if (p.id == *r.leader) leader_plan = &p.plan;
  CoordinatedAttempt a;
  std::optional<CoordinatedPlan> c = optimizer_.PlanInOrder(trial_, t_, e, leader_plan, solves_, a);
  if (!c) return false;
  // As AcceptedPlans::Accept, keeping what it changes.
  const int lane = r.params.lane;
  const auto it = trial_.latest_exit.find(lane);
  undo_.push_back(
      {lane, it == trial_.latest_exit.end() ? std::nullopt : std::optional<double>(it->second)});
  double& latest = trial_.latest_exit.try_emplace(lane, c->t_exit).first->second;
  latest = std::max(latest, c->t_exit);
  objectives_.push_back(objective() + c->objective);
  scheduled_.push_back(std::move(*c));
  return true;
}

void SequenceBuilder::Pop() {
  const Undo u = undo_.back();
  undo_.pop_back();
  if (u.latest_exit)
    trial_.latest_exit[u.lane] = *u.latest_exit;
  else
    trial_.latest_exit.erase(u.lane);
  objectives_.pop_back();
  scheduled_.pop_back();
}

SequenceOutcome SequentialOptimizer::VerifyJointPlans(const PlanningWorld& world, double t,
                                                      const std::vector<OrderEntry>& pending,
                                                      const std::vector<JointPlan>& plans) const {
  const std::map<int, RobotRecord>& robots = *world.robots;
  std::map<int, RobotState> state_of;
  for (const OrderEntry& e : pending) state_of[e.id] = e.state;
  // The proposed plans of robots of V_p, by intersection entry (a plan that
  // never enters goes last: it will be refused for not leaving in time).
  std::vector<const JointPlan*> queue;
  std::set<int> proposed;
  for (const JointPlan& j : plans)
    if (state_of.count(j.id) && proposed.insert(j.id).second) queue.push_back(&j);
  const double never = std::numeric_limits<double>::infinity();
  std::stable_sort(queue.begin(), queue.end(), [&](const JointPlan* a, const JointPlan* b) {
    return a->plan.FirstTimeBeyond(0.0).value_or(never) <
           b->plan.FirstTimeBeyond(0.0).value_or(never);
  });
  AcceptedPlans accepted(world, queue.size());
  SequenceOutcome& out = accepted.outcome();
  for (const JointPlan* j : queue) {
    const RobotRecord& r = robots.at(j->id);
    // A follower is checked behind its leader's accepted plan; one whose leader
    // (of V_p) has none is not checked at all.
    const Trajectory* leader_plan = nullptr;
    bool leader_ok = true;
    if (r.leader && state_of.count(*r.leader)) {
      leader_plan = accepted.PlanOf(*r.leader);
      leader_ok = leader_plan != nullptr;
    }
    double exit_x = 0.0;
    const TrajectoryProblem p = CoordinatedProblem(accepted.world(), r, t, state_of.at(j->id),
                                                   config_.horizon_s, leader_plan, &exit_x);
    const RobotState start = j->plan.empty() ? RobotState{} : j->plan.At(t);
    const auto exit = j->plan.empty() ? std::nullopt : j->plan.FirstTimeAtOrBeyond(exit_x);
    const bool ok = leader_ok && !j->plan.empty() && j->plan.node_times() == p.node_times &&
                    std::abs(start.x - p.start.x) <= 1e-9 &&
                    std::abs(start.v - p.start.v) <= 1e-9 &&
                    EvaluateConstraints(p, j->plan).max() <= 1e-9 && exit &&
                    *exit <= p.node_times.back() + 1e-9 &&
                    MeetsOnwardReach(r, j->plan, p.node_times.back(), exit_x);
    if (!ok) {
      out.refused = j->id;
      out.refusal = "joint_plan";
      break;
    }
    CoordinatedPlan c;
    c.id = j->id;
    c.objective = PlanObjective(p, j->plan);
    c.t_enter = j->plan.FirstTimeBeyond(0.0);
    c.t_exit = *exit;
    c.plan = j->plan;
    accepted.Accept(r.params.lane, std::move(c));
  }
  return accepted.Finish(pending);
}

std::vector<size_t> PrecedenceOrder(const std::vector<PendingRobot>& pending,
                                    const std::vector<double>& indices) {
  if (indices.size() != pending.size())
    throw std::logic_error("policy returned the wrong number of indices");
  std::map<int, std::deque<size_t>> queues;  // lane -> positions, front first
  for (size_t i = 0; i < pending.size(); ++i) queues[pending[i].params.lane].push_back(i);
  auto better = [&](size_t a, size_t b) {
    if (indices[a] != indices[b]) return indices[a] > indices[b];
    const auto& ra = pending[a];
    const auto& rb = pending[b];
    if (ra.t_arrival != rb.t_arrival) return ra.t_arrival < rb.t_arrival;
    return ra.params.lane < rb.params.lane;
  };
  std::vector<size_t> order;
  order.reserve(pending.size());
  while (true) {
    std::optional<size_t> best;
    for (const auto& [lane, q] : queues)
      if (!q.empty() && (!best || better(q.front(), *best))) best = q.front();
    if (!best) break;
    order.push_back(*best);
    queues[pending[*best].params.lane].pop_front();
  }
  return order;
}

}  // namespace intman
