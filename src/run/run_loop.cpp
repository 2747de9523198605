#include "run/run_loop.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <deque>
#include <fstream>
#include <iostream>
#include <iterator>
#include <map>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string_view>

#include "intman/safety_monitor.hpp"
#include "network/geometry_json.hpp"
#include "run/problem_io.hpp"

// A number of the run outputs: the shortest decimal form that keeps 1e-11 m
// resolution (no "-0"); the same value always prints the same way, so equal
// runs give byte-identical files. Formatted in place, without a string.
struct Num {
  double v;
};
// An optional number: empty when absent.
struct Opt {
  std::optional<double> v;
};
template <>
struct fmt::formatter<Num> {
  constexpr auto parse(fmt::format_parse_context& ctx) { return ctx.begin(); }
  template <typename Context>
  auto format(Num n, Context& ctx) const {
    // std::to_chars is printf's %.12g, several times faster than fmt's {:.12g}.
    char buf[32];
    const auto r = std::to_chars(buf, buf + sizeof buf, n.v == 0.0 ? 0.0 : n.v,
                                 std::chars_format::general, 12);
    return std::copy(buf, r.ptr, ctx.out());
  }
};
template <>
struct fmt::formatter<Opt> {
  constexpr auto parse(fmt::format_parse_context& ctx) { return ctx.begin(); }
  template <typename Context>
  auto format(const Opt& n, Context& ctx) const {
    return n.v ? fmt::format_to(ctx.out(), "{}", Num{*n.v}) : ctx.out();
  }
};

namespace intman {
namespace {

class CsvFile {
 public:
  explicit CsvFile(const std::filesystem::path& path) : path_(path), out_(path) {
    if (!out_) throw std::runtime_error(path.string() + ": cannot open for writing");
  }
  void Line(std::string_view line) {
    out_.write(line.data(), static_cast<std::streamsize>(line.size()));
    out_.put('\n');
  }
  // One row, formatted into a reused buffer (trajectories.csv has one per robot
  // and simulation step: the run's largest output).
  template <typename... Args>
  void Row(fmt::format_string<Args...> format, Args&&... args) {
    buffer_.clear();
    fmt::format_to(fmt::appender(buffer_), format, std::forward<Args>(args)...);
    buffer_.push_back('\n');
    out_.write(buffer_.data(), static_cast<std::streamsize>(buffer_.size()));
  }
  // Fields of one row of trajectories.csv, which has a row per robot and
  // simulation step: formatted by hand from integers, since general-purpose
  // float formatting would cost more than the whole simulation. A number is
  // written rounded to 1e-11 (as fixed point, trailing zeros dropped): the
  // resolution Num keeps for positions, deterministic, and read back by any
  // CSV reader. Values beyond 1e7 in magnitude fall back to Num's form.
  CsvFile& Number(double v) {
    Separate();
    char buf[40];
    char* end = buf;
    if (!(std::abs(v) < 1e7)) {
      end = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::general, 12).ptr;
    } else {
      constexpr long long kScale = 100000000000LL;  // 1e11
      long long q = std::llround(v * 1e11);
      // A sign only for q < 0, which then has a nonzero digit: never "-0".
      if (q < 0) {
        *end++ = '-';
        q = -q;
      }
      end = std::to_chars(end, buf + sizeof buf, q / kScale).ptr;
      if (const long long frac = q % kScale; frac != 0) {
        // The 11 fraction digits: frac with its leading zeros, trailing ones dropped.
        char digits[24];
        const int len =
            static_cast<int>(std::to_chars(digits, digits + sizeof digits, frac).ptr - digits);
        int last = len;
        while (digits[last - 1] == '0') --last;
        *end++ = '.';
        for (int i = len; i < 11; ++i) *end++ = '0';
        end = std::copy(digits, digits + last, end);
      }
    }
    buffer_.append(buf, end);
    return *this;
  }
  CsvFile& Number(const std::optional<double>& v) {
    if (v) return Number(*v);
    Separate();
    return *this;
  }
  CsvFile& Integer(long long v) {
    Separate();
    char buf[24];
    const auto r = std::to_chars(buf, buf + sizeof buf, v);
    buffer_.append(buf, r.ptr);
    return *this;
  }
  CsvFile& Text(std::string_view v) {
    Separate();
    buffer_.append(v.data(), v.data() + v.size());
    return *this;
  }
  void EndRow() {
    buffer_.push_back('\n');
    out_.write(buffer_.data(), static_cast<std::streamsize>(buffer_.size()));
    buffer_.clear();
    first_field_ = true;
  }
  void Close() {
    out_.close();
    if (!out_) throw std::runtime_error(path_.string() + ": write failed");
  }

