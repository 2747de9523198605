#pragma once
// What both run loops share (docs/design.md §9.3): the RunLoop of run_loop.hpp, whose
// controller plans every robot, and the world-driven loop of native_run.hpp.
// The settings they read of the RunSpec, the stream's queues, the world
// behind a link that times it, checks its clock and tells its collisions, the
// observers with the summary among them, and the skeleton of a step.
#include <chrono>
#include <csignal>
#include <cstddef>
#include <deque>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "demand/stream_generator.hpp"
#include "intman/coordination_state.hpp"
#include "intman/safety_monitor.hpp"
#include "network/network.hpp"
#include "run/run_observer.hpp"
#include "run/run_spec.hpp"
#include "run/run_summary.hpp"
#include "world/backend.hpp"

namespace intman {

// What the loops read of the RunSpec, read here once (RunSummary reads the
// settings summary.json echoes).
struct LoopSettings {
  explicit LoopSettings(const RunSpec& source);
  double step_s;                // simulation step dt [s]
  double duration_s;            // arrival window [s]
  double warmup_s;              // robots arriving before are not counted [s]
  long long last_step;          // the drain limit after the window, in steps
  ControllerConfig controller;  // T_c, T_h, the plan step and the rest
  std::map<std::string, double> coordination_offsets_s;  // by junction, on a network [s]
  std::string fallback_solver;                           // ipopt or none
  bool plan_from_predictions;                            // plan from the plans' states (the lab)
  double coordination_lead_s;      // phase k is computed this long before kT_c [s]
  double judged_tracking_bound_m;  // b, by which the monitor judges measured states [m]
  const volatile std::sig_atomic_t* interrupted;  // set by a signal handler
  bool record_ended_early;                        // RunSpec::record_ended_early
  const RunSpec* spec;                            // for the observers' RunStart only
};

// The network's only junction: the loops' lanes, queues and monitor are one
// junction's until issue 32 (std::invalid_argument for several).
const SumoIntersection& OnlyJunction(const Network& network);

// The run's observers, told in the order given (run_observer.hpp).
class ObserverList final : public RunObserver {
 public:
  explicit ObserverList(std::vector<RunObserver*> observers) : observers_(std::move(observers)) {}
  void Add(RunObserver* o) { observers_.push_back(o); }
  void OnStart(const RunStart& s) override;
  void OnSolve(const TrajectoryProblem& p, const SolveResult& r) override;
  void OnCoordination(double t, const CoordinationStats& stats) override;
  void OnSupervision(double t, const Supervision& s) override;
  void OnStep(const StepSample& s) override;
  void OnCollision(const WorldCollision& c) override;
  void OnFinish(const std::map<int, RobotRecord>& robots, const RunResult& result) override;

 private:
  std::vector<RunObserver*> observers_;
};

// The robots of the stream not yet handed to the world, per entry (the
// first leg's junction and lane path), in order of tentative arrival (a tie
// keeps the stream's order).
class StreamQueues {
 public:
  explicit StreamQueues(const std::vector<TentativeRobot>& stream);
  // Offers each lane's robots due by t, front first, to `hand`, which
  // returns whether it took the robot; a lane stops at its first refusal
  // (lanes queue in order).
  template <class Hand>
  void HandOver(double t, Hand&& hand) {
    for (auto& [entry, q] : lanes_)
      while (!q.empty() && q.front()->t_tentative <= t + 1e-9) {
        if (!hand(entry.second, *q.front())) break;
        q.pop_front();
      }
  }
  bool empty() const;   // every robot handed over
  size_t size() const;  // the robots not handed over

 private:
  std::map<std::pair<std::string, int>, std::deque<const TentativeRobot*>> lanes_;
};

// The world as the loops call it: every call timed (the world's own cost),
// each sample checked against the run's clock, the collisions it registers
// told to the observers. The run's clock starts when the world does.
class WorldLink {
 public:
  WorldLink(Backend& backend, RunObserver& observers);
  const Backend& backend() const { return backend_; }
  bool steady() const { return kind_ == ClockKind::kSteady; }
  WorldSample Start();
  RobotReport Admit(const RobotParams& params, RobotState state,
                    const std::vector<RouteLeg>& route);
  void AnswerEntry(int robot, bool granted);
  void EndEarly(const std::string& reason) { backend_.EndEarly(reason); }
  // The world to t_next, each robot following its plan; on a steady clock,
  // a step whose commands go out after t_next is a missed deadline.
  WorldSample Step(const PlanTable& plans, double t_next);
  // The clock check of the step at t: a simulated world is at t to the
  // rounding of its own clock (else a WorldError); a steady one reports when
  // it measured, and the run notes how late it handles the sample.
  void CheckTime(const WorldSample& sample, double t);
  void CountRobotSteps(size_t robots) { robot_steps_ += static_cast<long long>(robots); }

  double backend_s() const { return backend_s_; }         // wall time inside the world [s]
  long long robot_steps() const { return robot_steps_; }  // robots in the RoI, summed
  int collisions() const { return collisions_; }          // registered by the world
  const std::vector<double>& lateness_s() const { return lateness_s_; }  // of each step [s]
  double max_lateness_s() const { return max_lateness_s_; }
  long long missed_deadlines() const { return missed_deadlines_; }

 private:
  Backend& backend_;
  RunObserver& observers_;
  ClockKind kind_;
  std::optional<RunClock> clock_;  // from Start
  double backend_s_ = 0.0;
  long long robot_steps_ = 0;
  int collisions_ = 0;
  std::vector<double> lateness_s_;  // steady clocks only
  double max_lateness_s_ = 0.0;
  long long missed_deadlines_ = 0;
};

// The phases one loop takes at each step, which RunFrame::Drive calls.
class LoopSteps {
 public:
  virtual ~LoopSteps() = default;
  // Every phase of the step at t, from the world's sample up to what the
  // world is to do until the next step (plans()); true when the run is complete.
  virtual bool Step(double t, WorldSample& sample) = 0;
  // After the end checks, before the world steps.
  virtual void BeforeWorldStep(double /*t*/) {}
  virtual const PlanTable& plans() const = 0;
};

// One run's shared state, and the skeleton both loops drive it with.
struct RunFrame {
  RunFrame(Backend& backend, const std::vector<TentativeRobot>& stream, const RunSpec& spec,
           const std::vector<RunObserver*>& observers);
  // Tells every observer that the run starts.
  void Start(const Geometry& geometry, bool world_state, bool has_plans,
             const Network* network = nullptr, const std::vector<ChainedLink>* links = nullptr);
  // From the world's first sample: each step checks for an interrupt and the
  // clock, takes `steps`' phases, and ends the run when they say it is
  // complete, at the drain limit or when the world ends it; otherwise the
  // world steps. Returns n, the steps taken (the run ends at n·dt). With
  // record_ended_early, an interrupt or a failure ends the run early
  // (EndEarly) where it would otherwise throw.
  long long Drive(LoopSteps& steps);
  // What both loops do at the end: the safety counts, the world's collisions
  // and the wall time into the result, its summary (with `extra` merged in),
  // and every observer's OnFinish.
  RunResult Finish(const std::map<int, RobotRecord>& robots, const SafetyCounts& safety,
                   const nlohmann::json& extra = nlohmann::json::object());
  // The run ends here before its end: the world is told at once (it stops
  // its robots), the result says why.
  void EndEarly(EarlyEnd end);

  std::chrono::steady_clock::time_point wall_start;
  LoopSettings settings;
  RunSummary summary;
  ObserverList observers;  // the caller's, then the summary
  StreamQueues queues;
  WorldLink world;
  RunResult result;
};

}  // namespace intman
