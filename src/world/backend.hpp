#pragma once
// The contract between the run loop and a world (docs/design.md §9.1): report the robots
// in the region of interest with their longitudinal state, timestamped on the
// run's clock; admit new robots (or report those that arrive on their own);
// and make each robot follow the trajectory it was given. Switching backend is
// a flag, not a code change; the controller is the same under every backend.
#include <chrono>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "intman/geometry.hpp"
#include "intman/robot.hpp"
#include "intman/trajectory.hpp"
#include "network/lane_path_shape.hpp"
#include "network/network.hpp"

namespace intman {

struct RobotReport {
  int id = 0;
  int lane = 0;
  RobotState state;               // what the world reports (lane coordinate of the front, speed)
  std::optional<PlanePose> pose;  // worlds with a plane only
  std::string junction;           // the managed junction it crosses (network/network.hpp)
  std::optional<int> body;        // the world's own body, where it is not the robot (a lab robot)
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
// loop adds them in the order of the sample's robots, the order in which
// backends look them up, so a lookup there is O(1) (any other order still
// works, by a scan).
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
  // Every (robot, plan), in the order added (a layer over the world, such as
  // the fault injection of run/fault_injection.hpp, rewrites some of them).
  const std::vector<std::pair<int, const Trajectory*>>& entries() const { return entries_; }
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

// How a world's time passes (docs/design.md §9.2). Simulated (kinematic, SUMO): only
// when the world steps, by exactly one step each time, so a run goes as fast
// as it computes. Steady (lab robots): on its own, as a monotonic wall clock,
// and the run must keep up with it.
enum class ClockKind { kSimulated, kSteady };
std::string to_string(ClockKind kind);

// The run's clock, owned by the run loop and lent to the world at Start().
// Times are seconds since the run started.
class RunClock {
 public:
  explicit RunClock(ClockKind kind);
  ClockKind kind() const { return kind_; }
  // Wall time since the run started [s] (under either kind).
  double elapsed_s() const;
  // Steady: blocks until elapsed_s() >= t_s. Simulated: returns at once (the
  // world's own stepping is its time).
  void WaitUntil(double t_s) const;

 private:
  ClockKind kind_;
  std::chrono::steady_clock::time_point start_;
};

// A robot that entered the region of interest on its own (a lab robot coming
// round the perimeter), not through Backend::Admit.
struct RobotArrival {
  RobotParams params;
  RobotState state;  // at the RoI entry, when it was seen there
};

// A robot that will reach the RoI entry on its own (a lab robot coming round
// the perimeter) and asks to enter at t_entry_s, a later step of the run, in
// state `entry` (x = -d). The run loop answers before the next step
// (Backend::AnswerEntry): granted, the robot is admitted then and its plan
// starts at t_entry_s; refused, it stops before the entry and asks again.
// Asking ahead is how a world that takes time to act gets its plan in time
// (paper §VI: the provisional phase is computed Δ_p + δ before t_A).
struct EntryRequest {
  RobotParams params;
  double t_entry_s = 0.0;
  RobotState entry;
};

// A stretch [from_m, to_m] of a lane, in the lane's coordinate (the
// controller's: x = 0 at its padded conflict zone's entry).
struct LaneStretch {
  int lane = 0;
  double from_m = 0.0;
  double to_m = 0.0;
};

// A region closed during [start_s, end_s) (a person crossing an aisle, a
// pallet; docs/design.md §17), as it is known at a sample: since known_s,
// its announcement, or for an unannounced one the first step a robot was in it.
struct ClosureNotice {
  int fault = 0;                    // its row in faults.csv
  std::vector<LaneStretch> region;  // a lane's conflict zone is [0, w] of the lane
  double start_s = 0.0;
  std::optional<double> end_s;  // none: to the end of the run
  double known_s = 0.0;
  bool announced = false;
};

// What a world reports at one instant.
struct WorldSample {
  double t_s = 0.0;                          // when the reports hold, on the run's clock [s]
  std::vector<RobotReport> robots;           // in the RoI, in admission order
  std::vector<RobotArrival> arrivals;        // entered on their own since the last sample
  std::vector<EntryRequest> entry_requests;  // ask to enter at a later step
  std::vector<WorldCollision> collisions;    // registered by the world since the last sample
  // The closures known by now and not over yet (a run with faults only).
  std::vector<ClosureNotice> closures;
  // The world ended the run here (the lab's e-stop, once every robot stood
  // still): why, in one line. The run stops and writes what it has.
  std::optional<std::string> ended;
  // A recorded session that ended early (Backend::EndEarly) ends here in its
  // replay too: the reason the session gives. The run ends as that run did.
  std::optional<std::string> ended_early;
};

class Backend {
 public:
  virtual ~Backend() = default;
  virtual std::string name() const = 0;
  virtual ClockKind clock() const { return ClockKind::kSimulated; }
  // True when the reports are what a world measured or simulated on its own
  // (SUMO, lab) rather than the plan integrated exactly; the run then also
  // records the plan (x_plan) and the poses next to it.
  virtual bool reports_world_state() const { return false; }
  // The world at t = 0 of the run. `clock` outlives the backend's run and is
  // the time base of every sample.
  virtual WorldSample Start(const RunClock& clock) = 0;
  // Puts a robot at the RoI entry of its lane (x = -d) with speed state.v,
  // now, to follow `route` (its legs, the first through params.lane; empty
  // or one leg: its lane path alone); returns how the world reports it until
  // the next sample (which holds it too).
  virtual RobotReport Admit(const RobotParams& params, RobotState state,
                            const std::vector<RouteLeg>& route) = 0;
  // Every robot in the RoI follows its plan until `until_s` on the run's
  // clock (a simulated world steps once to it; a steady one waits for it);
  // returns the world then. Robots whose front passed the end of the RoI have
  // left it.
  virtual WorldSample Step(const PlanTable& plans, double until_s) = 0;
  // The answer to an EntryRequest of the last sample (worlds that ask).
  virtual void AnswerEntry(int /*robot*/, bool /*granted*/) {}
  // A stall of a body the world drives itself outside the RoI (a lab robot
  // on its ring, RobotReport::body): stalled, it brakes at its braking bound
  // to a standstill and stands until let go (stalled = false). Returns false
  // where the world has no such body, or cannot stall it there now (in the
  // RoI its plan carries a stall; between its entry's grant and the entry;
  // where, standing, it would close an exit of the RoI). Worlds without such
  // bodies keep this default.
  virtual bool StallBody(int /*body*/, bool /*stalled*/) { return false; }
  // The run ends here, before its end (an interrupt, a failure; `reason`
  // in one line): a world of real robots stops them now, before the run
  // writes its outputs, and a world that records its session marks the end
  // there (docs/design.md §9.6). Shutdown follows.
  virtual void EndEarly(const std::string& /*reason*/) {}
  // Ends the world's run (stops every robot); safe to call more than once.
  virtual void Shutdown() {}
};

}  // namespace intman
