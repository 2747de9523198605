#include "run/network_run_loop.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "intman/stream_metrics.hpp"

namespace intman {
namespace {

std::vector<std::unique_ptr<JunctionControl>> MakeControls(
    const Network& network, const LoopSettings& settings, const TrajectorySolver& solver,
    CoordinationStrategy& strategy, const TrajectorySolver* fallback, RunObserver& observers) {
  std::vector<std::unique_ptr<JunctionControl>> out;
  for (const SumoIntersection& j : network.junctions) {
    LoopSettings own = settings;  // its coordination offset (docs/design.md §18.2)
    const auto offset = settings.coordination_offsets_s.find(j.junction_id);
    if (offset != settings.coordination_offsets_s.end())
      own.controller.coordination_offset_s = offset->second;
    out.push_back(
        std::make_unique<JunctionControl>(j.geometry, own, solver, strategy, fallback, observers));
    out.back()->controller.SetJunction(j.junction_id);
  }
  return out;
}

std::map<std::string, int> Indexes(const Network& network) {
  std::map<std::string, int> out;
  for (size_t j = 0; j < network.junctions.size(); ++j)
    out.emplace(network.junctions[j].junction_id, static_cast<int>(j));
  return out;
}

std::vector<NetworkLink> CoordinatorLinks(const std::vector<ChainedLink>& links,
                                          const std::map<std::string, int>& index_of) {
  std::vector<NetworkLink> out;
  for (const ChainedLink& l : links)
    out.push_back({index_of.at(l.from_junction), l.from_path, index_of.at(l.to_junction), l.to_path,
                   l.offset_m, l.split_m});
  return out;
}

std::vector<IntersectionController*> Controllers(
    const std::vector<std::unique_ptr<JunctionControl>>& controls) {
  std::vector<IntersectionController*> out;
  for (const auto& c : controls) out.push_back(&c->controller);
  return out;
}

// What a network run does not do yet, refused before it starts.
const RunSpec& CheckNetworkSpec(const RunSpec& spec) {
  if (spec.faults)
    throw std::invalid_argument("faults are not injected on a network of junctions yet");
  if (spec.coordination_lead_s > 0.0 || spec.plan_from_predictions)
    throw std::invalid_argument(
        "a network of junctions runs in a simulated world (no coordination lead, no lab)");
  return spec;
}

}  // namespace

NetworkRunLoop::NetworkRunLoop(const Network& chained, const std::vector<ChainedLink>& links,
                               Backend& backend, const TrajectorySolver& solver,
                               CoordinationStrategy& strategy,
                               const std::vector<TentativeRobot>& stream, const RunSpec& spec,
                               const std::vector<RunObserver*>& observers)
    : network_(chained),
      links_(links),
      frame_(backend, stream, CheckNetworkSpec(spec), observers),
      world_state_(backend.reports_world_state()),
      period_s_(CoordinationPeriod(frame_.settings)),
      fallback_solver_(MakeFallbackSolver(frame_.settings.fallback_solver, solver)),
      controls_(MakeControls(chained, frame_.settings, solver, strategy, fallback_solver_.get(),
                             frame_.observers)),
      index_of_(Indexes(chained)),
      coordinator_(Controllers(controls_), CoordinatorLinks(links, index_of_)),
      monitor_(chained, links, frame_.settings.judged_tracking_bound_m) {
  frame_.summary.SetSolvers(solver.name(),
                            fallback_solver_ ? fallback_solver_->name() : std::string("none"));
}

RunResult NetworkRunLoop::Run() {
  frame_.Start(network_.junctions.front().geometry, world_state_, /*has_plans=*/true, &network_,
               &links_);
  return Finish(frame_.Drive(*this));
}

bool NetworkRunLoop::Step(double t, WorldSample& sample) {
  Sample(t, sample);
  Coordinate(t);
  AdmitFromQueues(t);
  Command(t);
  Monitor(t);
  return Complete(t);
}

int NetworkRunLoop::IndexOf(const std::string& junction) const {
  const auto it = index_of_.find(junction);
  if (it == index_of_.end())
    throw std::invalid_argument("robot for junction '" + junction +
                                "', which the run does not manage");
  return it->second;
}

// The world's robots, and the hand-overs of the plans that reached a split
// by t (N3, docs/design.md §18.3).
void NetworkRunLoop::Sample(double t, WorldSample& sample) {
  if (!sample.arrivals.empty() || !sample.entry_requests.empty())
    throw std::logic_error("a network run admits every robot itself");
  in_network_ = std::move(sample.robots);
  coordinator_.HandOver(t);
}

// Each junction's coordinated phase at its offset + kT_c, at the first step
// at or after it.
void NetworkRunLoop::Coordinate(double t) {
  for (const CoordinationStats& s : coordinator_.Coordinate(t))
    frame_.observers.OnCoordination(s.t, s);
}

// Admission at the network's entries (docs/design.md §3.2): as RunLoop's, the
// lane's last robot, wherever it has gone on, as the leader of (6).
void NetworkRunLoop::AdmitFromQueues(double t) {
  frame_.queues.HandOver(t, [&](int lane, const TentativeRobot& cand) {
    if (cand.route.empty()) throw std::invalid_argument("a robot without a route on a network");
    const int j = IndexOf(cand.route.front().junction);
    const IntersectionController& c = coordinator_.junction(j);
    const RobotState entry{-c.geometry().lane(lane).approach_length_m, cand.v_initial};
    if (const auto leader = coordinator_.LastOnLane(j, lane)) {
      const RobotState leader_now = coordinator_.StateOnLeg(*leader, 0, t);
      if (c.AdmissionSlack(cand.params, t, entry, leader_now, coordinator_.record(*leader).params) <
          0)
        return false;
    }
    std::vector<JunctionPath> route;
    for (const RouteLeg& leg : cand.route) route.push_back({IndexOf(leg.junction), leg.lane});
    coordinator_.Admit(cand.params, std::move(route), cand.t_tentative, t, entry);
    in_network_.push_back(frame_.world.Admit(cand.params, entry, cand.route));
    ++frame_.result.robots_admitted;
    return true;
  });
}

// The leg of its route on which the world reports a robot: the
// coordinator's, or the one before or after where the world and the plan
// round the split differently.
int NetworkRunLoop::LegOfReport(const RobotReport& report) const {
  const std::vector<JunctionPath>& route = coordinator_.route(report.id);
  const int current = coordinator_.current_leg(report.id);
  const int j = IndexOf(report.junction);
  for (int leg : {current, current - 1, current + 1})
    if (leg >= 0 && leg < static_cast<int>(route.size()) && route[leg].junction == j &&
        route[leg].lane == report.lane)
      return leg;
  throw std::logic_error("the world reports robot " + std::to_string(report.id) +
                         " on a leg its plan is not near");
}

// Each robot follows its current junction's plan. Where the world and the
// plan round a split differently, the world gets the plan in the coordinate
// of the leg it reports, and the run records the robot where the controller
// has it (the same place: x_current = x_reported + origin_reported −
// origin_current), so that every row agrees with its junction's record.
void NetworkRunLoop::Command(double t) {
  frame_.world.CountRobotSteps(in_network_.size());
  plans_.Clear();
  step_robots_.clear();
  shifted_.clear();
  for (RobotReport& o : in_network_) {
    const int current = coordinator_.current_leg(o.id);
    const int reported = LegOfReport(o);
    const Trajectory& plan = coordinator_.PlanOf(o.id);
    const Trajectory* followed = &plan;
    if (reported != current) {
      const double shift =
          coordinator_.LegOrigin(o.id, current) - coordinator_.LegOrigin(o.id, reported);
      followed = &shifted_.emplace(o.id, plan.ShiftedBy(shift)).first->second;
      const JunctionPath& leg = coordinator_.route(o.id)[current];
      o.junction = network_.junctions[leg.junction].junction_id;
      o.lane = leg.lane;
      o.state.x -= shift;
    }
    StepRobot s{&o, &coordinator_.record(o.id), plan.AccelAt(t), {}};
    if (world_state_) s.planned = plan.At(t);
    step_robots_.push_back(s);
    plans_.Add(o.id, followed);
  }
}

// Every junction's monitor judges the robots the world reports in its
// region and, on each link into it, the front-most robot of the junction
// behind (NetworkMonitor); the world reports robots in order of admission,
// which is each lane's order of arrival.
void NetworkRunLoop::Monitor(double t) {
  RunResult& result = frame_.result;
  std::vector<std::pair<int, double>> speeds;
  for (const StepRobot& s : step_robots_) {
    const RobotReport& o = *s.report;
    if (world_state_)
      result.max_tracking_error_m =
          std::max(result.max_tracking_error_m, std::abs(o.state.x - s.planned.x));
    RobotParams params = s.record->params;
    params.lane = o.lane;
    monitor_.Add(o.junction, {params, o.state, s.u});
    speeds.emplace_back(o.id, o.state.v);
  }
  monitor_.Check(t);
  liveness_.Note(t, speeds);
  frame_.observers.OnStep({t, &step_robots_, result.robots_admitted});
}

// Liveness over the network (NetworkLiveness), with the longest a robot
// waited at an entry for (6) to let it in (t_arrival − t_tentative).
nlohmann::json NetworkRunLoop::Liveness() const {
  std::pair<double, int> longest_entry_wait{0.0, -1};
  for (int j = 0; j < coordinator_.num_junctions(); ++j)
    for (const auto& [id, r] : coordinator_.junction(j).robots())
      if (coordinator_.route(id).front().junction == j &&
          r.t_arrival - r.t_tentative > longest_entry_wait.first)
        longest_entry_wait = {r.t_arrival - r.t_tentative, id};
  return liveness_.Json(frame_.result.end_time_s, in_network_.size(), frame_.queues.size(),
                        longest_entry_wait, frame_.result.solver.max_deferral_streak);
}

bool NetworkRunLoop::Complete(double t) const {
  return t >= frame_.settings.duration_s - 1e-9 && frame_.queues.empty() && in_network_.empty();
}

RunResult NetworkRunLoop::Finish(long long steps) {
  const LoopSettings& s = frame_.settings;
  RunResult& result = frame_.result;
  result.end_time_s = static_cast<double>(steps) * s.step_s;
  // Per robot over the network: from its entry to its last junction's exit,
  // and the distance along its route covered in T_h from its entry.
  std::map<int, RobotRecord> robots;
  std::vector<RobotOutcome> outcomes;
  for (int j = 0; j < coordinator_.num_junctions(); ++j) {
    const IntersectionController& c = coordinator_.junction(j);
    for (const auto& [id, first] : c.robots()) {
      const std::vector<JunctionPath>& route = coordinator_.route(id);
      if (route.front().junction != j) continue;
      RobotRecord merged = first;
      const RobotRecord& last = coordinator_.record(id);
      const bool on_last_leg = coordinator_.current_leg(id) + 1 == static_cast<int>(route.size());
      merged.t_exit = on_last_leg ? last.t_exit : std::nullopt;
      const double t_h = first.t_arrival + s.controller.horizon_s;
      int leg_then = 0;
      for (int leg = 1; leg <= coordinator_.current_leg(id); ++leg)
        if (coordinator_.junction(route[leg].junction).robot(id).t_arrival <= t_h) leg_then = leg;
      const RobotRecord& then = coordinator_.junction(route[leg_then].junction).robot(id);
      const double progress =
          then.StateAt(t_h).x + coordinator_.LegOrigin(id, leg_then) - first.arrival_state.x;
      outcomes.push_back({first.params.priority, first.t_arrival, progress, merged.t_exit});
      if (merged.t_exit && *merged.t_exit <= result.end_time_s) ++result.robots_exited;
      for (size_t leg = 0;
           leg < route.size() && static_cast<int>(leg) <= coordinator_.current_leg(id); ++leg) {
        const RobotRecord& r = coordinator_.junction(route[leg].junction).robot(id);
        result.legs.push_back({id, network_.junctions[route[leg].junction].junction_id,
                               route[leg].lane, r.t_arrival, r.t_enter, r.t_exit, r.t_coord});
      }
      robots.emplace(id, std::move(merged));
    }
  }
  std::sort(result.legs.begin(), result.legs.end(), [](const LegTimes& a, const LegTimes& b) {
    return a.robot != b.robot ? a.robot < b.robot : a.t_arrival < b.t_arrival;
  });
  result.metrics = EvaluateStream(outcomes, s.warmup_s, s.duration_s);
  for (int j = 0; j < coordinator_.num_junctions(); ++j) {
    const IntersectionController& c = coordinator_.junction(j);
    result.junctions.push_back(
        ResultOf(network_.junctions[j].junction_id, c, s, result.end_time_s));
    const SolverCounters& n = c.counters();
    AccumulateSolves(result.solver, n);
    result.solver.fallbacks += n.fallbacks;
    result.solver.unsafe_fallbacks += n.unsafe_fallbacks;
    if (n.max_deferral_streak > result.solver.max_deferral_streak) {
      result.solver.max_deferral_streak = n.max_deferral_streak;
      result.solver.max_deferral_streak_robot = n.max_deferral_streak_robot;
      result.solver.max_deferral_streak_causes = n.max_deferral_streak_causes;
    }
  }
  return frame_.Finish(robots, monitor_.counts(), {{"liveness", Liveness()}});
}

RunResult RunNetworkStream(const Network& chained, const std::vector<ChainedLink>& links,
                           Backend& backend, const TrajectorySolver& solver,
                           CoordinationStrategy& strategy,
                           const std::vector<TentativeRobot>& stream, const RunSpec& spec,
                           const std::vector<RunObserver*>& observers) {
  return NetworkRunLoop(chained, links, backend, solver, strategy, stream, spec, observers).Run();
}

}  // namespace intman
