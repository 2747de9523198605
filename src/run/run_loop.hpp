#pragma once
// The run loop (docs/design.md §9.3): owns the clock, admits robots by (6), calls the
// controller's coordinated phase every T_c, makes the backend follow the plans,
// and tells its observers (the run outputs of docs/design.md §10 among them).
#include <vector>

#include "backends/backend.hpp"
#include "demand/stream_generator.hpp"
#include "intman/intersection_controller.hpp"
#include "intman/safety_monitor.hpp"
#include "run/run_observer.hpp"
#include "run/run_spec.hpp"

namespace intman {

// Runs the stream on the backend and tells each observer what happens
// (run_observer.hpp); the outputs of docs/design.md §10 are observers (run_outputs.hpp).
RunResult RunStream(const Geometry& geometry, Backend& backend, const TrajectorySolver& solver,
                    CoordinationStrategy& strategy, const std::vector<TentativeRobot>& stream,
                    const RunSpec& spec, const std::vector<RunObserver*>& observers);

// What every run's summary.json holds (docs/design.md §10.2): the run's settings, its
// metrics, safety counts and robot counts. RunStream adds the controller's.
nlohmann::json StreamSummary(const RunSpec& spec, const RunResult& result,
                             const SafetyCounts& safety, const Backend& backend,
                             const std::vector<TentativeRobot>& stream);
// The world's own cost: its wall time and the robot-steps it simulated.
void AddBackendCost(nlohmann::json& summary, double backend_s, long long robot_steps);

}  // namespace intman
