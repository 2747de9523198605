#include "fixtures.hpp"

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

}  // namespace intman::testing
