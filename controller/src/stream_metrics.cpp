#include "intman/stream_metrics.hpp"

namespace intman {

StreamMetrics EvaluateStream(const std::vector<RobotOutcome>& robots, double warmup_s,
                             double window_end_s) {
  StreamMetrics m;
  double weight = 0.0, weighted_ttc = 0.0;
  int exits_in_window = 0;
  for (const RobotOutcome& r : robots) {
    if (r.t_exit && *r.t_exit >= warmup_s && *r.t_exit < window_end_s) ++exits_in_window;
    if (r.t_arrival < warmup_s || r.t_arrival >= window_end_s) continue;
    ++m.counted_robots;
    m.objective += r.priority * r.progress_m;
    if (r.t_exit) {
      ++m.counted_exited;
      weight += r.priority;
      weighted_ttc += r.priority * (*r.t_exit - r.t_arrival);
    }
  }
  m.ttc_weighted = weight > 0 ? weighted_ttc / weight : 0.0;
  m.throughput = window_end_s > warmup_s ? exits_in_window / (window_end_s - warmup_s) : 0.0;
  return m;
}

StreamMetrics EvaluateStream(const std::map<int, RobotRecord>& robots, double warmup_s,
                             double window_end_s, double horizon_s) {
  std::vector<RobotOutcome> outcomes;
  outcomes.reserve(robots.size());
  for (const auto& [id, r] : robots)
    outcomes.push_back({r.params.priority, r.t_arrival,
                        r.StateAt(r.t_arrival + horizon_s).x - r.arrival_state.x, r.t_exit});
  return EvaluateStream(outcomes, warmup_s, window_end_s);
}

}  // namespace intman
