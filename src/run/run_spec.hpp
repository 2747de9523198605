#pragma once
// What a run is asked to do (RunSpec) and what it gave (RunResult).
#include <csignal>
#include <cstdint>
#include <exception>
#include <map>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "intman/coordination_state.hpp"
#include "intman/stream_metrics.hpp"
#include "util/interrupt.hpp"

namespace intman {

class FaultInjection;  // run/fault_injection.hpp
class FaultCosts;      // run/fault_costs.hpp

// NOLINTNEXTLINE(bugprone-exception-escape): nlohmann::json members; copies may allocate
struct RunSpec {
  std::string scenario;  // scenario name
  std::string policy;
  std::string backend;
  uint64_t seed = 0;
  double sim_step_s = 0.1;       // simulation step; divides the plan step [s]
  double robot_width_m = 0.0;    // body width, written to robots.csv for the checker [m]
  double duration_s = 300.0;     // arrival window [s]
  double warmup_s = 90.0;        // robots arriving before are not counted [s]
  double drain_limit_s = 600.0;  // the run may continue this long after the window [s]
  ControllerConfig controller;
  // On a network, each junction's coordination offset by junction id
  // (timing.coordination_offsets, docs/design.md §18.2); absent: 0.
  std::map<std::string, double> coordination_offsets_s;
  nlohmann::json scenario_echo;  // the effective scenario, copied into summary.json
  // The SUMO network the geometry comes from, copied into the run directory as
  // network.net.xml so that the run renders anywhere (empty: none).
  std::string net_file;
  bool show_progress = false;  // progress lines on stderr
  // Which trajectory solves to save as problems.jsonl: none, failed (not
  // optimal), slow (over 1 s, or failed) or all.
  std::string save_problems = "none";
  // Set (to the signal's number) by a signal handler to stop the run between
  // steps; RunStream then throws RunInterrupted and writes nothing more.
  const volatile std::sig_atomic_t* interrupted = nullptr;
  // Solver that retries the problems the trajectory solver fails on
  // (IntersectionController::SetFallbackSolver): ipopt or none. Not used when
  // it is the trajectory solver itself.
  std::string fallback_solver = "ipopt";
  // Worlds whose robots track their plans only within b (the lab, paper §VI):
  // the controller plans from the plans' own states (perfect prediction)
  // rather than from measured ones, and the k-th coordinated phase is
  // computed this long before kT_c (N_p·Δ_c + δ), from the states the plans
  // predict for kT_c.
  bool plan_from_predictions = false;
  double coordination_lead_s = 0.0;
  // The tracking error bound b the geometry is padded with, by which the
  // safety monitor judges measured states (SafetyMonitor::SetTrackingBound):
  // the lab plans with L + 2b and is judged with L.
  double judged_tracking_bound_m = 0.0;
  // Worlds whose record cannot be made again (the lab's robots): an interrupt
  // or a failure during the run ends it early instead of unwinding it; the
  // world stops its robots (Backend::EndEarly) and the run writes what it ran
  // (RunResult::ended_early).
  bool record_ended_early = false;
  // The faults injected into the world (docs/design.md §17), and what became of
  // them (faults.csv, summary.json); null: none, and nothing is changed.
  std::shared_ptr<FaultInjection> faults;
  // What the faults cost against the stream without them (see
  // docs/design.md §17.5); null: not measured (no faults, or a world that
  // cannot run the stream again). An observer of the run, which the run loop
  // gives the robots' records at its end.
  std::shared_ptr<FaultCosts> fault_costs;
};

// Thrown by RunStream (and by a world's start-up) when RunSpec::interrupted is set.
using RunInterrupted = Interrupted;

// Why a run with RunSpec::record_ended_early ended before its end.
struct EarlyEnd {
  std::string reason;  // one line: "interrupted (signal 2)", the failure's message
  int signal = 0;      // the interrupt's signal; 0: none
  // The failure, to be reported once the run is written; null for an
  // interrupt, and for the replay of a session that ended early.
  std::exception_ptr failure;
};

// What one managed junction gave: the robots admitted into its region and
// those that left its intersection by the end, and the metrics of
// docs/design.md §11.1 over its robots alone (with one junction, the run's).
struct JunctionResult {
  std::string junction;  // SumoIntersection::junction_id
  int robots_admitted = 0;
  int robots_exited = 0;
  StreamMetrics metrics;
};

// One robot's crossing of one managed junction (a row of legs.csv): when it
// came into that junction's region and when its coordinated plan had it
// enter and leave the junction's intersection.
struct LegTimes {
  int robot = 0;
  std::string junction;  // SumoIntersection::junction_id
  int lane = 0;          // its lane path there
  double t_arrival = 0.0;
  std::optional<double> t_enter;
  std::optional<double> t_exit;
  std::optional<double> t_coord;  // the start of its coordinated phase there
};

// NOLINTNEXTLINE(bugprone-exception-escape): as RunSpec
struct RunResult {
  StreamMetrics metrics;
  std::vector<JunctionResult> junctions;  // per managed junction, by junction id
  std::vector<LegTimes> legs;             // by robot, each robot's in route order
  int safety_violations = 0;
  int world_collisions = 0;           // collisions the world registered (SUMO's list)
  double max_tracking_error_m = 0.0;  // max |x_world - x_plan| (worlds with own state)
  std::string first_violation;
  SolverCounters solver;
  int robots_admitted = 0;
  int robots_exited = 0;
  bool completed = false;  // every robot left the RoI before the drain limit
  // The world ended the run (WorldSample::ended): why.
  std::optional<std::string> ended_by_world;
  // It ended early (RunSpec::record_ended_early): why.
  std::optional<EarlyEnd> ended_early;
  double end_time_s = 0.0;
  double wall_time_s = 0.0;
  nlohmann::json summary;  // what summary.json holds
};

}  // namespace intman