 private:
  void Separate() {
    if (!first_field_) buffer_.push_back(',');
    first_field_ = false;
  }
  std::filesystem::path path_;
  std::ofstream out_;
  fmt::memory_buffer buffer_;
  bool first_field_ = true;
};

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

std::string_view PhaseName(Phase phase) {
  return phase == Phase::kCoordinated ? "coordinated" : "provisional";
}

RobotState PlanningState(const RobotRecord& robot, double t, const RobotReport& report) {
  const RobotState planned = robot.plan.At(t);
  if (std::abs(report.state.x - planned.x) <= kExactTrackingTolerance &&
      std::abs(report.state.v - planned.v) <= kExactTrackingTolerance)
    return planned;
  return report.state;
}

}  // namespace

RunResult RunStream(const Geometry& geometry, Backend& backend, const TrajectorySolver& solver,
                    PrecedencePolicy& policy, const std::vector<TentativeRobot>& stream,
                    const RunSpec& spec, OutputDirectory& out) {
  const auto wall_start = std::chrono::steady_clock::now();
  const double dt = spec.sim_step_s;
  const long long steps_per_period = std::llround(spec.controller.coordination_period_s / dt);
  if (steps_per_period < 1 || std::abs(static_cast<double>(steps_per_period) * dt -
                                       spec.controller.coordination_period_s) > 1e-9)
    throw std::invalid_argument("simulation step must divide the coordination period");

  IntersectionController controller(geometry, spec.controller, solver, policy);
  std::unique_ptr<TrajectorySolver> fallback_solver;
  if (spec.fallback_solver != "none" && spec.fallback_solver != solver.name()) {
    fallback_solver = MakeSolver(spec.fallback_solver);
    controller.SetFallbackSolver(fallback_solver.get());
  }
  SafetyMonitor monitor(geometry);
  std::ofstream problems;
  if (spec.save_problems != "none") {
    problems.open(out.File("problems.jsonl"));
    if (!problems) throw std::runtime_error(out.File("problems.jsonl").string() + ": cannot open");
    const std::string which = spec.save_problems;
    controller.SetSolveObserver(
        [&problems, which](const TrajectoryProblem& p, const SolveResult& r) {
          const bool keep = which == "all" || !r.ok() || (which == "slow" && r.solve_time_s > 1.0);
          if (keep) problems << SolveRecordToJson(p, r).dump() << '\n';
        });
  }

  // Robots waiting to enter, per lane, in order of tentative arrival.
  std::map<int, std::deque<const TentativeRobot*>> waiting;
  for (const auto& r : stream) waiting[r.params.lane].push_back(&r);
  for (auto& [lane, q] : waiting)
    std::stable_sort(q.begin(), q.end(),
                     [](auto* a, auto* b) { return a->t_tentative < b->t_tentative; });

  WriteTextFile(out.File("geometry.json"), GeometryToJson(geometry));
  // Worlds that simulate or measure on their own also get the plan and the
  // plane pose next to what they report (DESIGN §8: x_plan; poses for the checker).
  const bool world_state = backend.reports_world_state();
  CsvFile traj(out.File("trajectories.csv"));
  traj.Line(world_state ? "t,robot,lane,x,v,u,phase,x_plan,v_plan,pos_x,pos_y,angle"
                        : "t,robot,lane,x,v,u,phase");
  CsvFile collisions(out.File("collisions.csv"));
  collisions.Line("t,robot,other,type,lane");
  int world_collisions = 0;
  double max_tracking_error_m = 0.0;
  CsvFile phases(out.File("phases.csv"));
  phases.Line("k,t,n_provisional,n_scheduled,n_deferred,precedence_s,solve_s");

  // Time spent in the world (Observe + Step) and robot-steps it simulated:
  // the backend's own cost, reported per robot per step.
  double backend_s = 0.0;
  long long vehicle_steps = 0;
  auto TimedObserve = [&] {
    const auto t_obs = std::chrono::steady_clock::now();
    auto reports = backend.Observe();
    backend_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - t_obs).count();
    return reports;
  };

  RunResult result;
  const long long last_step = std::llround((spec.duration_s + spec.drain_limit_s) / dt);
  long long next_progress = 0;
  long long n = 0;
  // Per-step tables, kept across steps so that their memory is reused.
  std::vector<std::pair<int, RobotState>> state_of;  // what the controller plans from
  PlanTable plans;
  std::vector<MonitoredRobot> monitored;
  auto find_state = [&](int id) -> const RobotState* {
    for (const auto& [robot, state] : state_of)
      if (robot == id) return &state;
    return nullptr;
  };
  for (;; ++n) {
    if (spec.interrupted && *spec.interrupted)
      throw RunInterrupted(static_cast<int>(*spec.interrupted));
    const double t = static_cast<double>(n) * dt;
    auto observed = TimedObserve();
    state_of.clear();
    for (const auto& o : observed)
      state_of.emplace_back(o.id, PlanningState(controller.robot(o.id), t, o));
    auto state_now = [&](int id) -> RobotState {
      const RobotState* s = find_state(id);
      return s ? *s : controller.robot(id).StateAt(t);
    };

    // Coordination first: a robot admitted at kT_c is not in V_p(k) and must plan
    // against its leader's new plan, not the one it is about to replace.
    if (n > 0 && n % steps_per_period == 0) {
      const int k = static_cast<int>(n / steps_per_period);
      const auto stats = controller.Coordinate(k, t, [&](int id) -> std::optional<RobotState> {
        const RobotState* s = find_state(id);
        if (!s) return std::nullopt;
        return *s;
      });
      phases.Row("{},{},{},{},{},{:.9f},{:.9f}", stats.k, Num{t}, stats.n_provisional,
                 stats.n_scheduled, stats.n_deferred, stats.precedence_s, stats.solve_s);
    }

    // Admission (DESIGN §3): at the first step at or after the tentative time at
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
        backend.Admit(cand.params, entry);
        controller.Admit(cand.params, cand.t_tentative, t, entry);
        state_of.emplace_back(cand.params.id, entry);
        ++result.robots_admitted;
        q.pop_front();
      }
    }

    observed = TimedObserve();
    vehicle_steps += static_cast<long long>(observed.size());
    monitored.clear();
    plans.Clear();
    for (const auto& o : observed) {
      const RobotRecord& r = controller.robot(o.id);
      const double u = r.plan.AccelAt(t);
      if (world_state) {
        const RobotState planned = r.plan.At(t);
        max_tracking_error_m = std::max(max_tracking_error_m, std::abs(o.state.x - planned.x));
        const PlanePose pose = o.pose.value_or(PlanePose{});
        auto pose_field = [&](double value) {
          return o.pose ? std::optional(value) : std::nullopt;
        };
        traj.Number(t).Integer(o.id).Integer(o.lane).Number(o.state.x).Number(o.state.v);
        traj.Number(u).Text(PhaseName(r.phase)).Number(planned.x).Number(planned.v);
        traj.Number(pose_field(pose.x_m)).Number(pose_field(pose.y_m));
        traj.Number(pose_field(pose.heading_deg)).EndRow();
      } else {
        traj.Number(t).Integer(o.id).Integer(o.lane).Number(o.state.x).Number(o.state.v);
        traj.Number(u).Text(PhaseName(r.phase)).EndRow();
      }
      monitored.push_back({r.params, o.state, u});
      plans.Add(o.id, &r.plan);
    }
    monitor.Check(t, monitored);

    bool all_admitted = true;
    for (const auto& [lane, q] : waiting) all_admitted = all_admitted && q.empty();
    if (t >= spec.duration_s - 1e-9 && all_admitted && observed.empty()) {
      result.completed = true;
      break;
    }
    if (n >= last_step) break;
    if (spec.show_progress && n >= next_progress) {
      std::cerr << fmt::format("[{:>6.1f} s] {} robots admitted, {} in the RoI\n", t,
                               result.robots_admitted, observed.size());
      next_progress = n + std::llround(30.0 / dt);
    }
    {
      const auto t_step = std::chrono::steady_clock::now();
      backend.Step(plans);
      backend_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - t_step).count();
    }
    for (const WorldCollision& c : backend.TakeCollisions()) {
      ++world_collisions;
      collisions.Row("{},{},{},{},{}", Num{c.t}, c.robot, c.other, c.type, c.lane);
    }
  }
  result.end_time_s = static_cast<double>(n) * dt;
  traj.Close();
  phases.Close();
  collisions.Close();

  CsvFile robots(out.File("robots.csv"));
  robots.Line(
      "robot,lane,priority,vmax,length,t_tentative,t_arrival,v_arrival,t_coord,t_enter,t_exit,"
      "provisional_phases,width");
  // Observed event times only: a robot still in the RoI at the drain limit has
  // a planned t_exit (or t_enter) after the end, which the run never saw.
  auto observed_by_end = [&](const std::optional<double>& t) {
    return t && *t <= result.end_time_s ? t : std::nullopt;
  };
  for (const auto& [id, r] : controller.robots()) {
    if (observed_by_end(r.t_exit)) ++result.robots_exited;
    const double width =
        spec.robot_width_m > 0 ? spec.robot_width_m : geometry.lane(r.params.lane).width_m;
    robots.Row("{},{},{},{},{},{},{},{},{},{},{},{},{}", id, r.params.lane, Num{r.params.priority},
               Num{r.params.vmax_mps}, Num{r.params.length_m}, Num{r.t_tentative}, Num{r.t_arrival},
               Num{r.arrival_state.v}, Opt{r.t_coord}, Opt{observed_by_end(r.t_enter)},
               Opt{observed_by_end(r.t_exit)}, r.provisional_phases, Num{width});
  }
  robots.Close();
  if (problems.is_open()) {
    problems.close();
    if (!problems) throw std::runtime_error(out.File("problems.jsonl").string() + ": write failed");
  }

  result.metrics = EvaluateStream(controller.robots(), spec.warmup_s, spec.duration_s,
                                  spec.controller.horizon_s);
  result.safety_violations = monitor.counts().total();
  result.world_collisions = world_collisions;
  result.max_tracking_error_m = max_tracking_error_m;
  result.first_violation = monitor.counts().first_violation;
  result.solver = controller.counters();
  result.wall_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();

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
  s["safety_detail"] = {{"overlap", monitor.counts().overlap},
                        {"rear_end", monitor.counts().rear_end},
                        {"intersection", monitor.counts().intersection},
                        {"bounds", monitor.counts().bounds},
                        {"first", result.first_violation}};
  s["world_collisions"] = world_collisions;  // registered by the world itself (SUMO)
  if (world_state) s["max_tracking_error_m"] = max_tracking_error_m;  // max |x - x_plan|
  s["backend_detail"] = backend.name();
  s["backend_time_s"] = backend_s;   // wall time inside the world (Observe + Step)
  s["robot_steps"] = vehicle_steps;  // robots in the RoI summed over the steps
  s["backend_us_per_robot_step"] =
      vehicle_steps > 0 ? 1e6 * backend_s / static_cast<double>(vehicle_steps) : 0.0;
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
  s["robots_admitted"] = result.robots_admitted;
  s["robots_exited"] = result.robots_exited;
  s["robots_generated"] = stream.size();
  s["completed"] = result.completed;
  s["end_time_s"] = result.end_time_s;
  s["wall_time_s"] = result.wall_time_s;
  s["plan_step_s"] = spec.controller.plan_step_s;
  s["sim_step_s"] = spec.sim_step_s;
  s["coordination_period_s"] = spec.controller.coordination_period_s;
  s["horizon_s"] = spec.controller.horizon_s;
  s["duration_s"] = spec.duration_s;
  s["warmup_s"] = spec.warmup_s;
  if (!stream.empty()) {
    s["umin"] = stream.front().params.umin_mps2;
    s["umax"] = stream.front().params.umax_mps2;
  }
  s["scenario_config"] = spec.scenario_echo;
  result.summary = s;
  WriteTextFile(out.File("summary.json"), s.dump(2) + '\n');
  return result;
}

}  // namespace intman
