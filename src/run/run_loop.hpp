#pragma once
// The run loop (docs/design.md §9.3): owns the clock, admits robots by (6), calls the
// controller's coordinated phase every T_c, makes the backend follow the plans,
// and tells its observers (the run outputs of docs/design.md §10 among them).
#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "demand/stream_generator.hpp"
#include "intman/intersection_controller.hpp"
#include "intman/safety_monitor.hpp"
#include "network/network.hpp"
#include "run/run_frame.hpp"
#include "run/run_observer.hpp"
#include "run/run_spec.hpp"
#include "world/backend.hpp"

namespace intman {

// Runs the stream on the backend and tells each observer what happens
// (run_observer.hpp); the outputs of docs/design.md §10 are observers (run_outputs.hpp).
// The network's every managed junction gets its own control; the loop runs
// one junction until issue 32 (std::invalid_argument for several).
RunResult RunStream(const Network& network, Backend& backend, const TrajectorySolver& solver,
                    CoordinationStrategy& strategy, const std::vector<TentativeRobot>& stream,
                    const RunSpec& spec, const std::vector<RunObserver*>& observers);

// The control of one managed junction: its controller and its safety monitor.
struct JunctionControl {
  JunctionControl(const Geometry& geometry, const LoopSettings& settings,
                  const TrajectorySolver& solver, CoordinationStrategy& strategy,
                  const TrajectorySolver* fallback_solver, RunObserver& observers);
  IntersectionController controller;
  SafetyMonitor monitor;
};

// Every managed junction's control, by junction id (SumoIntersection::junction_id).
using JunctionControls = std::map<std::string, JunctionControl>;

// T_c, which the simulation step must divide (std::invalid_argument otherwise).
double CoordinationPeriod(const LoopSettings& settings);

// The solver that retries the trajectory solver's failures, if any
// (RunSpec::fallback_solver; never the trajectory solver itself).
std::unique_ptr<TrajectorySolver> MakeFallbackSolver(const std::string& name,
                                                     const TrajectorySolver& solver);

// What one junction's controller gave by end_time_s: its robots, those that
// left its intersection, and the metrics over them (docs/design.md §11.1).
JunctionResult ResultOf(const std::string& junction, const IntersectionController& c,
                        const LoopSettings& settings, double end_time_s);

// The loop of a run whose controller plans every robot (RunStream). Each
// step: sample (the world's robots and the states to plan from) ->
// coordinate (the coordinated phase, every T_c) -> admit (by (6)) ->
// command (the plan each robot follows) -> monitor (safety, tracking, the
// observers). The skeleton around the steps is RunFrame's, shared with the
// world-driven loop.
class RunLoop final : private LoopSteps {
 public:
  RunLoop(const Network& network, Backend& backend, const TrajectorySolver& solver,
          CoordinationStrategy& strategy, const std::vector<TentativeRobot>& stream,
          const RunSpec& spec, const std::vector<RunObserver*>& observers);
  RunResult Run();  // once

 private:
  bool Step(double t, WorldSample& sample) override;
  const PlanTable& plans() const override { return plans_; }

  void Sample(double t, WorldSample& sample);
  void Coordinate(double t);
  void Admit(double t, const WorldSample& sample);
  void GuardClosedApproaches(double t);
  void AdmitArrivals(double t, const std::vector<RobotArrival>& arrivals);
  void AnswerEntryRequests(double t, const std::vector<EntryRequest>& requests);
  bool Grants(const EntryRequest& q, double t) const;
  void AdmitFromQueues(double t);
  void Command(double t);
  const Trajectory& Followed(int id, double t);
  void Monitor(double t);
  bool Complete(double t) const;
  RunResult Finish(long long steps);
  const RobotState* PlanningStateOf(int id) const;
  JunctionControl& ControlOf(const std::vector<RouteLeg>& route);

  const Geometry& geometry_;
  RunFrame frame_;
  const bool world_state_;  // Backend::reports_world_state
  const double period_s_;   // T_c [s]
  std::unique_ptr<TrajectorySolver> fallback_solver_;
  JunctionControls junctions_;
  // The run's only junction, which every lane approaches (a network of
  // junctions looks a robot's junction up instead, as ControlOf does).
  JunctionControl& junction_;
  int next_coordination_ = 1;         // the next coordinated phase k to compute
  std::vector<int> pending_entries_;  // granted an entry that has not come yet
  // Per-step tables, kept across steps so that their memory is reused.
  std::vector<RobotReport> in_roi_;                   // the sample's robots and those admitted
  std::vector<std::pair<int, RobotState>> state_of_;  // what the controller plans from
  PlanTable plans_;
  std::map<int, Trajectory> spliced_;  // plans that start later, joined to those they replace
  std::vector<StepRobot> step_robots_;
  std::vector<MonitoredRobot> monitored_;
};

}  // namespace intman
