#include "intman/safety_monitor.hpp"

#include <map>
#include <string>

#include "intman/rear_end.hpp"

namespace intman {

void SafetyMonitor::Note(int& counter, const std::string& what) {
  if (counts_.total() == 0) counts_.first_violation = what;
  ++counter;
}

void SafetyMonitor::Check(double t, const std::vector<MonitoredRobot>& robots) {
  std::map<int, std::vector<const MonitoredRobot*>> by_lane;
  for (const auto& r : robots) {
    by_lane[r.params.lane].push_back(&r);
    const auto& p = r.params;
    if (r.state.v < -tol_ || r.state.v > p.vmax_mps + tol_ || r.u < p.umin_mps2 - tol_ ||
        r.u > p.umax_mps2 + tol_)
      Note(counts_.bounds,
           "t=" + std::to_string(t) + " robot " + std::to_string(p.id) + " out of bounds");
  }
  for (const auto& [lane, list] : by_lane) {
    for (size_t i = 1; i < list.size(); ++i) {
      const auto& lead = *list[i - 1];
      const auto& follow = *list[i];
      // L_j plus the lane's footprint clearance: the (6) the controller keeps.
      const double length =
          lead.params.length_m + geometry_.lane(lead.params.lane).rear_end_clearance_m - 2 * b_;
      const double gap = lead.state.x - follow.state.x - length;
      if (gap < -tol_) {
        Note(counts_.overlap, "t=" + std::to_string(t) + " robots " +
                                  std::to_string(lead.params.id) + "/" +
                                  std::to_string(follow.params.id) + " overlap");
      } else if (RearEndSlack(follow.state, lead.state, length, follow.params.umin_mps2) < -tol_) {
        Note(counts_.rear_end, "t=" + std::to_string(t) + " robots " +
                                   std::to_string(lead.params.id) + "/" +
                                   std::to_string(follow.params.id) + " violate (6)");
      }
    }
  }
  // (4): at most one lane of each conflicting pair occupied inside the intersection.
  std::vector<const MonitoredRobot*> inside;
  for (const auto& r : robots) {
    const double w = geometry_.lane(r.params.lane).intersection_length_m;
    if (r.state.x > b_ + tol_ && r.state.x < w + r.params.length_m - b_ - tol_)
      inside.push_back(&r);
  }
  for (size_t a = 0; a < inside.size(); ++a)
    for (size_t b = a + 1; b < inside.size(); ++b)
      if (geometry_.Conflict(inside[a]->params.lane, inside[b]->params.lane))
        Note(counts_.intersection, "t=" + std::to_string(t) + " robots " +
                                       std::to_string(inside[a]->params.id) + "/" +
                                       std::to_string(inside[b]->params.id) + " inside together");
}

}  // namespace intman
