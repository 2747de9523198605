#include "run/native_run.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "intman/safety_monitor.hpp"
#include "intman/stream_metrics.hpp"
#include "run/run_frame.hpp"

namespace intman {
namespace {

// The first instant in (t0, t0 + dt] at which motion from (x0, v0) with
// constant acceleration u reaches `position` (x0 < position <= x1).
double CrossingTime(double t0, double dt, double x0, double v0, double u, double position) {
  const double d = position - x0;
  double s = dt;
  if (std::abs(u) < 1e-12) {
    if (v0 > 0) s = d / v0;
  } else {
    const double disc = v0 * v0 + 2.0 * u * d;
    if (disc >= 0) s = (-v0 + std::sqrt(disc)) / u;
  }
  return t0 + std::clamp(s, 0.0, dt);
}

// Per managed junction, its robots of `records` (RobotRecord::junction), those
// that left its intersection by end_time_s, and the metrics over their
// outcomes (outcomes[i] is the i-th record's; docs/design.md §11.1).
std::vector<JunctionResult> ByJunction(const Network& network,
                                       const std::map<int, RobotRecord>& records,
                                       const std::vector<RobotOutcome>& outcomes,
                                       const LoopSettings& s, double end_time_s) {
  std::map<std::string, JunctionResult> junctions;
  std::map<std::string, std::vector<RobotOutcome>> junction_outcomes;
  for (const SumoIntersection& j : network.junctions) {
    junctions[j.junction_id];
    junction_outcomes[j.junction_id];
  }
  auto outcome = outcomes.begin();
  for (const auto& [id, r] : records) {
    JunctionResult& j = junctions[r.junction];
    ++j.robots_admitted;
    if (r.t_exit && *r.t_exit <= end_time_s) ++j.robots_exited;
    junction_outcomes[r.junction].push_back(*outcome++);
  }
  std::vector<JunctionResult> results;
  for (auto& [junction, j] : junctions) {
    j.junction = junction;
    j.metrics = EvaluateStream(junction_outcomes.at(junction), s.warmup_s, s.duration_s);
    results.push_back(std::move(j));
  }
  return results;
}

// What the run saw of one robot.
struct Track {
  RobotState last;                     // at t_last
  double t_last = 0.0;                 // [s]
  std::optional<double> x_at_horizon;  // x(t_A + T_h), once sampled
};

// The world-driven loop (RunWorldDrivenStream) on RunFrame's skeleton. Each
// step: sample (the robots SUMO has, arrivals recorded) -> record (event
// times and J's sample) -> monitor (the previous sample's rows, now that this
// one gives their u); SUMO coordinates, admits and commands on its own, and
// before it steps the run asks it to insert the robots that are due.
class WorldDrivenLoop final : private LoopSteps {
 public:
  WorldDrivenLoop(const Network& network, Backend& backend,
                  const std::vector<TentativeRobot>& stream, const RunSpec& spec,
                  const std::vector<RunObserver*>& observers)
      : network_(network),
        geometry_(OnlyJunction(network).geometry),
        frame_(backend, stream, spec, observers),
        monitor_(geometry_) {
    for (const auto& r : stream) tentative_[r.params.id] = &r;
    horizon_steps_ = std::llround(frame_.settings.controller.horizon_s / frame_.settings.step_s);
  }
  RunResult Run();

 private:
  bool Step(double t, WorldSample& sample) override;
  void BeforeWorldStep(double t) override;
  const PlanTable& plans() const override { return no_plans_; }
  void RecordArrivals(double t, const std::vector<RobotArrival>& arrivals);
  void RecordEvents(double t, const std::vector<RobotReport>& robots);
  void Monitor(const std::vector<RobotReport>* now);
  bool Complete(double t) const;
  RunResult Finish(long long steps);

