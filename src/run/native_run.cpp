#include "run/native_run.hpp"

#include <algorithm>
#include <cmath>
#include <deque>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "intman/safety_monitor.hpp"
#include "intman/stream_metrics.hpp"
#include "run/network_watch.hpp"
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

// Per managed junction, its robots' legs there (RobotRecord::junction), those
// that left its intersection by end_time_s, and the metrics over their
// outcomes (outcomes[i] is the i-th leg's; docs/design.md §11.1).
std::vector<JunctionResult> ByJunction(const Network& network,
                                       const std::vector<const RobotRecord*>& legs,
                                       const std::vector<RobotOutcome>& outcomes,
                                       const LoopSettings& s, double end_time_s) {
  std::map<std::string, JunctionResult> junctions;
  std::map<std::string, std::vector<RobotOutcome>> junction_outcomes;
  for (const SumoIntersection& j : network.junctions) {
    junctions[j.junction_id];
    junction_outcomes[j.junction_id];
  }
  auto outcome = outcomes.begin();
  for (const RobotRecord* r : legs) {
    JunctionResult& j = junctions[r->junction];
    ++j.robots_admitted;
    if (r->t_exit && *r->t_exit <= end_time_s) ++j.robots_exited;
    junction_outcomes[r->junction].push_back(*outcome++);
  }
  std::vector<JunctionResult> results;
  for (auto& [junction, j] : junctions) {
    j.junction = junction;
    j.metrics = EvaluateStream(junction_outcomes.at(junction), s.warmup_s, s.duration_s);
    results.push_back(std::move(j));
  }
  return results;
}

// What the run saw of one robot, on the leg of its route it is on.
struct Track {
  RobotState last;        // at t_last, in its current leg's coordinate
  double t_last = 0.0;    // [s]
  size_t leg = 0;         // its current leg (0 on one junction)
  double origin_m = 0.0;  // the current leg's x = 0 in the first leg's coordinate [m]
  // Per leg, x(t_A + T_h) in the first leg's coordinate, once sampled.
  std::vector<std::optional<double>> x_at_horizon;
};

// The world-driven loop (RunWorldDrivenStream) on RunFrame's skeleton. Each
// step: sample (the robots SUMO has, arrivals recorded) -> record (event
// times, hand-overs and J's samples) -> monitor (the previous sample's rows,
// now that this one gives their u); SUMO coordinates, admits and commands on
// its own, and before it steps the run asks it to insert the robots that
// are due. On a network a robot has a record per leg: the world reports it
// on its next leg past each link's split (network/network.hpp), which is
// where that leg's record starts, at the instant inside the step at which
// the sampled motion passes the split.
class WorldDrivenLoop final : private LoopSteps {
 public:
  WorldDrivenLoop(const Network& network, const std::vector<ChainedLink>& links, Backend& backend,
                  const std::vector<TentativeRobot>& stream, const RunSpec& spec,
                  const std::vector<RunObserver*>& observers)
      : network_(network),
        links_(links),
        frame_(backend, stream, spec, observers),
        monitor_(network, links, /*tracking_bound_m=*/0.0) {
    for (const auto& r : stream) tentative_[r.params.id] = &r;
    for (const ChainedLink& l : links)
      link_out_.emplace(std::make_pair(l.from_junction, l.from_path), &l);
    horizon_steps_ = std::llround(frame_.settings.controller.horizon_s / frame_.settings.step_s);
  }
  RunResult Run();

 private:
  bool Step(double t, WorldSample& sample) override;
  void BeforeWorldStep(double t) override;
  const PlanTable& plans() const override { return no_plans_; }
  bool several_junctions() const { return network_.junctions.size() > 1; }
  const std::string& FirstJunction(const TentativeRobot& robot) const;
  const Geometry& GeometryOf(const std::string& junction) const;
  void RecordArrivals(double t, const std::vector<RobotArrival>& arrivals);
  void RecordEvents(double t, const std::vector<RobotReport>& robots);
  void HandOver(const RobotReport& o, double u, Track& track, std::deque<RobotRecord>& legs);
  const RobotRecord& RecordOf(const RobotReport& o) const;
  void Monitor(const std::vector<RobotReport>* now);
  bool Complete(double t) const;
  RunResult Finish(long long steps);
  nlohmann::json Liveness() const;

