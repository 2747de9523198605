#pragma once
// The check of one stream of a comparison: intman-check's checks on the rows
// the run produced, handed over in memory with exactly the values that
// trajectories.csv would hold (TrajectoryNumberAsRead), so that a campaign of
// thousands of streams need not write and parse its largest file. The other
// files of the run directory are written and read as usual.
#include <filesystem>

#include "intman_check/checker.hpp"
#include "run/run_observer.hpp"

namespace intman {

// Collects what TrajectoriesCsv writes, as checker rows.
class TrajectoryRowsObserver final : public RunObserver {
 public:
  void OnStart(const RunStart& start) override;
  void OnStep(const StepSample& s) override;
  const intman_check::TrajectoryRows& rows() const { return rows_; }

 private:
  intman_check::TrajectoryRows rows_;
  bool has_plans_ = true;  // RunStart::has_plans: x_plan filled
  bool network_ = false;   // RunStart::network: the junction column
};

}  // namespace intman
