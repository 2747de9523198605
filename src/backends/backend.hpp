#pragma once
// The contract between the run loop and a world (DESIGN §1): report the robots
// in the region of interest with their longitudinal state, admit new robots,
// and make each robot follow the trajectory it was given. Switching backend is
// a flag, not a code change; the controller is the same under every backend.
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "intman/geometry.hpp"
#include "intman/robot.hpp"
#include "intman/trajectory.hpp"

namespace intman {

// Where a world that has a plane (SUMO) puts a robot: the centre of its front
// edge and its heading, as SUMO reports them (Vehicle.getPosition/getAngle).
struct PlanePose {
  double x_m = 0.0;          // [m], network frame
  double y_m = 0.0;          // [m], network frame
  double heading_deg = 0.0;  // navigational: 0 = north (+y), clockwise [deg]
};

struct RobotReport {
  int id = 0;
  int lane = 0;
  RobotState state;               // what the world reports (lane coordinate of the front, speed)
  std::optional<PlanePose> pose;  // worlds with a plane only
};

// A collision the world itself registered (SUMO's collision list).
struct WorldCollision {
  double t = 0.0;    // time of the step that ended in it [s]
  int robot = 0;     // collider
  int other = 0;     // victim
  std::string type;  // SUMO's collision type, e.g. "collision", "junction"
  std::string lane;  // SUMO lane id
};

// The plan each robot in the world follows in a step, by robot id. The run
// loop adds them in Observe() order, the order in which backends look them up,
// so a lookup there is O(1) (any other order still works, by a scan).
class PlanTable {
 public:
  PlanTable() = default;
  // From a map of plans (tests build their plans that way).
  PlanTable(const std::map<int, const Trajectory*>& plans) {  // NOLINT(google-explicit-constructor)
    for (const auto& [robot, plan] : plans) Add(robot, plan);
  }
  void Clear() {
    entries_.clear();
    next_ = 0;
  }
  void Add(int robot, const Trajectory* plan) { entries_.emplace_back(robot, plan); }
  // The plan of the robot, or nullptr when it has none.
  const Trajectory* Find(int robot) const {
    const size_t n = entries_.size();
    for (size_t i = 0; i < n; ++i) {
      const size_t j = (next_ + i) % n;
      if (entries_[j].first == robot) {
        next_ = j + 1;
        return entries_[j].second;
      }
    }
    return nullptr;
  }

 private:
  std::vector<std::pair<int, const Trajectory*>> entries_;
  mutable size_t next_ = 0;  // where the next lookup starts
};

class Backend {
 public:
  virtual ~Backend() = default;
  virtual std::string name() const = 0;
  // Simulated time of the world [s].
  virtual double time() const = 0;
  // Put a robot at the RoI entry of its lane (x = -d) with speed state.v, now.
  virtual void Admit(const RobotParams& params, RobotState state) = 0;
  // Robots in the RoI now, in admission order.
  virtual std::vector<RobotReport> Observe() const = 0;
  // Advance one simulation step; every robot in the RoI follows its plan.
  // Robots whose front passes the end of the RoI leave it.
  virtual void Step(const PlanTable& plans) = 0;
  // True when Observe() reports what a world measured or simulated on its own
  // (SUMO, lab) rather than the plan integrated exactly; the run then also
  // records the plan (x_plan) and the poses next to it.
  virtual bool reports_world_state() const { return false; }
  // Collisions the world registered since the last call (none for worlds
  // that do not detect collisions themselves).
  virtual std::vector<WorldCollision> TakeCollisions() { return {}; }
  virtual void Shutdown() {}
};

// The exact kinematic world (the paper's "ideal simulation"): each robot
// integrates the double integrator exactly with the acceleration its plan
// prescribes over the step (plans switch acceleration only on step boundaries).
std::unique_ptr<Backend> MakeKinematicBackend(const Geometry& geometry, double step_s);

}  // namespace intman
