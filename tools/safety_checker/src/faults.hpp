#pragma once
// The checks of a run's faults (internal; docs/design.md §12, §17).
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "intman_check/checker.hpp"
#include "run_data.hpp"

namespace intman_check::detail {

// Where the rest of the checker records a violation.
using ViolationSink = std::function<void(Kind kind, double t, std::int64_t robot,
                                         std::int64_t other, double amount, std::string detail)>;

// What the run's other checks know of its time and bounds.
struct RunFrame {
  double dt = 0.0;
  std::optional<double> last_observable;  // the last time whose rows the run records
  double brake = 2.0;                     // |umin| [m/s^2]
  double tol = 1e-9;
  double zone_margin = 0.0;
  bool judge_dynamics = true;  // false: the rows are measured (--no-dynamics)
};

// The faults of faults.csv in report.faults, and the attribution of the
// collisions the other checks find to them.
class FaultLedger {
 public:
  FaultLedger(const RunData& data, CheckReport& report);

  // Is `kind` a collision that a stall or lag may cause?
  static bool IsCollision(Kind kind);
  // A collision found at t: true when it is outside the design (recorded
  // here and not a violation); false when it stays a violation (tallied on
  // its fault, if it has one).
  bool Outside(Kind kind, double t, std::int64_t robot, std::int64_t other, double amount,
               const std::string& detail);
  // The closures and the robots still in the RoI at the run's end.
  void CheckAfterRun(const RunData& data, const RunFrame& frame, const ViolationSink& violation);

 private:
  std::optional<std::size_t> Attribute(double t, std::int64_t robot, std::int64_t other) const;
  void Note(std::size_t fault, FaultFinding finding);
  const Row* FirstRowFrom(const RunData& data, std::size_t r, double t, double tol) const;
  void CheckClosure(const RunData& data, const RunFrame& frame, std::size_t fault,
                    const ViolationSink& violation);
  void CheckStillInRoi(const RunData& data, const RunFrame& frame, const ViolationSink& violation);
  std::optional<std::size_t> HeldForGood(const RunData& data, const RunFrame& frame, int robot,
                                         double x) const;
  std::string Name(std::size_t fault) const;

  const RunData& data_;
  CheckReport& report_;
  std::vector<std::vector<std::size_t>> rows_;  // row indices per robot, by time
};

}  // namespace intman_check::detail
