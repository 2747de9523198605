#include "run/run_loop.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <deque>
#include <map>
#include <memory>
#include <optional>
#include <stdexcept>

#include <fmt/format.h>

#include "intman/safety_monitor.hpp"
#include "util/input_error.hpp"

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

}  // namespace

nlohmann::json StreamSummary(const RunSpec& spec, const RunResult& result,
                             const SafetyCounts& safety, const Backend& backend,
                             const std::vector<TentativeRobot>& stream) {
  nlohmann::json s;
  s["scenario"] = spec.scenario;
  s["policy"] = spec.policy;
  s["backend"] = spec.backend;
  s["seed"] = spec.seed;
  s["rates"] = spec.scenario_echo.value("traffic", nlohmann::json::object());
  s["counted_robots"] = result.metrics.counted_robots;
  s["counted_exited"] = result.metrics.counted_exited;
  s["objective"] = result.metrics.objective;
  s["ttc_weighted"] = result.metrics.ttc_weighted;
  s["throughput"] = result.metrics.throughput;
  s["safety_violations"] = result.safety_violations;
  s["safety_detail"] = {{"overlap", safety.overlap},
                        {"rear_end", safety.rear_end},
                        {"intersection", safety.intersection},
                        {"bounds", safety.bounds},
                        {"first", result.first_violation}};
  s["world_collisions"] = result.world_collisions;  // registered by the world itself (SUMO)
  s["backend_detail"] = backend.name();
  s["clock"] = to_string(backend.clock());
  s["robots_admitted"] = result.robots_admitted;
  s["robots_exited"] = result.robots_exited;
  s["robots_generated"] = stream.size();
  s["completed"] = result.completed;
  if (result.ended_by_world) s["ended_by_world"] = *result.ended_by_world;
  s["end_time_s"] = result.end_time_s;
  s["wall_time_s"] = result.wall_time_s;
  s["sim_step_s"] = spec.sim_step_s;
  s["horizon_s"] = spec.controller.horizon_s;
  s["duration_s"] = spec.duration_s;
  s["warmup_s"] = spec.warmup_s;
  if (!stream.empty()) {
    s["umin"] = stream.front().params.umin_mps2;
    s["umax"] = stream.front().params.umax_mps2;
  }
  s["scenario_config"] = spec.scenario_echo;
  return s;
}

void AddBackendCost(nlohmann::json& summary, double backend_s, long long robot_steps) {
  summary["backend_time_s"] = backend_s;  // wall time inside the world (Start, Admit, Step)
  summary["robot_steps"] = robot_steps;   // robots in the RoI summed over the steps
  summary["backend_us_per_robot_step"] =
      robot_steps > 0 ? 1e6 * backend_s / static_cast<double>(robot_steps) : 0.0;
}

