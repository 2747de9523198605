#include "run/native_run.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <deque>
#include <map>
#include <optional>

#include <fmt/format.h>

#include "intman/safety_monitor.hpp"
#include "intman/stream_metrics.hpp"
#include "run/run_loop.hpp"
#include "util/input_error.hpp"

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

// What the run saw of one robot.
struct Track {
  RobotState last;                     // at t_last
  double t_last = 0.0;                 // [s]
  std::optional<double> x_at_horizon;  // x(t_A + T_h), once sampled
};

}  // namespace

RunResult RunWorldDrivenStream(const Geometry& geometry, Backend& backend,
                               const std::vector<TentativeRobot>& stream, const RunSpec& spec,
                               const std::vector<RunObserver*>& observers) {
  const auto wall_start = std::chrono::steady_clock::now();
  const double dt = spec.sim_step_s;
  const long long horizon_steps = std::llround(spec.controller.horizon_s / dt);
  SafetyMonitor monitor(geometry);

  // Robots not yet handed to the world, per lane, in order of tentative arrival.
  std::map<int, std::deque<const TentativeRobot*>> waiting;
  for (const auto& r : stream) waiting[r.params.lane].push_back(&r);
  for (auto& [lane, q] : waiting)
    std::stable_sort(q.begin(), q.end(),
                     [](auto* a, auto* b) { return a->t_tentative < b->t_tentative; });
  std::map<int, double> tentative;  // robot -> t_tentative
  for (const auto& r : stream) tentative[r.params.id] = r.t_tentative;

  for (RunObserver* o : observers) o->OnStart({&geometry, &spec, true, /*has_plans=*/false});
  std::map<int, RobotRecord> records;
  std::map<int, Track> tracks;
  double backend_s = 0.0;
  long long robot_steps = 0;
  auto timed = [&backend_s](auto&& f) {
    const auto t0 = std::chrono::steady_clock::now();
    auto out = f();
    backend_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return out;
  };

  RunResult result;
  int world_collisions = 0;
  const RunClock clock(backend.clock());
  const long long last_step = std::llround((spec.duration_s + spec.drain_limit_s) / dt);
  int requested = 0;
  WorldSample sample = timed([&] { return backend.Start(clock); });
  std::vector<RobotReport> shown;  // the robots of the previous sample, rows still to write
  double t_shown = 0.0;
  std::vector<StepRobot> step_robots;
  std::vector<MonitoredRobot> monitored;
  // The rows of the previous sample, now that this one gives their u.
  auto write_rows = [&](const std::vector<RobotReport>* now) {
    if (shown.empty()) return;
    step_robots.clear();
    monitored.clear();
    for (const RobotReport& o : shown) {
      double u = 0.0;
      if (now)
        for (const RobotReport& n : *now)
          if (n.id == o.id) u = (n.state.v - o.state.v) / dt;
      const RobotRecord& r = records.at(o.id);
      step_robots.push_back({&o, &r, u, {}});
      monitored.push_back({r.params, o.state, u});
    }
    monitor.Check(t_shown, monitored);
    for (RunObserver* o : observers) o->OnStep({t_shown, &step_robots, result.robots_admitted});
  };

  long long n = 0;
  for (;; ++n) {
    if (spec.interrupted && *spec.interrupted)
      throw RunInterrupted(static_cast<int>(*spec.interrupted));
    const double t = static_cast<double>(n) * dt;
    if (std::abs(sample.t_s - t) > 1e-6)
      throw WorldError(fmt::format("{}: the world is at t = {} s, the run at {} s", backend.name(),
                                   sample.t_s, t));
    for (const RobotArrival& a : sample.arrivals) {
      RobotRecord& r = records[a.params.id];
      r.params = a.params;
      r.t_tentative = tentative.at(a.params.id);
      r.t_arrival = t;
      r.arrival_state = a.state;
      r.phase = Phase::kCoordinated;  // SUMO's own logic from the start (native_run.hpp)
      r.t_coord = t;
      r.plan = Trajectory::ConstantSpeed(t, a.state);
      tracks[a.params.id] = {a.state, t, std::nullopt};
      ++result.robots_admitted;
    }
    // Event times and J's sample, between the previous sample and this one.
    for (const RobotReport& o : sample.robots) {
      RobotRecord& r = records.at(o.id);
      Track& track = tracks.at(o.id);
      const double u = (o.state.v - track.last.v) / dt;
      const double exit_x = geometry.lane(r.params.lane).intersection_length_m + r.params.length_m;
      if (!r.t_enter && o.state.x > 0.0)
        r.t_enter = CrossingTime(track.t_last, dt, track.last.x, track.last.v, u, 0.0);
      if (!r.t_exit && o.state.x >= exit_x)
        r.t_exit = CrossingTime(track.t_last, dt, track.last.x, track.last.v, u, exit_x);
      if (std::llround((t - r.t_arrival) / dt) == horizon_steps) track.x_at_horizon = o.state.x;
      track.last = o.state;
      track.t_last = t;
    }
    write_rows(&sample.robots);
    shown = sample.robots;
    t_shown = t;
    robot_steps += static_cast<long long>(shown.size());

    bool all_requested = true;
    for (const auto& [lane, q] : waiting) all_requested = all_requested && q.empty();
    if (t >= spec.duration_s - 1e-9 && all_requested && requested == result.robots_admitted &&
        shown.empty()) {
      result.completed = true;
      break;
    }
    if (n >= last_step) break;
    // SUMO inserts each robot when its own insertion rules allow.
    for (auto& [lane, q] : waiting) {
      const double d = geometry.lane(lane).approach_length_m;
      while (!q.empty() && q.front()->t_tentative <= t + 1e-9) {
        const TentativeRobot& cand = *q.front();
        timed([&] { return backend.Admit(cand.params, {-d, cand.v_initial}); });
        ++requested;
        q.pop_front();
      }
    }
    const double t_next = static_cast<double>(n + 1) * dt;
    sample = timed([&] { return backend.Step({}, t_next); });
    for (const WorldCollision& c : sample.collisions) {
      ++world_collisions;
      for (RunObserver* o : observers) o->OnCollision(c);
    }
  }
  write_rows(nullptr);  // robots still in the RoI at the drain limit
  result.end_time_s = static_cast<double>(n) * dt;

  std::vector<RobotOutcome> outcomes;
  for (auto& [id, r] : records) {
    const Track& track = tracks.at(id);
    // Constant speed past the last sample, as a plan is extended.
    const double x_h = track.x_at_horizon.value_or(
        track.last.x + track.last.v * (r.t_arrival + spec.controller.horizon_s - track.t_last));
    if (r.t_exit && *r.t_exit <= result.end_time_s) ++result.robots_exited;
    outcomes.push_back({r.params.priority, r.t_arrival, x_h - r.arrival_state.x, r.t_exit});
  }
  result.metrics = EvaluateStream(outcomes, spec.warmup_s, spec.duration_s);
  result.safety_violations = monitor.counts().total();
  result.world_collisions = world_collisions;
  result.first_violation = monitor.counts().first_violation;
  result.wall_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  nlohmann::json s = StreamSummary(spec, result, monitor.counts(), backend, stream);
  AddBackendCost(s, backend_s, robot_steps);
  s["solver"] = "none";  // no trajectory is planned
  s["solver_failures"] = 0;
  s["solves"] = 0;
  s["robots_waiting_for_sumo"] = requested - result.robots_admitted;  // asked for, not inserted
  result.summary = s;
  for (RunObserver* o : observers) o->OnFinish(records, result);
  return result;
}

}  // namespace intman
