#pragma once
// What summary.json holds (docs/design.md §10), gathered as the run goes: the run's
// settings, its metrics, safety and robot counts, the world's cost and, for a
// run that plans, the solvers' counts and the order search of the coordinated
// phases. The loop tells it what every observer is told and, at the end, puts
// Json() into RunResult::summary before any observer's OnFinish (JsonFiles of
// run_outputs.cpp writes it).
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "demand/stream_generator.hpp"
#include "intman/safety_monitor.hpp"
#include "run/run_observer.hpp"
#include "run/run_spec.hpp"

namespace intman {

class WorldLink;

class RunSummary final : public RunObserver {
 public:
  RunSummary(const RunSpec& spec, const std::vector<TentativeRobot>& stream);
  // The solvers of a run that plans (RunLoop), by name; "none" for no fallback.
  void SetSolvers(std::string solver, std::string fallback_solver);
  void OnStart(const RunStart& start) override;
  void OnCoordination(double t, const CoordinationStats& stats) override;
  void OnSupervision(double t, const Supervision& s) override;
  // The summary of the finished run.
  nlohmann::json Json(const RunResult& result, const SafetyCounts& safety,
                      const WorldLink& world) const;

 private:
  nlohmann::json Settings(const RunResult& result, const SafetyCounts& safety,
                          const WorldLink& world) const;
  void AddClock(nlohmann::json& s, const WorldLink& world) const;
  void AddSolvers(nlohmann::json& s, const SolverCounters& c) const;

  const RunSpec& spec_;
  size_t robots_generated_;
  std::optional<std::pair<double, double>> accel_bounds_;  // (umin, umax) of the stream
  std::string solver_ = "none", fallback_solver_ = "none";
  bool world_state_ = false, has_plans_ = true;
  long search_orders_ = 0;  // crossing orders evaluated by a searching strategy
  int search_phases_ = 0, search_capped_phases_ = 0;
  // What the controller's supervision did (docs/design.md §17.4).
  int off_plan_ = 0, held_ = 0, replanned_ = 0, released_ = 0;
};

}  // namespace intman