  const Network& network_;
  const std::vector<ChainedLink>& links_;
  RunFrame frame_;
  NetworkMonitor monitor_;
  NetworkLiveness liveness_;
  std::map<std::pair<std::string, int>, const ChainedLink*> link_out_;  // (junction, path)
  long long horizon_steps_ = 0;                                         // T_h in steps
  std::map<int, const TentativeRobot*> tentative_;  // robot -> its entry in the stream
  std::map<int, std::deque<RobotRecord>> legs_;     // per robot, a record per leg reached
  std::map<int, Track> tracks_;
  int requested_ = 0;               // insertions asked of SUMO
  std::vector<RobotReport> shown_;  // the robots of the previous sample, rows still to write
  double t_shown_ = 0.0;
  const PlanTable no_plans_;  // SUMO's own logic drives every robot
  std::vector<StepRobot> step_robots_;
};

// A robot without a route, or whose route names no junction (a stream drawn
// on a bare geometry), is the only junction's.
const std::string& WorldDrivenLoop::FirstJunction(const TentativeRobot& robot) const {
  if (robot.route.empty() || robot.route.front().junction.empty())
    return OnlyJunction(network_).junction_id;
  return robot.route.front().junction;
}

const Geometry& WorldDrivenLoop::GeometryOf(const std::string& junction) const {
  for (const SumoIntersection& j : network_.junctions)
    if (j.junction_id == junction) return j.geometry;
  throw std::logic_error("the world reports a robot at junction '" + junction +
                         "', which the run does not manage");
}

RunResult WorldDrivenLoop::Run() {
  if (several_junctions())
    frame_.Start(network_.junctions.front().geometry, /*world_state=*/true, /*has_plans=*/false,
                 &network_, &links_);
  else
    frame_.Start(OnlyJunction(network_).geometry, /*world_state=*/true, /*has_plans=*/false);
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
    RobotRecord r;
    r.params = a.params;
    const TentativeRobot& tentative = *tentative_.at(a.params.id);
    r.t_tentative = tentative.t_tentative;
    r.junction = FirstJunction(tentative);
    r.t_arrival = t;
    r.arrival_state = a.state;
    r.phase = Phase::kCoordinated;  // SUMO's own logic from the start (native_run.hpp)
    r.t_coord = t;
    r.plan = Trajectory::ConstantSpeed(t, a.state);
    legs_[a.params.id] = {std::move(r)};
    tracks_[a.params.id] = {a.state, t, 0, 0.0, {std::nullopt}};
    ++frame_.result.robots_admitted;
  }
}

// Event times, hand-overs and J's samples, between the previous sample and
// this one.
void WorldDrivenLoop::RecordEvents(double t, const std::vector<RobotReport>& robots) {
  const double dt = frame_.settings.step_s;
  const double horizon_s = frame_.settings.controller.horizon_s;
  for (const RobotReport& o : robots) {
    std::deque<RobotRecord>& legs = legs_.at(o.id);
    Track& track = tracks_.at(o.id);
    const double u = (o.state.v - track.last.v) / dt;
    if (o.junction != legs.back().junction || o.lane != legs.back().params.lane)
      HandOver(o, u, track, legs);
    RobotRecord& r = legs.back();
    const double exit_x =
        GeometryOf(r.junction).lane(r.params.lane).intersection_length_m + r.params.length_m;
    if (!r.t_enter && o.state.x > 0.0)
      r.t_enter = CrossingTime(track.t_last, dt, track.last.x, track.last.v, u, 0.0);
    if (!r.t_exit && o.state.x >= exit_x)
      r.t_exit = CrossingTime(track.t_last, dt, track.last.x, track.last.v, u, exit_x);
    // J's sample of each leg: its first leg's at the step T_h after arrival;
    // a later one's (which arrives inside a step) inside the step that
    // reaches t_A + T_h, by the step's constant acceleration.
    if (std::llround((t - legs.front().t_arrival) / dt) == horizon_steps_)
      track.x_at_horizon[0] = o.state.x + track.origin_m;
    for (size_t leg = 1; leg < legs.size(); ++leg)
      if (!track.x_at_horizon[leg] && t >= legs[leg].t_arrival + horizon_s) {
        const double into = legs[leg].t_arrival + horizon_s - track.t_last;
        track.x_at_horizon[leg] =
            track.last.x + track.origin_m + track.last.v * into + 0.5 * u * into * into;
      }
    track.last = o.state;
    track.t_last = t;
  }
}

