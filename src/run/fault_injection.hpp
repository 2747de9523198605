#pragma once
// The faults of a run injected into its world, the same for every world
// (docs/design.md §17): a layer on the world contract (WithFaults) that
// rewrites the plan a faulty robot is given each step, so that the kinematic
// world, SUMO and the lab's robots all do the same faulty thing. A stall
// brakes the robot at its braking bound to a standstill and holds it; a lag
// scales its commanded acceleration (u > 0) and caps its speed at the fraction
// of its speed bound; once its faults are over it follows its plans again
// (the controller re-plans a robot off its plan, docs/design.md §17.4). Closures change
// no robot: they are told to the controller's side in every sample
// (WorldSample::closures) from when they are known.
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <random>
#include <set>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "demand/stream_generator.hpp"
#include "intman/geometry.hpp"
#include "intman/trajectory.hpp"
#include "scenario/fault_spec.hpp"
#include "world/backend.hpp"

namespace intman {

// Checks the faults against the network's lanes, the stream's robots
// (`stream` null: robots that come on their own, whose ids are not known
// before) and the bodies the world drives itself (World::bodies, the lab's
// robots): InputError "SOURCE: faults[I].KEY: problem".
void CheckFaults(const FaultList& faults, const Geometry& geometry,
                 const std::vector<TentativeRobot>* stream, const std::vector<int>& bodies = {});

// One row of faults.csv: a fault as it happened (or did not).
struct FaultRecord {
  int fault = 0;  // 1, 2, ...: the listed faults in order, then the drawn ones as drawn
  FaultKind kind = FaultKind::kStall;  // stall, lag or closure (a drawn one: its kind)
  std::optional<int> robot;      // stall, lag: whose, once known (a stall on the lab's ring: none)
  std::optional<int> lab_robot;  // a stall of a lab robot: its id in the lab configuration
  std::optional<int> lane;       // its lane, or the closure's one lane
  std::vector<LaneStretch> region;       // closure
  std::optional<double> begin_s, end_s;  // begin: when it took effect; end: none, for good
  std::optional<double> known_s;         // closure: announced or found
  bool announced = false;                // closure: known_s is its announcement
  double fraction = 1.0;                 // lag
  std::string origin;                    // "FILE faults[I]", or "drawn from FILE faults[I]"
};

// The faults of one run: what each robot's commands become and what happened.
class FaultInjection {
 public:
  FaultInjection(const FaultList& faults, uint64_t seed, const Geometry& geometry);
  uint64_t seed() const { return seed_; }
  const std::vector<FaultRecord>& records() const { return records_; }
  // summary.json's "faults": the faults that took effect per kind, and
  // those that never did (their robot never came there).
  nlohmann::json Summary() const;

  // The layer's calls (WithFaults), exposed for tests.
  void Admitted(const RobotParams& params);
  // After each sample of the world: triggers faults, draws random ones,
  // finds closures, adds the known ones to the sample.
  void Observe(WorldSample& sample);
  // The plans the world is given from t to t + dt: faulty robots' rewritten.
  const PlanTable& Rewrite(const PlanTable& plans, double t, double dt);
  // Before the step from t: stalls of lab robots outside the RoI begin
  // (where the world can stall them: `stall(body, true)`) and end
  // (`stall(body, false)`), through Backend::StallBody.
  void StallBodies(double t, const std::function<bool(int body, bool stalled)>& stall);

 private:
  struct Active {  // a fault of one robot in effect
    size_t record = 0;
    FaultKind kind = FaultKind::kStall;
    int robot = 0;
    std::optional<double> end_s;
    double fraction = 1.0;
  };
  struct Listed {  // a listed stall or lag
    size_t spec = 0;
    size_t record = 0;
    std::optional<int> robot;  // resolved: by id, or once the nth robot is there
    bool begun = false;
  };
  struct Drawn {  // a robot's draws of one random fault
    std::mt19937_64 engine;
    double exposure_s = 0.0;  // robot-seconds in the world within the fault's interval
    double next_stall = 0.0, next_lag = 0.0;  // the exposure at which the next begins
  };
  void Trigger(const RobotReport& r, double t);
  void Draw(const RobotReport& r, double t, double dt);
  void Begin(FaultRecord record, double t);
  void FindClosures(const WorldSample& sample);
  Trajectory Faulty(const Active& a, const RobotParams& p, const RobotState& s,
                    const Trajectory* plan, double t, double dt) const;

  std::vector<FaultSpec> specs_;
  uint64_t seed_;
  std::vector<FaultRecord> records_;
  std::vector<Listed> listed_;
  std::map<int, RobotParams> params_;           // every robot admitted or seen
  std::map<int, RobotState> last_state_;        // at the last sample
  std::map<int, double> last_x_;                // the sample before (crossing at_m)
  std::map<int, int> lane_count_;               // robots seen per lane so far
  std::map<size_t, int> place_count_;           // per listed fault: robots past its (lane, at_m)
  std::map<std::pair<int, int>, Drawn> drawn_;  // (random fault, robot)
  std::map<size_t, double> closure_start_s_;    // per closure's record: its start_s
  std::vector<Active> active_;
  struct BodyStall {  // a lab robot stalled outside the RoI
    int body = 0;
    std::optional<double> end_s;
  };
  std::vector<BodyStall> body_stalls_;
  std::vector<Trajectory> rewritten_;
  PlanTable table_;
  double last_t_ = 0.0;
};

// `world` with the faults injected; `faults` also outlives the run's outputs.
std::unique_ptr<Backend> WithFaults(std::unique_ptr<Backend> world,
                                    std::shared_ptr<FaultInjection> faults);

}  // namespace intman
