#pragma once
// What each fault of a run cost (docs/design.md §17.5), against the same
// stream run without its faults: the robots it delayed (those the controller
// held or re-planned because of it), how long after its end the last of them
// left the intersection, and the distance and throughput the robots lost
// over that while. An observer of the faulted run (it attributes the
// controller's supervision to the faults); its costs are computed once the
// run ends, for faults.csv and summary.json.
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <vector>

#include <nlohmann/json.hpp>

#include "intman/coordination_state.hpp"
#include "intman/geometry.hpp"
#include "run/prepared_run.hpp"
#include "run/run_observer.hpp"

namespace intman {

class FaultInjection;
class WorldRegistry;

// The same stream without faults: every robot's record and the run's end.
struct FaultFreeRun {
  std::map<int, RobotRecord> robots;
  double end_time_s = 0.0;
  StreamMetrics metrics;
};

// The prepared run's stream again on its world without its faults, writing
// nothing: what its faults are measured against (a world that can run a
// stream again: WorldEntry::batch).
FaultFreeRun RunWithoutFaults(const PreparedRun& run, const WorldRegistry& worlds,
                              NetworkCache& networks);

struct FaultCost {
  std::vector<int> delayed;          // robots held or re-planned because of it, by id
  double delay_s = 0.0;              // Σ over them of t_exit - t_exit without faults (> 0)
  std::optional<double> recovery_s;  // from its end until the last of them left; none: for good
  double distance_lost_m = 0.0;      // Σ over every robot, over [begin, end + recovery]
  double throughput_lost = 0.0;      // (exits without - exits with) / that while [robots/s]
};

class FaultCosts final : public RunObserver {
 public:
  FaultCosts(FaultFreeRun fault_free, std::shared_ptr<const FaultInjection> faults,
             const Geometry& geometry);
  void OnSupervision(double t, const Supervision& s) override;
  // Once the run is over (before its summary is written).
  void Compute(const std::map<int, RobotRecord>& robots, double end_time_s);
  // The cost of faults.csv's row `fault` (1, 2, ...), once computed.
  const FaultCost* cost(int fault) const;
  // summary.json's "fault_costs": per kind, the faults, median and worst
  // recovery, throughput and distance lost; and the stream's J without faults.
  nlohmann::json Summary() const;

 private:
  FaultCost CostOf(size_t record, const std::map<int, RobotRecord>& robots,
                   double end_time_s) const;
  FaultFreeRun fault_free_;
  std::shared_ptr<const FaultInjection> faults_;
  const Geometry& geometry_;
  std::map<size_t, std::set<int>> delayed_;  // record index -> robots
  std::map<int, FaultCost> costs_;           // by fault number
};

}  // namespace intman