// The world reports robot o on its next leg: past the split of the link out
// of its current one, now in the next junction's coordinate (x − Δ). Its
// record there starts where the sampled motion passed the split.
void WorldDrivenLoop::HandOver(const RobotReport& o, double u, Track& track,
                               std::deque<RobotRecord>& legs) {
  const RobotRecord from = legs.back();
  const std::vector<RouteLeg>& route = tentative_.at(o.id)->route;
  const auto link = link_out_.find({from.junction, from.params.lane});
  if (link == link_out_.end() || track.leg + 1 >= route.size() ||
      route[track.leg + 1].junction != o.junction || route[track.leg + 1].lane != o.lane)
    throw std::logic_error("the world reports robot " + std::to_string(o.id) + " at junction '" +
                           o.junction + "' lane path " + std::to_string(o.lane) +
                           ", not the next leg of its route");
  const ChainedLink& l = *link->second;
  const double dt = frame_.settings.step_s;
  // Past the split it is past the zone (its rear too): where it got there in
  // this very step, its events at the junction behind are in it.
  RobotRecord& behind = legs.back();
  const double exit_x = GeometryOf(behind.junction).lane(behind.params.lane).intersection_length_m +
                        behind.params.length_m;
  if (!behind.t_enter)
    behind.t_enter = CrossingTime(track.t_last, dt, track.last.x, track.last.v, u, 0.0);
  if (!behind.t_exit)
    behind.t_exit = CrossingTime(track.t_last, dt, track.last.x, track.last.v, u, exit_x);
  const double t_hand = CrossingTime(track.t_last, dt, track.last.x, track.last.v, u, l.split_m);
  RobotRecord next;
  next.params = from.params;
  next.params.lane = o.lane;
  next.junction = o.junction;
  next.t_tentative = from.t_tentative;
  next.t_arrival = t_hand;
  next.arrival_state = {l.split_m - l.offset_m, track.last.v + u * (t_hand - track.t_last)};
  next.phase = Phase::kCoordinated;
  next.t_coord = t_hand;
  next.plan = Trajectory::ConstantSpeed(t_hand, next.arrival_state);
  legs.push_back(std::move(next));
  track.last.x -= l.offset_m;
  track.origin_m += l.offset_m;
  ++track.leg;
  track.x_at_horizon.emplace_back();
}

// The record of the leg a report is on (the current one, or the one before
// for the previous sample's rows of a robot handed over since).
const RobotRecord& WorldDrivenLoop::RecordOf(const RobotReport& o) const {
  const std::deque<RobotRecord>& legs = legs_.at(o.id);
  for (auto it = legs.rbegin(); it != legs.rend(); ++it)
    if (it->junction == o.junction && it->params.lane == o.lane) return *it;
  throw std::logic_error("robot " + std::to_string(o.id) +
                         " reported on a leg it has no record of");
}

// The rows of the previous sample, now that `now` (this one; null after the
// last) gives their u: judged by the monitors and told to the observers.
void WorldDrivenLoop::Monitor(const std::vector<RobotReport>* now) {
  if (shown_.empty()) return;
  const double dt = frame_.settings.step_s;
  step_robots_.clear();
  std::vector<std::pair<int, double>> speeds;
  for (const RobotReport& o : shown_) {
    double u = 0.0;
    if (now)
      for (const RobotReport& n : *now)
        if (n.id == o.id) u = (n.state.v - o.state.v) / dt;
    const RobotRecord& r = RecordOf(o);
    step_robots_.push_back({&o, &r, u, {}});
    monitor_.Add(o.junction, {r.params, o.state, u});
    speeds.emplace_back(o.id, o.state.v);
  }
  monitor_.Check(t_shown_);
  liveness_.Note(t_shown_, speeds);
  frame_.observers.OnStep({t_shown_, &step_robots_, frame_.result.robots_admitted});
}

bool WorldDrivenLoop::Complete(double t) const {
  return t >= frame_.settings.duration_s - 1e-9 && frame_.queues.empty() &&
         requested_ == frame_.result.robots_admitted && shown_.empty();
}

