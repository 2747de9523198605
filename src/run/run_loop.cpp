#include "run/run_loop.hpp"

#include <algorithm>
#include <cmath>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>

#include "intman/stream_metrics.hpp"
#include "run/fault_costs.hpp"

namespace intman {
namespace {

// Within this distance [m] and speed [m/s] of its plan, a robot's reported
// state is taken to be the plan's. Worlds that track exactly (the kinematic
// integrator, SUMO with setSpeed) differ from the plan only by the rounding of
// their own arithmetic (about 1e-13 m). Planning from that rounding would make
// each solve differ at the solver's tolerance and, hundreds of solves later,
// flip a discrete decision (an entry one plan step later), so the same
// scenario would give different runs in two exact worlds. Real deviations (lab
// robots: centimetres) are far above it and always come from the world; the
// outputs always record what the world reported.
constexpr double kExactTrackingTolerance = 1e-9;

RobotState PlanningState(const RobotRecord& robot, double t, const RobotReport& report) {
  const RobotState planned = robot.plan.At(t);
  if (std::abs(report.state.x - planned.x) <= kExactTrackingTolerance &&
      std::abs(report.state.v - planned.v) <= kExactTrackingTolerance)
    return planned;
  return report.state;
}

bool ArrivesNow(const WorldSample& sample, int id) {
  return std::any_of(sample.arrivals.begin(), sample.arrivals.end(),
                     [&](const RobotArrival& a) { return a.params.id == id; });
}

// The closures the world told of, as the controller plans against them: in
// a world whose robots track their plans within b, a stretch b wider at each
// end, as the conflict zones are padded (a closed zone, [0, w] of its lane,
// is padded already; docs/design.md §17.4).
std::vector<ClosedStretch> ClosedStretches(const std::vector<ClosureNotice>& notices,
                                           const Geometry& geometry, double tracking_bound_m) {
  std::vector<ClosedStretch> out;
  for (const ClosureNotice& n : notices)
    for (const LaneStretch& s : n.region) {
      const bool zone = s.from_m == 0.0 && s.to_m == geometry.lane(s.lane).intersection_length_m;
      const double pad = zone ? 0.0 : tracking_bound_m;
      // A stretch of the approach stays one (a stop line, not a zone's wait),
      // and one past the stop line x = 0 starts no earlier than it: a robot
      // waiting there is before it.
      const double to = s.to_m <= 0.0 ? std::min(0.0, s.to_m + pad) : s.to_m + pad;
      const double from = s.from_m >= 0.0 ? std::max(0.0, s.from_m - pad) : s.from_m - pad;
      out.push_back({s.lane, from, to, n.start_s, n.end_s});
    }
  return out;
}

}  // namespace

double CoordinationPeriod(const LoopSettings& s) {
  const double period = s.controller.coordination_period_s;
  const long long steps_per_period = std::llround(period / s.step_s);
  if (steps_per_period < 1 ||
      std::abs(static_cast<double>(steps_per_period) * s.step_s - period) > 1e-9)
    throw std::invalid_argument("simulation step must divide the coordination period");
  return period;
}

std::unique_ptr<TrajectorySolver> MakeFallbackSolver(const std::string& name,
                                                     const TrajectorySolver& solver) {
  if (name == "none" || name == solver.name()) return nullptr;
  return MakeSolver(name);
}

JunctionControl::JunctionControl(const Geometry& geometry, const LoopSettings& settings,
                                 const TrajectorySolver& solver, CoordinationStrategy& strategy,
                                 const TrajectorySolver* fallback_solver, RunObserver& observers)
    : controller(geometry, settings.controller, solver, strategy), monitor(geometry) {
  if (fallback_solver) controller.SetFallbackSolver(fallback_solver);
  monitor.SetTrackingBound(settings.judged_tracking_bound_m);
  controller.SetSolveObserver(
      [&observers](const TrajectoryProblem& p, const SolveResult& r) { observers.OnSolve(p, r); });
}

namespace {

// The control of every managed junction, each robot's record naming its junction.
JunctionControl& AddControls(JunctionControls& controls, const Network& network,
                             const LoopSettings& settings, const TrajectorySolver& solver,
                             CoordinationStrategy& strategy, const TrajectorySolver* fallback,
                             RunObserver& observers) {
  const SumoIntersection& only = OnlyJunction(network);
  auto [it, added] = controls.try_emplace(only.junction_id, only.geometry, settings, solver,
                                          strategy, fallback, observers);
  it->second.controller.SetJunction(only.junction_id);
  return it->second;
}

}  // namespace

JunctionResult ResultOf(const std::string& junction, const IntersectionController& c,
                        const LoopSettings& s, double end_time_s) {
  JunctionResult j{junction, static_cast<int>(c.robots().size()), 0,
                   EvaluateStream(c.robots(), s.warmup_s, s.duration_s, s.controller.horizon_s)};
  for (const auto& [id, r] : c.robots())
    if (r.t_exit && *r.t_exit <= end_time_s) ++j.robots_exited;
  return j;
}

RunLoop::RunLoop(const Network& network, Backend& backend, const TrajectorySolver& solver,
                 CoordinationStrategy& strategy, const std::vector<TentativeRobot>& stream,
                 const RunSpec& spec, const std::vector<RunObserver*>& observers)
    : geometry_(OnlyJunction(network).geometry),
      frame_(backend, stream, spec, observers),
      world_state_(backend.reports_world_state()),
      period_s_(CoordinationPeriod(frame_.settings)),
      fallback_solver_(MakeFallbackSolver(frame_.settings.fallback_solver, solver)),
      junction_(AddControls(junctions_, network, frame_.settings, solver, strategy,
                            fallback_solver_.get(), frame_.observers)) {
  frame_.summary.SetSolvers(solver.name(),
                            fallback_solver_ ? fallback_solver_->name() : std::string("none"));
}

RunResult RunLoop::Run() {
  frame_.Start(geometry_, world_state_, /*has_plans=*/true);
  return Finish(frame_.Drive(*this));
}

bool RunLoop::Step(double t, WorldSample& sample) {
  Sample(t, sample);
  Coordinate(t);
  Admit(t, sample);
  Command(t);
  Monitor(t);
  return Complete(t);
}

// The robots the world reports, the controller's supervision of them
// (docs/design.md §17.4), and the state the controller plans each from.
void RunLoop::Sample(double t, WorldSample& sample) {
  in_roi_ = std::move(sample.robots);
  state_of_.clear();
  std::map<int, RobotState> reported;
  for (const auto& o : in_roi_)
    if (!ArrivesNow(sample, o.id)) reported.emplace(o.id, o.state);
  const Supervision supervision = junction_.controller.Supervise(
      t, reported,
      ClosedStretches(sample.closures, geometry_, frame_.settings.judged_tracking_bound_m));
  if (!supervision.empty()) frame_.observers.OnSupervision(t, supervision);
  for (const auto& o : in_roi_) {
    if (ArrivesNow(sample, o.id)) continue;  // admitted below
    const RobotRecord& r = junction_.controller.robot(o.id);
    state_of_.emplace_back(
        o.id, frame_.settings.plan_from_predictions ? r.StateAt(t) : PlanningState(r, t, o));
    std::erase(pending_entries_, o.id);  // it has entered
  }
}

// The control of a robot's first junction (route[0].junction); a robot
// without one (a stream drawn on a bare geometry) is the only junction's.
JunctionControl& RunLoop::ControlOf(const std::vector<RouteLeg>& route) {
  if (route.empty()) return junction_;
  const auto it = junctions_.find(route.front().junction);
  if (it != junctions_.end()) return it->second;
  if (junctions_.size() == 1 && route.front().junction.empty()) return junction_;
  throw std::invalid_argument("robot for junction '" + route.front().junction +
                              "', which the run does not manage");
}

const RobotState* RunLoop::PlanningStateOf(int id) const {
  for (const auto& [robot, state] : state_of_)
    if (robot == id) return &state;
  return nullptr;
}

// Coordination comes first: a robot admitted at kT_c is not in V_p(k) and
// must plan against its leader's new plan, not the one it is about to
// replace. With a lead (paper §VI), phase k is computed at the first step at
// or after kT_c - lead, for kT_c, from the states the plans predict then.
void RunLoop::Coordinate(double t) {
  const LoopSettings& s = frame_.settings;
  const double t_coord = static_cast<double>(next_coordination_) * period_s_;
  if (!(t + s.coordination_lead_s + 1e-9 >= t_coord)) return;
  const int k = next_coordination_++;
  const bool predicted = s.plan_from_predictions || s.coordination_lead_s > 0.0;
  const auto observed = [&](int id) -> std::optional<RobotState> {
    const RobotState* state = predicted ? nullptr : PlanningStateOf(id);
    if (!state) return std::nullopt;
    return *state;
  };
  for (auto& [junction, control] : junctions_) {
    const CoordinationStats stats = control.controller.Coordinate(k, t_coord, observed);
    if (!control.controller.last_release().empty())
      frame_.observers.OnSupervision(t_coord, control.controller.last_release());
    frame_.observers.OnCoordination(t_coord, stats);
  }
}

void RunLoop::Admit(double t, const WorldSample& sample) {
  AdmitArrivals(t, sample.arrivals);
  AnswerEntryRequests(t, sample.entry_requests);
  AdmitFromQueues(t);
  GuardClosedApproaches(t);
}

// Once every plan of the step is made: closed stretches of approaches as stop
// lines (docs/design.md §17.4).
void RunLoop::GuardClosedApproaches(double t) {
  std::map<int, RobotState> reported;
  for (const auto& o : in_roi_) reported.emplace(o.id, o.state);
  const Supervision s = junction_.controller.GuardClosedApproaches(t, reported);
  if (!s.empty()) frame_.observers.OnSupervision(t, s);
}

// Robots that came into the RoI on their own are there whatever (6) says:
// the controller plans for them as they are (the monitor judges).
void RunLoop::AdmitArrivals(double t, const std::vector<RobotArrival>& arrivals) {
  for (const RobotArrival& a : arrivals) {
    junction_.controller.Admit(a.params, t, t, a.state);
    state_of_.emplace_back(a.params.id, a.state);
    ++frame_.result.robots_admitted;
  }
}

// Robots that ask to enter at a later step (lab robots, which need their
// plan before they get there): admitted now, with a plan from their entry,
// when Grants says so; the world is told either way.
void RunLoop::AnswerEntryRequests(double t, const std::vector<EntryRequest>& requests) {
  for (const EntryRequest& q : requests) {
    const bool granted = Grants(q, t);
    if (granted) {
      junction_.controller.Admit(q.params, q.t_entry_s, q.t_entry_s, q.entry);
      pending_entries_.push_back(q.params.id);
      ++frame_.result.robots_admitted;
    }
    frame_.world.AnswerEntry(q.params.id, granted);
  }
}

// An entry is granted when (6) will hold then against the lane's last robot
// as planned, within the arrival window, and when it lies between the last
// coordinated phase computed and the next: before it, the leader's plan is
// not the one it follows then; after the next, the provisional plan would
// miss the leader's new one.
bool RunLoop::Grants(const EntryRequest& q, double t) const {
  const double next_coordination_s = static_cast<double>(next_coordination_) * period_s_;
  if (!(q.t_entry_s > t + 1e-9 && q.t_entry_s < frame_.settings.duration_s - 1e-9 &&
        q.t_entry_s < next_coordination_s - 1e-9 &&
        q.t_entry_s >= next_coordination_s - period_s_ - 1e-9))
    return false;
  const IntersectionController& c = junction_.controller;
  const auto leader = c.LastOnLane(q.params.lane);
  if (!leader) return true;
  const RobotRecord& lr = c.robot(*leader);
  return c.AdmissionSlack(q.params, q.t_entry_s, q.entry, lr.plan.At(q.t_entry_s), lr.params) >= 0;
}

// Admission (docs/design.md §3.2): at the first step at or after the tentative time at
// which (6) holds against the previous robot of the lane; lanes queue in order.
void RunLoop::AdmitFromQueues(double t) {
  frame_.queues.HandOver(t, [&](int lane, const TentativeRobot& cand) {
    IntersectionController& c = ControlOf(cand.route).controller;
    const RobotState entry{-geometry_.lane(lane).approach_length_m, cand.v_initial};
    if (auto leader = c.LastOnLane(lane)) {
      const RobotState* planned = PlanningStateOf(*leader);
      const RobotState leader_now = planned ? *planned : c.robot(*leader).StateAt(t);
      if (c.AdmissionSlack(cand.params, t, entry, leader_now, c.robot(*leader).params) < 0)
        return false;
    }
    in_roi_.push_back(frame_.world.Admit(cand.params, entry, cand.route));
    c.Admit(cand.params, cand.t_tentative, t, entry);
    state_of_.emplace_back(cand.params.id, entry);
    ++frame_.result.robots_admitted;
    return true;
  });
}

// The plan each robot follows until the next step (robots granted an entry
// that has not come yet included), and the rows the observers get.
void RunLoop::Command(double t) {
  frame_.world.CountRobotSteps(in_roi_.size());
  plans_.Clear();
  step_robots_.clear();
  spliced_.clear();
  for (const auto& o : in_roi_) {
    const RobotRecord& r = junction_.controller.robot(o.id);
    const Trajectory& plan = Followed(o.id, t);
    StepRobot s{&o, &r, plan.AccelAt(t), {}};
    if (world_state_) s.planned = plan.At(t);
    step_robots_.push_back(s);
    plans_.Add(o.id, &plan);
  }
  for (int id : pending_entries_) plans_.Add(id, &Followed(id, t));
}

// Plan splicing: a plan computed ahead (a coordinated phase before kT_c)
// starts later than now; until then the robot follows the plan it replaces.
const Trajectory& RunLoop::Followed(int id, double t) {
  const RobotRecord& r = junction_.controller.robot(id);
  if (r.plan.start_time() <= t + 1e-9 || r.history.empty()) return r.plan;
  return spliced_.emplace(id, Trajectory::Concatenate(r.history.back(), r.plan)).first->second;
}

// The safety monitor's judgement of the step, the tracking error (worlds
// with their own state: max |x - x_plan|), and the observers' step.
void RunLoop::Monitor(double t) {
  RunResult& result = frame_.result;
  monitored_.clear();
  for (const StepRobot& s : step_robots_) {
    if (world_state_)
      result.max_tracking_error_m =
          std::max(result.max_tracking_error_m, std::abs(s.report->state.x - s.planned.x));
    monitored_.push_back({s.record->params, s.report->state, s.u});
  }
  junction_.monitor.Check(t, monitored_);
  frame_.observers.OnStep({t, &step_robots_, result.robots_admitted});
}

bool RunLoop::Complete(double t) const {
  return t >= frame_.settings.duration_s - 1e-9 && frame_.queues.empty() && in_roi_.empty() &&
         pending_entries_.empty();
}

RunResult RunLoop::Finish(long long steps) {
  const LoopSettings& s = frame_.settings;
  RunResult& result = frame_.result;
  const IntersectionController& c = junction_.controller;
  result.end_time_s = static_cast<double>(steps) * s.step_s;
  for (const auto& [id, r] : c.robots())
    if (r.t_exit && *r.t_exit <= result.end_time_s) ++result.robots_exited;
  result.metrics = EvaluateStream(c.robots(), s.warmup_s, s.duration_s, s.controller.horizon_s);
  result.solver = c.counters();
  for (const auto& [junction, control] : junctions_)
    result.junctions.push_back(ResultOf(junction, control.controller, s, result.end_time_s));
  nlohmann::json extra = nlohmann::json::object();
  if (const auto& costs = frame_.settings.spec->fault_costs) {
    costs->Compute(c.robots(), result.end_time_s);
    extra["fault_costs"] = costs->Summary();
  }
  return frame_.Finish(c.robots(), junction_.monitor.counts(), extra);
}

RunResult RunStream(const Network& network, Backend& backend, const TrajectorySolver& solver,
                    CoordinationStrategy& strategy, const std::vector<TentativeRobot>& stream,
                    const RunSpec& spec, const std::vector<RunObserver*>& observers) {
  return RunLoop(network, backend, solver, strategy, stream, spec, observers).Run();
}

}  // namespace intman