  const Network& network_;
  const Geometry& geometry_;  // the only junction's
  RunFrame frame_;
  SafetyMonitor monitor_;
  long long horizon_steps_ = 0;                     // T_h in steps
  std::map<int, const TentativeRobot*> tentative_;  // robot -> its entry in the stream
  std::map<int, RobotRecord> records_;              // as a controller's, from SUMO's states
  std::map<int, Track> tracks_;
  int requested_ = 0;               // insertions asked of SUMO
  std::vector<RobotReport> shown_;  // the robots of the previous sample, rows still to write
  double t_shown_ = 0.0;
  const PlanTable no_plans_;  // SUMO's own logic drives every robot
  std::vector<StepRobot> step_robots_;
  std::vector<MonitoredRobot> monitored_;
};

RunResult WorldDrivenLoop::Run() {
  frame_.Start(geometry_, /*world_state=*/true, /*has_plans=*/false);
  return Finish(frame_.Drive(*this));
}

bool WorldDrivenLoop::Step(double t, WorldSample& sample) {
  RecordArrivals(t, sample.arrivals);
  RecordEvents(t, sample.robots);
  Monitor(&sample.robots);
  shown_ = sample.robots;
  t_shown_ = t;
  frame_.world.CountRobotSteps(shown_.size());
  return Complete(t);
}

void WorldDrivenLoop::RecordArrivals(double t, const std::vector<RobotArrival>& arrivals) {
  for (const RobotArrival& a : arrivals) {
    RobotRecord& r = records_[a.params.id];
    r.params = a.params;
    const TentativeRobot& tentative = *tentative_.at(a.params.id);
    r.t_tentative = tentative.t_tentative;
    // A robot without a route (a stream drawn on a bare geometry) is the only junction's.
    r.junction = tentative.route.empty() ? OnlyJunction(network_).junction_id
                                         : tentative.route.front().junction;
    r.t_arrival = t;
    r.arrival_state = a.state;
    r.phase = Phase::kCoordinated;  // SUMO's own logic from the start (native_run.hpp)
    r.t_coord = t;
    r.plan = Trajectory::ConstantSpeed(t, a.state);
    tracks_[a.params.id] = {a.state, t, std::nullopt};
    ++frame_.result.robots_admitted;
  }
}

// Event times and J's sample, between the previous sample and this one.
void WorldDrivenLoop::RecordEvents(double t, const std::vector<RobotReport>& robots) {
  const double dt = frame_.settings.step_s;
  for (const RobotReport& o : robots) {
    RobotRecord& r = records_.at(o.id);
    Track& track = tracks_.at(o.id);
    const double u = (o.state.v - track.last.v) / dt;
    const double exit_x = geometry_.lane(r.params.lane).intersection_length_m + r.params.length_m;
    if (!r.t_enter && o.state.x > 0.0)
      r.t_enter = CrossingTime(track.t_last, dt, track.last.x, track.last.v, u, 0.0);
    if (!r.t_exit && o.state.x >= exit_x)
      r.t_exit = CrossingTime(track.t_last, dt, track.last.x, track.last.v, u, exit_x);
    if (std::llround((t - r.t_arrival) / dt) == horizon_steps_) track.x_at_horizon = o.state.x;
    track.last = o.state;
    track.t_last = t;
  }
}

// The rows of the previous sample, now that `now` (this one; null after the
// last) gives their u: judged by the monitor and told to the observers.
void WorldDrivenLoop::Monitor(const std::vector<RobotReport>* now) {
  if (shown_.empty()) return;
  const double dt = frame_.settings.step_s;
  step_robots_.clear();
  monitored_.clear();
  for (const RobotReport& o : shown_) {
    double u = 0.0;
    if (now)
      for (const RobotReport& n : *now)
        if (n.id == o.id) u = (n.state.v - o.state.v) / dt;
    const RobotRecord& r = records_.at(o.id);
    step_robots_.push_back({&o, &r, u, {}});
    monitored_.push_back({r.params, o.state, u});
  }
  monitor_.Check(t_shown_, monitored_);
  frame_.observers.OnStep({t_shown_, &step_robots_, frame_.result.robots_admitted});
}

bool WorldDrivenLoop::Complete(double t) const {
  return t >= frame_.settings.duration_s - 1e-9 && frame_.queues.empty() &&
         requested_ == frame_.result.robots_admitted && shown_.empty();
}

// SUMO inserts each robot when its own insertion rules allow.
void WorldDrivenLoop::BeforeWorldStep(double t) {
  frame_.queues.HandOver(t, [&](int lane, const TentativeRobot& cand) {
    frame_.world.Admit(cand.params, {-geometry_.lane(lane).approach_length_m, cand.v_initial},
                       cand.route);
    ++requested_;
    return true;
  });
}

RunResult WorldDrivenLoop::Finish(long long steps) {
  Monitor(nullptr);  // robots still in the RoI at the drain limit
  const LoopSettings& s = frame_.settings;
  RunResult& result = frame_.result;
  result.end_time_s = static_cast<double>(steps) * s.step_s;
  std::vector<RobotOutcome> outcomes;
  for (auto& [id, r] : records_) {
    const Track& track = tracks_.at(id);
    // Constant speed past the last sample, as a plan is extended.
    const double x_h = track.x_at_horizon.value_or(
        track.last.x + track.last.v * (r.t_arrival + s.controller.horizon_s - track.t_last));
    if (r.t_exit && *r.t_exit <= result.end_time_s) ++result.robots_exited;
    outcomes.push_back({r.params.priority, r.t_arrival, x_h - r.arrival_state.x, r.t_exit});
  }
  result.metrics = EvaluateStream(outcomes, s.warmup_s, s.duration_s);
  result.junctions = ByJunction(network_, records_, outcomes, s, result.end_time_s);
  // Asked of SUMO, not inserted.
  return frame_.Finish(records_, monitor_.counts(),
                       {{"robots_waiting_for_sumo", requested_ - result.robots_admitted}});
}

}  // namespace

RunResult RunWorldDrivenStream(const Network& network, Backend& backend,
                               const std::vector<TentativeRobot>& stream, const RunSpec& spec,
                               const std::vector<RunObserver*>& observers) {
  return WorldDrivenLoop(network, backend, stream, spec, observers).Run();
}

}  // namespace intman
