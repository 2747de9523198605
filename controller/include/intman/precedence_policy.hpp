#pragma once
// Precedence policies (docs/design.md §7.1): at each coordination instant kT_c a policy
// gives every robot of V_p(k) a precedence index p_i; Algorithm 2 lets the
// front robot with the largest index cross first (ties: earlier arrival, then
// lower lane id). Every policy implements this interface; policy_registry.hpp
// lists them and makes them by name.
#include <cstdint>
#include <memory>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "intman/geometry.hpp"
#include "intman/robot.hpp"
#include "intman/trajectory.hpp"

namespace intman {

// What a policy may know about one robot of V_p(k).
struct PendingRobot {
  RobotParams params;
  RobotState state;        // at the coordination instant
  double t_arrival = 0.0;  // t_i^A [s]
  int provisional_phases = 0;
};

// A robot of V_s(k): it holds a coordinated plan.
struct ScheduledRobot {
  RobotParams params;
  const Trajectory* plan = nullptr;  // its coordinated plan (valid during Indices())
  std::optional<double> t_exit;      // planned intersection exit [s]
};

// Everything a policy may use at kT_c: heuristics read `pending`; learned
// policies (features of Remark 6) also the scheduled robots and the planning
// parameters. The strategies that optimize (ocp, bestseq, combined) read it
// too and solve through the SequentialOptimizer that Decide is given.
struct CoordinationSnapshot {
  int k = 0;       // coordination index
  double t = 0.0;  // kT_c [s]
  const Geometry* geometry = nullptr;
  std::vector<PendingRobot> pending;      // V_p(k), in lane order (front first)
  std::vector<ScheduledRobot> scheduled;  // V_s(k) robots still in the RoI
  double plan_step_s = 0.0;               // h [s]
  double horizon_s = 0.0;                 // T_h [s]
};

class PrecedencePolicy {
 public:
  virtual ~PrecedencePolicy() = default;
  virtual std::string name() const = 0;
  // One index per snapshot.pending entry; larger crosses first.
  virtual std::vector<double> Indices(const CoordinationSnapshot& snapshot) = 0;
  // True for FCFS: every robot is scheduled by problem (12) when it arrives and
  // there is no provisional phase (docs/design.md §5.4).
  virtual bool schedules_on_arrival() const { return false; }
};

// Time to react and friends, with d = -x the distance to the intersection and
// v clamped to 1e-6 (docs/design.md §7.2).
double TimeToReactIndex(const PendingRobot& robot);           // ttr: -d / v
double ProductDistanceTimeIndex(const PendingRobot& robot);   // pdt: -d * (d / v)
double CombinedDistanceTimeIndex(const PendingRobot& robot);  // cdt: -(0.5 d + 0.5 d / v)

}  // namespace intman