// SUMO inserts each robot when its own insertion rules allow.
void WorldDrivenLoop::BeforeWorldStep(double t) {
  frame_.queues.HandOver(t, [&](int lane, const TentativeRobot& cand) {
    const Geometry& g = GeometryOf(FirstJunction(cand));
    frame_.world.Admit(cand.params, {-g.lane(lane).approach_length_m, cand.v_initial}, cand.route);
    ++requested_;
    return true;
  });
}

// Liveness over the network (NetworkLiveness): no deferrals, SUMO decides.
nlohmann::json WorldDrivenLoop::Liveness() const {
  std::pair<double, int> longest_entry_wait{0.0, -1};
  for (const auto& [id, legs] : legs_)
    if (legs.front().t_arrival - legs.front().t_tentative > longest_entry_wait.first)
      longest_entry_wait = {legs.front().t_arrival - legs.front().t_tentative, id};
  const size_t waiting =
      frame_.queues.size() + static_cast<size_t>(requested_ - frame_.result.robots_admitted);
  return liveness_.Json(frame_.result.end_time_s, shown_.size(), waiting, longest_entry_wait, 0);
}

RunResult WorldDrivenLoop::Finish(long long steps) {
  Monitor(nullptr);  // robots still in the RoI at the drain limit
  const LoopSettings& s = frame_.settings;
  RunResult& result = frame_.result;
  result.end_time_s = static_cast<double>(steps) * s.step_s;
  // Per robot over its route: from its entry to its last junction's exit,
  // and the distance along its route covered in T_h (constant speed past the
  // last sample, as a plan is extended); per leg the same from its arrival.
  std::map<int, RobotRecord> records;
  std::vector<RobotOutcome> outcomes, leg_outcomes;
  std::vector<const RobotRecord*> leg_records;
  for (const auto& [id, legs] : legs_) {
    const Track& track = tracks_.at(id);
    const size_t route_legs = std::max<size_t>(1, tentative_.at(id)->route.size());
    std::vector<double> origin{0.0};  // each leg's x = 0 in the first leg's coordinate
    for (size_t leg = 1; leg < legs.size(); ++leg)
      origin.push_back(origin.back() +
                       link_out_.at({legs[leg - 1].junction, legs[leg - 1].params.lane})->offset_m);
    for (size_t leg = 0; leg < legs.size(); ++leg) {
      const RobotRecord& r = legs[leg];
      const double x_h = track.x_at_horizon[leg].value_or(
          track.last.x + track.origin_m +
          track.last.v * (r.t_arrival + s.controller.horizon_s - track.t_last));
      leg_outcomes.push_back(
          {r.params.priority, r.t_arrival, x_h - (r.arrival_state.x + origin[leg]), r.t_exit});
      leg_records.push_back(&r);
      if (several_junctions())
        result.legs.push_back(
            {id, r.junction, r.params.lane, r.t_arrival, r.t_enter, r.t_exit, r.t_coord});
    }
    RobotRecord merged = legs.front();
    merged.t_exit = legs.size() == route_legs ? legs.back().t_exit : std::nullopt;
    if (merged.t_exit && *merged.t_exit <= result.end_time_s) ++result.robots_exited;
    outcomes.push_back({merged.params.priority, merged.t_arrival,
                        leg_outcomes[leg_outcomes.size() - legs.size()].progress_m, merged.t_exit});
    records.emplace(id, std::move(merged));
  }
  result.metrics = EvaluateStream(outcomes, s.warmup_s, s.duration_s);
  result.junctions = ByJunction(network_, leg_records, leg_outcomes, s, result.end_time_s);
  // Asked of SUMO, not inserted.
  nlohmann::json extra{{"robots_waiting_for_sumo", requested_ - result.robots_admitted}};
  if (several_junctions()) extra["liveness"] = Liveness();
  return frame_.Finish(records, monitor_.counts(), extra);
}

}  // namespace

RunResult RunWorldDrivenStream(const Network& network, const std::vector<ChainedLink>& links,
                               Backend& backend, const std::vector<TentativeRobot>& stream,
                               const RunSpec& spec, const std::vector<RunObserver*>& observers) {
  return WorldDrivenLoop(network, links, backend, stream, spec, observers).Run();
}

}  // namespace intman
