#pragma once
// trajectories.csv streamed one simulation step at a time, so that memory does
// not grow with the run's length.
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "network/lane_path_shape.hpp"

namespace intman {

enum class TrajectoryPhase { kProvisional, kCoordinated };

struct TrajectoryRow {
  int robot = 0, lane = 0;
  double x = 0.0, v = 0.0;  // lane coordinate of the front [m], speed [m/s]
  TrajectoryPhase phase = TrajectoryPhase::kProvisional;
  std::optional<PlanePose> pose;  // the world's own (SUMO runs: pos_x, pos_y, angle)
  std::string junction;           // on a network: whose region (lane and x are its); else ""
};

struct TrajectoryStep {
  double t = 0.0;  // [s]
  std::vector<TrajectoryRow> robots;
};

class TrajectoryReader {
 public:
  // Throws InputError when the file is missing or lacks a column.
  explicit TrajectoryReader(const std::filesystem::path& file);
  ~TrajectoryReader();
  // The next step's rows (the rows of one t); false at the end of the file.
  // Throws InputError naming the file and line of a malformed row.
  bool Next(TrajectoryStep& step);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace intman
