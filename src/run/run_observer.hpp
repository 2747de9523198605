#pragma once
// What a run tells those who watch it: the files of docs/design.md §10, progress
// lines, a renderer or a harness that runs many streams in one process. The
// run loop (run_loop.hpp) calls every observer at the same points of each
// step, in the order they were given; an observer that throws ends the run.
#include <map>
#include <vector>

#include "intman/geometry.hpp"
#include "intman/intersection_controller.hpp"
#include "intman/trajectory_problem.hpp"
#include "intman/trajectory_solver.hpp"
#include "network/network.hpp"
#include "run/network_links.hpp"
#include "run/run_spec.hpp"
#include "world/backend.hpp"

namespace intman {

struct RunStart {
  const Geometry* geometry = nullptr;
  const RunSpec* spec = nullptr;
  // The world reports states of its own (SUMO, the lab), with plane poses
  // where it has them, rather than integrating the plans exactly.
  bool world_state = false;
  // The robots follow IntMan's plans; false when the world's own logic drives
  // them (sumo-native): then there is no plan to record (x_plan stays empty).
  bool has_plans = true;
  // A run on a network of several junctions: the network as the run plans it
  // (geometry is its first junction's) and its links; null on one junction.
  const Network* network = nullptr;
  const std::vector<ChainedLink>* links = nullptr;
};

// A robot of the RoI at one step: what the world reported and what it executes.
struct StepRobot {
  const RobotReport* report = nullptr;
  const RobotRecord* record = nullptr;
  double u = 0.0;      // the plan's acceleration at t [m/s^2]
  RobotState planned;  // the plan at t (filled when RunStart::world_state)
};

struct StepSample {
  double t = 0.0;                                  // [s]
  const std::vector<StepRobot>* robots = nullptr;  // in the order the world reported them
  int robots_admitted = 0;                         // so far
};

class RunObserver {
 public:
  virtual ~RunObserver() = default;
  virtual void OnStart(const RunStart&) {}
  // Every trajectory solve of the controller (both solvers' on a retry: the
  // first one's).
  virtual void OnSolve(const TrajectoryProblem&, const SolveResult&) {}
  // The coordinated phase at t = kT_c.
  virtual void OnCoordination(double /*t*/, const CoordinationStats&) {}
  // What the controller's supervision did at t (docs/design.md §17.4): robots
  // found off their plan, held, re-planned, released; called only when it did
  // something.
  virtual void OnSupervision(double /*t*/, const Supervision&) {}
  // Every step, after admission, before the world steps.
  virtual void OnStep(const StepSample&) {}
  virtual void OnCollision(const WorldCollision&) {}
  // After the last step, with every robot's record and the result (its
  // summary filled in).
  virtual void OnFinish(const std::map<int, RobotRecord>& /*robots*/, const RunResult&) {}
};

}  // namespace intman
