// Remark 6's features, N_r and the padded joint state (robot_features.hpp).
#include "intman/robot_features.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace intman {

const std::array<std::string, kFeatureCount>& FeatureNames() {
  static const std::array<std::string, kFeatureCount> names{"distance_covered_m",
                                                            "speed_mps",
                                                            "priority",
                                                            "lane",
                                                            "vmax_mps",
                                                            "umax_mps2",
                                                            "time_since_arrival_s",
                                                            "min_wait_s",
                                                            "followers",
                                                            "follower_spacing_m"};
  return names;
}

const std::string& FeatureLayoutId() {
  static const std::string id = "remark6-v1";
  return id;
}

int MaxPendingOnLane(const LaneGeometry& lane, double min_length_m) {
  return static_cast<int>(std::floor(lane.approach_length_m / min_length_m)) + 1;
}

int MaxPendingRobots(const Geometry& geometry, double min_length_m) {
  if (!(min_length_m > 0)) throw std::invalid_argument("N_r: robot length must be > 0");
  int n = 0;
  for (const LaneGeometry& lane : geometry.lanes()) n += MaxPendingOnLane(lane, min_length_m);
  return n;
}

FeatureScales FeatureScales::For(const Geometry& geometry, double vmax_mps, double umax_mps2,
                                 double max_priority, double horizon_s, double min_length_m) {
  if (!(vmax_mps > 0) || !(umax_mps2 > 0) || !(max_priority > 0) || !(horizon_s > 0) ||
      !(min_length_m > 0) || geometry.lanes().empty())
    throw std::invalid_argument("feature scales: every bound must be > 0");
  double approach = 0;
  int lane_max = 1, per_lane = 1;
  for (const LaneGeometry& lane : geometry.lanes()) {
    approach = std::max(approach, lane.approach_length_m);
    lane_max = std::max(lane_max, lane.id);
    per_lane = std::max(per_lane, MaxPendingOnLane(lane, min_length_m));
  }
  FeatureScales s;
  s.divisor = {approach,  vmax_mps,  max_priority, static_cast<double>(lane_max), vmax_mps,
               umax_mps2, horizon_s, horizon_s,    static_cast<double>(per_lane), approach};
  return s;
}

FeatureVector FeatureScales::Apply(const FeatureVector& raw) const {
  FeatureVector f;
  for (int i = 0; i < kFeatureCount; ++i) f[i] = raw[i] / divisor[i];
  return f;
}

std::vector<FeatureVector> RobotFeatures(const CoordinationSnapshot& s) {
  const Geometry& g = *s.geometry;
  std::vector<FeatureVector> out;
  out.reserve(s.pending.size());
  for (size_t i = 0; i < s.pending.size(); ++i) {
    const PendingRobot& r = s.pending[i];
    const int lane = r.params.lane;
    double latest_exit = s.t;
    for (const ScheduledRobot& o : s.scheduled)
      if (o.t_exit && (o.params.lane == lane || g.Conflict(o.params.lane, lane)))
        latest_exit = std::max(latest_exit, *o.t_exit);
    // pending is in lane order, front first: the followers come after it.
    int followers = 0;
    double last_x = r.state.x;
    for (size_t j = i + 1; j < s.pending.size(); ++j)
      if (s.pending[j].params.lane == lane) {
        ++followers;
        last_x = s.pending[j].state.x;
      }
    const double spacing = followers > 0 ? (r.state.x - last_x) / followers : 0.0;
    out.push_back({r.state.x + g.lane(lane).approach_length_m, r.state.v, r.params.priority,
                   static_cast<double>(lane), r.params.vmax_mps, r.params.umax_mps2,
                   s.t - r.t_arrival, latest_exit - s.t, static_cast<double>(followers), spacing});
  }
  return out;
}

const FeatureVector& PseudoRobotFeatures() {
  static const FeatureVector f{-1, 0, 0, 0, 0, 0, 0, 0, 0, 0};
  return f;
}

std::vector<double> JointState(const std::vector<FeatureVector>& raw, const FeatureScales& scales,
                               int n_r) {
  if (static_cast<int>(raw.size()) > n_r)
    throw std::length_error("V_p holds " + std::to_string(raw.size()) +
                            " robots, more than N_r = " + std::to_string(n_r));
  std::vector<double> s;
  s.reserve(static_cast<size_t>(n_r) * kFeatureCount);
  for (const FeatureVector& f : raw) {
    const FeatureVector scaled = scales.Apply(f);
    s.insert(s.end(), scaled.begin(), scaled.end());
  }
  for (int i = static_cast<int>(raw.size()); i < n_r; ++i)
    s.insert(s.end(), PseudoRobotFeatures().begin(), PseudoRobotFeatures().end());
  return s;
}

}  // namespace intman
