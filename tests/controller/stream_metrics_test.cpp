// The evaluation of a stream (docs/design.md §11.1): which robots count, and J, weighted
// TTC and throughput on records whose values can be worked out by hand.
#include "intman/stream_metrics.hpp"

#include <gtest/gtest.h>

#include "fixtures.hpp"

namespace intman {
namespace {

// A robot that arrives at t_arrival at x = -7 m and drives at constant speed v.
RobotRecord Cruising(int id, double priority, double t_arrival, double v,
                     std::optional<double> t_exit) {
  RobotRecord r;
  r.params = testing::PaperRobot(id, 1, priority);
  r.t_arrival = t_arrival;
  r.arrival_state = {-7.0, v};
  r.plan = Trajectory::FromControls({t_arrival, t_arrival + 100.0}, r.arrival_state, {0.0});
  r.t_exit = t_exit;
  return r;
}

TEST(StreamMetrics, CountsTheRobotsOfTheWindowAndWeighsThemByPriority) {
  std::map<int, RobotRecord> robots;
  robots[1] = Cruising(1, 1.0, 5.0, 1.0, 15.0);   // before the warm-up: not counted
  robots[2] = Cruising(2, 1.0, 20.0, 1.0, 30.0);  // counted, exits after 10 s
  robots[3] = Cruising(3, 3.0, 25.0, 0.5, 50.0);  // counted, priority 3, 25 s
  robots[4] = Cruising(4, 2.0, 40.0, 1.0, {});    // counted, never exits
  robots[5] = Cruising(5, 1.0, 60.0, 1.0, 70.0);  // after the window: not counted
  const StreamMetrics m = EvaluateStream(robots, /*warmup_s=*/10.0, /*window_end_s=*/60.0,
                                         /*horizon_s=*/8.0);
  EXPECT_EQ(m.counted_robots, 3);
  EXPECT_EQ(m.counted_exited, 2);
  // J = Σ r_i (x_i(t_A + T_h) - x_i(t_A)) = 1 * 8 + 3 * 4 + 2 * 8.
  EXPECT_NEAR(m.objective, 36.0, 1e-12);
  // TTC over the counted robots that exited: (1 * 10 + 3 * 25) / (1 + 3).
  EXPECT_NEAR(m.ttc_weighted, 85.0 / 4.0, 1e-12);
  // Exits in [10, 60): robots 1 (15), 2 (30) and 3 (50), over 50 s.
  EXPECT_NEAR(m.throughput, 3.0 / 50.0, 1e-12);
}

TEST(StreamMetrics, AnEmptyWindowGivesZeros) {
  const StreamMetrics m = EvaluateStream({}, 10.0, 10.0, 60.0);
  EXPECT_EQ(m.counted_robots, 0);
  EXPECT_EQ(m.objective, 0.0);
  EXPECT_EQ(m.ttc_weighted, 0.0);
  EXPECT_EQ(m.throughput, 0.0);
}

}  // namespace
}  // namespace intman