RunResult RunStream(const Geometry& geometry, Backend& backend, const TrajectorySolver& solver,
                    CoordinationStrategy& strategy, const std::vector<TentativeRobot>& stream,
                    const RunSpec& spec, const std::vector<RunObserver*>& observers) {
  const auto wall_start = std::chrono::steady_clock::now();
  const double dt = spec.sim_step_s;
  const long long steps_per_period = std::llround(spec.controller.coordination_period_s / dt);
  if (steps_per_period < 1 || std::abs(static_cast<double>(steps_per_period) * dt -
                                       spec.controller.coordination_period_s) > 1e-9)
    throw std::invalid_argument("simulation step must divide the coordination period");

  IntersectionController controller(geometry, spec.controller, solver, strategy);
  std::unique_ptr<TrajectorySolver> fallback_solver;
  if (spec.fallback_solver != "none" && spec.fallback_solver != solver.name()) {
    fallback_solver = MakeSolver(spec.fallback_solver);
    controller.SetFallbackSolver(fallback_solver.get());
  }
  SafetyMonitor monitor(geometry);
  monitor.SetTrackingBound(spec.judged_tracking_bound_m);
  controller.SetSolveObserver([&observers](const TrajectoryProblem& p, const SolveResult& r) {
    for (RunObserver* o : observers) o->OnSolve(p, r);
  });

  // Robots waiting to enter, per lane, in order of tentative arrival.
  std::map<int, std::deque<const TentativeRobot*>> waiting;
  for (const auto& r : stream) waiting[r.params.lane].push_back(&r);
  for (auto& [lane, q] : waiting)
    std::stable_sort(q.begin(), q.end(),
                     [](auto* a, auto* b) { return a->t_tentative < b->t_tentative; });

  const bool world_state = backend.reports_world_state();
  for (RunObserver* o : observers) o->OnStart({&geometry, &spec, world_state});
  int world_collisions = 0;
  long search_orders = 0;  // crossing orders evaluated by a searching strategy
  int search_phases = 0, search_capped_phases = 0;
  double max_tracking_error_m = 0.0;

  // Time spent in the world (Start, Admit, Step) and robot-steps it simulated:
  // the backend's own cost, reported per robot per step.
  double backend_s = 0.0;
  long long vehicle_steps = 0;
  auto timed = [&backend_s](auto&& f) {
    const auto t0 = std::chrono::steady_clock::now();
    auto out = f();
    backend_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return out;
  };

  // A simulated world is at the run's step time to the rounding of its own
  // clock; a steady one reports when it measured, and the run measures how
  // late it is for each step.
  const RunClock clock(backend.clock());
  const bool steady = clock.kind() == ClockKind::kSteady;
  double max_lateness_s = 0.0;
  std::vector<double> lateness;  // of each step's sample, steady worlds
  long long missed_deadlines = 0;
  auto check_time = [&](const WorldSample& sample, double t) {
    if (!steady && std::abs(sample.t_s - t) > 1e-6)
      throw WorldError(
          fmt::format("{}: the world is at t = {} s, the run at {} s (did something else step it?)",
                      backend.name(), sample.t_s, t));
  };

  RunResult result;
  const double period = spec.controller.coordination_period_s;
  int next_coordination = 1;         // the next coordinated phase k to compute
  std::vector<int> pending_entries;  // granted an entry that has not come yet
  const long long last_step = std::llround((spec.duration_s + spec.drain_limit_s) / dt);
  long long n = 0;
  // Per-step tables, kept across steps so that their memory is reused.
  std::vector<std::pair<int, RobotState>> state_of;  // what the controller plans from
  PlanTable plans;
  std::map<int, Trajectory> spliced;  // plans that start later, joined to those they replace
  std::vector<MonitoredRobot> monitored;
  std::vector<StepRobot> step_robots;
  auto find_state = [&](int id) -> const RobotState* {
    for (const auto& [robot, state] : state_of)
      if (robot == id) return &state;
    return nullptr;
  };
  WorldSample sample = timed([&] { return backend.Start(clock); });
  std::vector<RobotReport> in_roi;  // the sample's robots and those admitted since
  for (;; ++n) {
    if (spec.interrupted && *spec.interrupted)
      throw RunInterrupted(static_cast<int>(*spec.interrupted));
    const double t = static_cast<double>(n) * dt;
    check_time(sample, t);
    if (steady) {
      lateness.push_back(clock.elapsed_s() - t);
      max_lateness_s = std::max(max_lateness_s, lateness.back());
    }
    in_roi = std::move(sample.robots);
    state_of.clear();
    for (const auto& o : in_roi) {
      const bool arrived_now =
          std::any_of(sample.arrivals.begin(), sample.arrivals.end(),
                      [&](const RobotArrival& a) { return a.params.id == o.id; });
      if (arrived_now) continue;
      const RobotRecord& r = controller.robot(o.id);
      state_of.emplace_back(o.id,
                            spec.plan_from_predictions ? r.StateAt(t) : PlanningState(r, t, o));
      std::erase(pending_entries, o.id);  // it has entered
    }
    auto state_now = [&](int id) -> RobotState {
      const RobotState* s = find_state(id);
      return s ? *s : controller.robot(id).StateAt(t);
    };

    // Coordination first: a robot admitted at kT_c is not in V_p(k) and must plan
    // against its leader's new plan, not the one it is about to replace. With a
    // lead (paper §VI), phase k is computed at the first step at or after
    // kT_c - lead, for kT_c, from the states the plans predict then.
    const double t_coord = static_cast<double>(next_coordination) * period;
    if (t + spec.coordination_lead_s + 1e-9 >= t_coord) {
      const int k = next_coordination++;
      const bool predicted = spec.plan_from_predictions || spec.coordination_lead_s > 0.0;
      const auto stats =
          controller.Coordinate(k, t_coord, [&](int id) -> std::optional<RobotState> {
            const RobotState* s = predicted ? nullptr : find_state(id);
            if (!s) return std::nullopt;
            return *s;
          });
      for (RunObserver* o : observers) o->OnCoordination(t_coord, stats);
      search_orders += stats.orders_evaluated;
      if (stats.orders_evaluated > 0) ++search_phases;
      if (stats.search_capped) ++search_capped_phases;
    }

    // Robots that came into the RoI on their own are there whatever (6) says:
    // the controller plans for them as they are (the monitor judges).
    for (const RobotArrival& a : sample.arrivals) {
      controller.Admit(a.params, t, t, a.state);
      state_of.emplace_back(a.params.id, a.state);
      ++result.robots_admitted;
    }
    // Robots that ask to enter at a later step (lab robots, which need their
    // plan before they get there): granted when (6) will hold then against
    // the lane's last robot as planned, within the arrival window, and when
    // their entry lies between the last coordinated phase computed and the
    // next: before it, their leader's plan is not the one it follows then;
    // after the next, their provisional plan would miss their leader's new one.
    const double next_coordination_s = static_cast<double>(next_coordination) * period;
    for (const EntryRequest& q : sample.entry_requests) {
      bool granted = q.t_entry_s > t + 1e-9 && q.t_entry_s < spec.duration_s - 1e-9 &&
                     q.t_entry_s < next_coordination_s - 1e-9 &&
                     q.t_entry_s >= next_coordination_s - period - 1e-9;
      if (granted)
        if (auto leader = controller.LastOnLane(q.params.lane)) {
          const RobotRecord& lr = controller.robot(*leader);
          granted = controller.AdmissionSlack(q.params, q.t_entry_s, q.entry,
                                              lr.plan.At(q.t_entry_s), lr.params.length_m) >= 0;
        }
      if (granted) {
        controller.Admit(q.params, q.t_entry_s, q.t_entry_s, q.entry);
        pending_entries.push_back(q.params.id);
        ++result.robots_admitted;
      }
      timed([&] {
        backend.AnswerEntry(q.params.id, granted);
        return 0;
      });
    }
    // Admission (docs/design.md §3.2): at the first step at or after the tentative time at
    // which (6) holds against the previous robot of the lane; lanes queue in order.
    for (auto& [lane, q] : waiting) {
      const double d = geometry.lane(lane).approach_length_m;
      while (!q.empty() && q.front()->t_tentative <= t + 1e-9) {
        const TentativeRobot& cand = *q.front();
        const RobotState entry{-d, cand.v_initial};
        if (auto leader = controller.LastOnLane(lane)) {
          const auto& lp = controller.robot(*leader).params;
          if (controller.AdmissionSlack(cand.params, t, entry, state_now(*leader), lp.length_m) < 0)
            break;
        }
        in_roi.push_back(timed([&] { return backend.Admit(cand.params, entry); }));
        controller.Admit(cand.params, cand.t_tentative, t, entry);
        state_of.emplace_back(cand.params.id, entry);
        ++result.robots_admitted;
        q.pop_front();
      }
    }

    vehicle_steps += static_cast<long long>(in_roi.size());
    monitored.clear();
    plans.Clear();
    step_robots.clear();
    // A plan computed ahead (a coordinated phase before kT_c) starts later
    // than now: until then the robot follows the plan it replaces.
    spliced.clear();
    auto followed = [&](int id) -> const Trajectory& {
      const RobotRecord& r = controller.robot(id);
      if (r.plan.start_time() <= t + 1e-9 || r.history.empty()) return r.plan;
      return spliced.emplace(id, Trajectory::Concatenate(r.history.back(), r.plan)).first->second;
    };
    for (const auto& o : in_roi) {
      const RobotRecord& r = controller.robot(o.id);
      const Trajectory& plan = followed(o.id);
      StepRobot s{&o, &r, plan.AccelAt(t), {}};
      if (world_state) {
        s.planned = plan.At(t);
        max_tracking_error_m = std::max(max_tracking_error_m, std::abs(o.state.x - s.planned.x));
      }
      step_robots.push_back(s);
      monitored.push_back({r.params, o.state, s.u});
      plans.Add(o.id, &plan);
    }
    for (int id : pending_entries) plans.Add(id, &followed(id));
    monitor.Check(t, monitored);
    for (RunObserver* o : observers) o->OnStep({t, &step_robots, result.robots_admitted});

    bool all_admitted = true;
    for (const auto& [lane, q] : waiting) all_admitted = all_admitted && q.empty();
    if (t >= spec.duration_s - 1e-9 && all_admitted && in_roi.empty() && pending_entries.empty()) {
      result.completed = true;
      break;
    }
    if (n >= last_step) break;
    const double t_next = static_cast<double>(n + 1) * dt;
    if (steady && clock.elapsed_s() > t_next) ++missed_deadlines;
    sample = timed([&] { return backend.Step(plans, t_next); });
    for (const WorldCollision& c : sample.collisions) {
      ++world_collisions;
      for (RunObserver* o : observers) o->OnCollision(c);
    }
    if (sample.ended) {
      result.ended_by_world = *sample.ended;
      ++n;  // the world is at t_next
      break;
    }
  }
  result.end_time_s = static_cast<double>(n) * dt;
  for (const auto& [id, r] : controller.robots())
    if (r.t_exit && *r.t_exit <= result.end_time_s) ++result.robots_exited;

  result.metrics = EvaluateStream(controller.robots(), spec.warmup_s, spec.duration_s,
                                  spec.controller.horizon_s);
  result.safety_violations = monitor.counts().total();
  result.world_collisions = world_collisions;
  result.max_tracking_error_m = max_tracking_error_m;
  result.first_violation = monitor.counts().first_violation;
  result.solver = controller.counters();
  result.wall_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();

  nlohmann::json s = StreamSummary(spec, result, monitor.counts(), backend, stream);
  if (world_state) s["max_tracking_error_m"] = max_tracking_error_m;  // max |x - x_plan|
  if (search_phases > 0)  // a strategy that searches crossing orders (bestseq)
    s["order_search"] = {{"phases", search_phases},
                         {"orders_evaluated", search_orders},
                         {"capped_phases", search_capped_phases}};
  if (steady) {
    s["max_step_lateness_s"] = max_lateness_s;  // how late a step's sample was handled
    s["missed_deadlines"] = missed_deadlines;   // steps whose commands went out late
    // Its distribution: how late each step's sample was handled [s].
    std::sort(lateness.begin(), lateness.end());
    auto q = [&](double p) {
      return lateness.empty() ? 0.0
                              : lateness[std::min(
                                    lateness.size() - 1,
                                    static_cast<size_t>(p * static_cast<double>(lateness.size())))];
    };
    s["step_lateness_s"] = {
        {"steps", lateness.size()}, {"p50", q(0.5)},    {"p90", q(0.9)},
        {"p99", q(0.99)},           {"p999", q(0.999)}, {"max", max_lateness_s}};
  }
  AddBackendCost(s, backend_s, vehicle_steps);
  s["solver_failures"] = result.solver.failures;
  s["solver_infeasible"] = result.solver.infeasible;
  s["first_solver_failure"] = result.solver.first_failure;
  // Plans executed from a solve that did not end optimal (counted where the
  // controller commits a plan; a failed solve gets the fallback instead).
  s["solver_failures_executed"] = result.solver.failed_solves_executed;
  s["fallbacks"] = result.solver.fallbacks;
  s["unsafe_fallbacks"] = result.solver.unsafe_fallbacks;
  s["solves"] = result.solver.solves;
  s["solves_skipped"] = result.solver.skipped;  // refused by ReachBound, without a solve
  // The second opinion on the solves that failed (solver_failures): how many
  // were retried, and how many of those gave the plan used or proved infeasibility.
  s["fallback_solver"] = fallback_solver ? fallback_solver->name() : std::string("none");
  s["fallback_solver_solves"] = result.solver.fallback_solver_solves;
  s["fallback_solver_successes"] = result.solver.fallback_solver_successes;
  s["fallback_solver_infeasible"] = result.solver.fallback_solver_infeasible;
  s["fallback_solver_time_s"] = result.solver.fallback_solver_time_s;
  // Liveness: the most consecutive deferrals of one robot, and why.
  s["max_consecutive_deferrals"] = {{"count", result.solver.max_deferral_streak},
                                    {"robot", result.solver.max_deferral_streak_robot},
                                    {"causes", result.solver.max_deferral_streak_causes}};
  s["solve_time_s"] = result.solver.solve_time_s;
  s["solver"] = solver.name();
  s["plan_step_s"] = spec.controller.plan_step_s;
  s["coordination_period_s"] = spec.controller.coordination_period_s;
  result.summary = s;
  for (RunObserver* o : observers) o->OnFinish(controller.robots(), result);
  return result;
}

}  // namespace intman
