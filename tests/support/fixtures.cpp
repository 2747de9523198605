#include "fixtures.hpp"

#include <algorithm>
#include <map>
#include <vector>

namespace intman::testing {

Geometry PaperGeometry() {
  const std::map<int, std::vector<int>> conflicts = {
      {1, {3, 6, 7, 8}}, {2, {3, 4, 5, 8}}, {3, {1, 2, 5, 8}}, {4, {2, 5, 6, 7}},
      {5, {2, 3, 4, 7}}, {6, {1, 4, 7, 8}}, {7, {1, 4, 5, 6}}, {8, {1, 2, 3, 6}}};
  std::vector<LaneGeometry> lanes;
  for (const auto& [id, c] : conflicts) {
    LaneGeometry l;
    l.id = id;
    l.approach_length_m = 7.0;
    l.intersection_length_m = id % 2 == 1 ? 2.8 : 2.475;
    l.exit_length_m = 7.0;
    l.width_m = 0.7;
    l.conflicts = c;
    lanes.push_back(l);
  }
  return Geometry(lanes);
}

RobotParams PaperRobot(int id, int lane, double priority, double vmax) {
  RobotParams p;
  p.id = id;
  p.lane = lane;
  p.priority = priority;
  p.vmax_mps = vmax;
  return p;
}

TrajectoryProblem BehindAWaitingLeader(double h, double t_end, double shift) {
  TrajectoryProblem p;
  p.kind = ProblemKind::kCoordinated;
  p.start = {-6.8 + shift, 1.2 - shift};
  p.node_times = PlanNodeTimes(12.0, t_end, h);
  std::vector<double> lt = PlanNodeTimes(11.0, t_end + 9.0, 0.1), lu;
  double v = 1.3;
  for (size_t k = 0; k + 1 < lt.size(); ++k) {
    const double t = lt[k];
    double u = t < 13.0 ? std::max(-1.0, -v / 0.1) : (t < 15.0 ? -v / 0.1 : 1.0);
    u = std::min(u, (1.5 - v) / 0.1);
    lu.push_back(u);
    v += 0.1 * u;
  }
  p.leaders = {LeaderConstraint{Trajectory::FromControls(lt, {-4.5, 1.3}, lu), 0.75}};
  p.min_wait_time = 19.37;
  p.rear_end_check_interval_s = 0.1;
  return p;
}

}  // namespace intman::testing
