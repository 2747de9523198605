#include "run/run_summary.hpp"

#include "run/fault_injection.hpp"

#include <algorithm>

#include "run/run_frame.hpp"

namespace intman {
namespace {

// Per managed junction, its robots and the metrics over them; with one
// junction, the run's own figures (docs/design.md §10.2).
nlohmann::json Junctions(const RunResult& result) {
  nlohmann::json junctions = nlohmann::json::array();
  for (const JunctionResult& j : result.junctions)
    junctions.push_back({{"id", j.junction},
                         {"robots_admitted", j.robots_admitted},
                         {"robots_exited", j.robots_exited},
                         {"counted_robots", j.metrics.counted_robots},
                         {"counted_exited", j.metrics.counted_exited},
                         {"objective", j.metrics.objective},
                         {"ttc_weighted", j.metrics.ttc_weighted},
                         {"throughput", j.metrics.throughput}});
  return junctions;
}

}  // namespace

RunSummary::RunSummary(const RunSpec& spec, const std::vector<TentativeRobot>& stream)
    : spec_(spec), robots_generated_(stream.size()) {
  if (!stream.empty())
    accel_bounds_.emplace(stream.front().params.umin_mps2, stream.front().params.umax_mps2);
}

void RunSummary::SetSolvers(std::string solver, std::string fallback_solver) {
  solver_ = std::move(solver);
  fallback_solver_ = std::move(fallback_solver);
}

void RunSummary::OnStart(const RunStart& start) {
  world_state_ = start.world_state;
  has_plans_ = start.has_plans;
}

void RunSummary::OnCoordination(double /*t*/, const CoordinationStats& stats) {
  search_orders_ += stats.orders_evaluated;
  if (stats.orders_evaluated > 0) ++search_phases_;
  if (stats.search_capped) ++search_capped_phases_;
}

void RunSummary::OnSupervision(double /*t*/, const Supervision& s) {
  off_plan_ += static_cast<int>(s.off_plan.size());
  held_ += static_cast<int>(s.held.size());
  replanned_ += static_cast<int>(s.replanned.size());
  released_ += static_cast<int>(s.released.size());
}

nlohmann::json RunSummary::Json(const RunResult& result, const SafetyCounts& safety,
                                const WorldLink& world) const {
  nlohmann::json s = Settings(result, safety, world);
  if (world_state_ && has_plans_) s["max_tracking_error_m"] = result.max_tracking_error_m;
  if (search_phases_ > 0)  // a strategy that searches crossing orders (bestseq)
    s["order_search"] = {{"phases", search_phases_},
                         {"orders_evaluated", search_orders_},
                         {"capped_phases", search_capped_phases_}};
  if (world.steady()) AddClock(s, world);
  if (spec_.faults) {  // docs/design.md §17: per kind, and the seed of the drawn ones
    s["faults"] = spec_.faults->Summary();
    s["fault_seed"] = spec_.faults->seed();
  }
  // With faults, or whenever the controller found a robot off its plan.
  const FaultTolerance& ft = spec_.controller.fault_tolerance;
  if (spec_.faults || ft.enabled || held_ + replanned_ > 0) {
    s["fault_tolerance"] = {{"enabled", ft.enabled},
                            {"off_plan_tolerance_m", ft.off_plan_threshold_m},
                            {"sample_period_s", ft.sample_period_s}};
    s["supervision"] = {{"off_plan", off_plan_},
                        {"held", held_},
                        {"replanned", replanned_},
                        {"released", released_}};
  }
  s["backend_time_s"] = world.backend_s();  // wall time inside the world (Start, Admit, Step)
  s["robot_steps"] = world.robot_steps();   // robots in the RoI summed over the steps
  s["backend_us_per_robot_step"] =
      world.robot_steps() > 0 ? 1e6 * world.backend_s() / static_cast<double>(world.robot_steps())
                              : 0.0;
  if (has_plans_) {
    AddSolvers(s, result.solver);
  } else {
    s["solver"] = "none";  // no trajectory is planned
    s["solver_failures"] = 0;
    s["solves"] = 0;
  }
  return s;
}

// The run's settings, metrics, safety counts and robot counts: every run's.
nlohmann::json RunSummary::Settings(const RunResult& result, const SafetyCounts& safety,
                                    const WorldLink& world) const {
  nlohmann::json s;
  s["scenario"] = spec_.scenario;
  s["policy"] = spec_.policy;
  s["backend"] = spec_.backend;
  s["seed"] = spec_.seed;
  s["rates"] = spec_.scenario_echo.value("traffic", nlohmann::json::object());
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
  s["backend_detail"] = world.backend().name();
  s["clock"] = to_string(world.backend().clock());
  s["robots_admitted"] = result.robots_admitted;
  s["robots_exited"] = result.robots_exited;
  s["robots_generated"] = robots_generated_;
  s["completed"] = result.completed;
  if (result.ended_by_world) s["ended_by_world"] = *result.ended_by_world;
  s["end_time_s"] = result.end_time_s;
  s["wall_time_s"] = result.wall_time_s;
  s["sim_step_s"] = spec_.sim_step_s;
  s["horizon_s"] = spec_.controller.horizon_s;
  s["duration_s"] = spec_.duration_s;
  s["warmup_s"] = spec_.warmup_s;
  if (accel_bounds_) {
    s["umin"] = accel_bounds_->first;
    s["umax"] = accel_bounds_->second;
  }
  s["scenario_config"] = spec_.scenario_echo;
  s["junctions"] = Junctions(result);
  return s;
}

// How late a steady world's samples were handled, and its missed deadlines.
void RunSummary::AddClock(nlohmann::json& s, const WorldLink& world) const {
  s["max_step_lateness_s"] = world.max_lateness_s();  // how late a step's sample was handled
  s["missed_deadlines"] = world.missed_deadlines();   // steps whose commands went out late
  // Its distribution: how late each step's sample was handled [s].
  std::vector<double> lateness = world.lateness_s();
  std::sort(lateness.begin(), lateness.end());
  auto q = [&](double p) {
    return lateness.empty()
               ? 0.0
               : lateness[std::min(lateness.size() - 1,
                                   static_cast<size_t>(p * static_cast<double>(lateness.size())))];
  };
  s["step_lateness_s"] = {
      {"steps", lateness.size()}, {"p50", q(0.5)},    {"p90", q(0.9)},
      {"p99", q(0.99)},           {"p999", q(0.999)}, {"max", world.max_lateness_s()}};
}

// The controller's solver counts, and the settings of its plans.
void RunSummary::AddSolvers(nlohmann::json& s, const SolverCounters& c) const {
  s["solver_failures"] = c.failures;
  s["solver_infeasible"] = c.infeasible;
  s["first_solver_failure"] = c.first_failure;
  s["fallbacks"] = c.fallbacks;
  s["unsafe_fallbacks"] = c.unsafe_fallbacks;
  s["solves"] = c.solves;
  s["solves_skipped"] = c.skipped;  // refused by ReachBound, without a solve
  // The second opinion on the solves that failed (solver_failures): how many
  // were retried, and how many of those gave the plan used or proved infeasibility.
  s["fallback_solver"] = fallback_solver_;
  s["fallback_solver_solves"] = c.fallback_solver_solves;
  s["fallback_solver_successes"] = c.fallback_solver_successes;
  s["fallback_solver_infeasible"] = c.fallback_solver_infeasible;
  s["fallback_solver_time_s"] = c.fallback_solver_time_s;
  // Liveness: the most consecutive deferrals of one robot, and why.
  s["max_consecutive_deferrals"] = {{"count", c.max_deferral_streak},
                                    {"robot", c.max_deferral_streak_robot},
                                    {"causes", c.max_deferral_streak_causes}};
  s["solve_time_s"] = c.solve_time_s;
  s["solver"] = solver_;
  s["plan_step_s"] = spec_.controller.plan_step_s;
  s["coordination_period_s"] = spec_.controller.coordination_period_s;
  // A network's junctions off phase, each by its offset (absent: all at kT_c).
  if (!spec_.coordination_offsets_s.empty())
    s["coordination_offsets_s"] = spec_.coordination_offsets_s;
}

}  // namespace intman
