// Remark 6's features, N_r and the padded joint state (robot_features.hpp).
#include "intman/robot_features.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace intman {

const std::array<std::string, kFeatureCount>& FeatureNames(FeatureLayout layout) {
  static const std::array<std::string, kFeatureCount> remark6{"distance_covered_m",
                                                              "speed_mps",
                                                              "priority",
                                                              "lane",
                                                              "vmax_mps",
                                                              "umax_mps2",
                                                              "time_since_arrival_s",
                                                              "min_wait_s",
                                                              "followers",
                                                              "follower_spacing_m"};
  static const std::array<std::string, kFeatureCount> junction{
      "approach_fraction",        "speed_fraction",  "priority",
      "conflict_fraction",        "time_to_clear_s", "speed_up_time_s",
      "time_since_arrival_s",     "min_wait_s",      "follower_fraction",
      "follower_spacing_fraction"};
  return layout == FeatureLayout::kJunction ? junction : remark6;
}

const std::string& FeatureLayoutId(FeatureLayout layout) {
  static const std::string remark6 = "remark6-v1", junction = "junction-v1";
  return layout == FeatureLayout::kJunction ? junction : remark6;
}

FeatureLayout FeatureLayoutOf(const std::string& id) {
  for (FeatureLayout l : {FeatureLayout::kRemark6, FeatureLayout::kJunction})
    if (id == FeatureLayoutId(l)) return l;
  throw std::invalid_argument("feature layout \"" + id + "\" is none of \"" +
                              FeatureLayoutId(FeatureLayout::kRemark6) + "\", \"" +
                              FeatureLayoutId(FeatureLayout::kJunction) + "\"");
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

FeatureScales FeatureScales::ForAnyJunction(double max_priority, double coordination_period_s,
                                            double horizon_s) {
  if (!(max_priority > 0) || !(coordination_period_s > 0) || !(horizon_s > 0))
    throw std::invalid_argument("feature scales: every bound must be > 0");
  FeatureScales s;
  s.layout = FeatureLayout::kJunction;
  const double t_c = coordination_period_s;
  s.divisor = {1, 1, max_priority, 1, t_c, t_c, horizon_s, horizon_s, 1, 1};
  return s;
}

FeatureVector FeatureScales::Apply(const FeatureVector& raw) const {
  FeatureVector f;
  for (int i = 0; i < kFeatureCount; ++i) f[i] = raw[i] / divisor[i];
  return f;
}

namespace {

// What both layouts are made of, for robot i of V_p(k).
struct RobotTraffic {
  double latest_exit_s = 0;  // τ̄_i, at least kT_c
  int followers = 0;
  double spacing_m = 0;  // mean front-to-front gap to its followers (0 without)
};

RobotTraffic TrafficOf(const CoordinationSnapshot& s, size_t i) {
  const Geometry& g = *s.geometry;
  const PendingRobot& r = s.pending[i];
  const int lane = r.params.lane;
  RobotTraffic t;
  t.latest_exit_s = s.t;
  for (const ScheduledRobot& o : s.scheduled)
    if (o.t_exit && (o.params.lane == lane || g.Conflict(o.params.lane, lane)))
      t.latest_exit_s = std::max(t.latest_exit_s, *o.t_exit);
  // pending is in lane order, front first: the followers come after it.
  double last_x = r.state.x;
  for (size_t j = i + 1; j < s.pending.size(); ++j)
    if (s.pending[j].params.lane == lane) {
      ++t.followers;
      last_x = s.pending[j].state.x;
    }
  t.spacing_m = t.followers > 0 ? (r.state.x - last_x) / t.followers : 0.0;
  return t;
}

FeatureVector Remark6Features(const CoordinationSnapshot& s, size_t i) {
  const PendingRobot& r = s.pending[i];
  const int lane = r.params.lane;
  const RobotTraffic t = TrafficOf(s, i);
  return {r.state.x + s.geometry->lane(lane).approach_length_m,
          r.state.v,
          r.params.priority,
          static_cast<double>(lane),
          r.params.vmax_mps,
          r.params.umax_mps2,
          s.t - r.t_arrival,
          t.latest_exit_s - s.t,
          static_cast<double>(t.followers),
          t.spacing_m};
}

FeatureVector JunctionFeatures(const CoordinationSnapshot& s, size_t i) {
  const Geometry& g = *s.geometry;
  const PendingRobot& r = s.pending[i];
  const LaneGeometry& q = g.lane(r.params.lane);
  const double d = q.approach_length_m;
  const double others = static_cast<double>(g.lanes().size()) - 1;
  const RobotTraffic t = TrafficOf(s, i);
  return {(r.state.x + d) / d,
          r.state.v / r.params.vmax_mps,
          r.params.priority,
          others > 0 ? static_cast<double>(q.conflicts.size()) / others : 0.0,
          (q.intersection_length_m + r.params.length_m - r.state.x) / r.params.vmax_mps,
          r.params.vmax_mps / r.params.umax_mps2,
          s.t - r.t_arrival,
          t.latest_exit_s - s.t,
          t.followers / static_cast<double>(MaxPendingOnLane(q, r.params.length_m)),
          t.spacing_m / d};
}

}  // namespace

std::vector<FeatureVector> RobotFeatures(const CoordinationSnapshot& s, FeatureLayout layout) {
  std::vector<FeatureVector> out;
  out.reserve(s.pending.size());
  for (size_t i = 0; i < s.pending.size(); ++i)
    out.push_back(layout == FeatureLayout::kJunction ? JunctionFeatures(s, i)
                                                     : Remark6Features(s, i));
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
