#pragma once
// A run's records in memory, column by column, as the files of docs/design.md
// §10.2 hold them: the same columns, and each value as a reader of the file
// gets it back (the files round their numbers; so do these). The Python module
// hands them to NumPy as structured arrays (docs/design.md §16).
#include <cstdint>
#include <string>
#include <vector>

#include "run/run_observer.hpp"

namespace intman::python {

enum class ColumnKind { kInteger, kNumber, kText };

// One column of a table; a blank field of a file is NaN in a number column.
struct Column {
  std::string name;
  ColumnKind kind = ColumnKind::kNumber;
  std::vector<int64_t> integers;
  std::vector<double> numbers;
  std::vector<std::string> texts;
  size_t size() const;
};

struct Table {
  std::vector<Column> columns;
  // A table of these columns, each "name:i", "name:f" or "name:s".
  static Table Of(const std::vector<std::string>& specs);
  size_t rows() const { return columns.empty() ? 0 : columns.front().size(); }
};

// The value a reader of robots.csv, phases.csv or collisions.csv gets for
// `v` (written with 12 significant digits), and of the 9-decimal timings.
double AsWritten(double v);
double AsWrittenFixed9(double v);

// robots.csv, legs.csv, trajectories.csv, phases.csv and collisions.csv, as
// the run's file outputs (run/run_outputs.cpp) write them, kept in memory.
class RunRecords final : public RunObserver {
 public:
  void OnStart(const RunStart& start) override;
  void OnCoordination(double t, const CoordinationStats& stats) override;
  void OnStep(const StepSample& sample) override;
  void OnCollision(const WorldCollision& collision) override;
  void OnFinish(const std::map<int, RobotRecord>& robots, const RunResult& result) override;

  Table robots, legs, trajectories, phases, collisions;

 private:
  const Geometry* geometry_ = nullptr;
  double robot_width_m_ = 0.0;
  bool world_state_ = false;
  bool has_plans_ = true;
};

}  // namespace intman::python
