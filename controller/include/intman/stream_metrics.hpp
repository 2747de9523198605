#pragma once
// Evaluation of a stream (docs/design.md §11.1, paper §V): robots arriving in
// [warmup_s, window_end_s) are counted.
//   J      = Σ_i r_i (x_i(t_A + T_h) - x_i(t_A))
//   TTC_w  = Σ_i r_i (t_X - t_A) / Σ_i r_i        (over counted robots that exited)
//   throughput = intersection exits in [warmup_s, window_end_s) / (window_end_s - warmup_s)
#include <map>
#include <optional>
#include <vector>

#include "intman/coordination_state.hpp"

namespace intman {

struct StreamMetrics {
  int counted_robots = 0;
  int counted_exited = 0;     // counted robots that left the intersection
  double objective = 0.0;     // J [m]
  double ttc_weighted = 0.0;  // [s]
  double throughput = 0.0;    // [robots/s]
};

// What the metrics need of one robot, however its motion is known.
struct RobotOutcome {
  double priority = 1.0;         // r_i
  double t_arrival = 0.0;        // t_A [s]
  double progress_m = 0.0;       // x_i(t_A + T_h) - x_i(t_A) [m]
  std::optional<double> t_exit;  // t_X [s]
};

StreamMetrics EvaluateStream(const std::vector<RobotOutcome>& robots, double warmup_s,
                             double window_end_s);

// The outcomes from the controller's records (their executed plans).
StreamMetrics EvaluateStream(const std::map<int, RobotRecord>& robots, double warmup_s,
                             double window_end_s, double horizon_s);

}  // namespace intman
