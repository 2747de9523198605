#include "intman/trajectory.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace intman {
namespace {

// Smallest s in [0, h] with x0 + v s + u s^2/2 >= target (x0 < target), if any.
std::optional<double> FirstReach(double x0, double v, double u, double h, double target) {
  const double gap = target - x0;
  if (gap <= 0) return 0.0;
  double s;
  if (std::abs(u) < 1e-14) {
    if (v <= 0) return std::nullopt;
    s = gap / v;
  } else {
    const double disc = v * v + 2 * u * gap;
    if (disc < 0) return std::nullopt;
    // Stable root of u/2 s^2 + v s - gap = 0 (the smallest non-negative one).
    s = 2 * gap / (v + std::sqrt(disc));
    if (!(s >= 0)) return std::nullopt;
  }
  if (s > h) return std::nullopt;
  return s;
}

// FromControls' checks of its arguments.
void CheckControls(std::span<const double> node_times, std::span<const double> controls) {
  if (node_times.empty()) throw std::invalid_argument("trajectory: no nodes");
  if (controls.size() + 1 != node_times.size())
    throw std::invalid_argument("trajectory: need one control per step");
  for (size_t k = 0; k + 1 < node_times.size(); ++k)
    if (!(node_times[k + 1] > node_times[k]))
      throw std::invalid_argument("trajectory: node times must increase");
}

}  // namespace

Trajectory Trajectory::FromControls(std::vector<double> node_times, RobotState start,
                                    std::vector<double> controls) {
  CheckControls(node_times, controls);
  Trajectory tr;
  tr.t_ = std::move(node_times);
  tr.u_ = std::move(controls);
  tr.Simulate(start);
  return tr;
}

void Trajectory::AssignFromControls(std::span<const double> node_times, RobotState start,
                                    std::span<const double> controls) {
  CheckControls(node_times, controls);
  t_.assign(node_times.begin(), node_times.end());
  u_.assign(controls.begin(), controls.end());
  Simulate(start);
}

void Trajectory::Clear() {
  t_.clear();
  x_.clear();
  v_.clear();
  u_.clear();
}

void Trajectory::Simulate(RobotState start) {
  const size_t n = t_.size();
  x_.resize(n);
  v_.resize(n);
  x_[0] = start.x;
  v_[0] = start.v;
  for (size_t k = 0; k + 1 < n; ++k) {
    const double h = t_[k + 1] - t_[k];
    x_[k + 1] = x_[k] + h * v_[k] + 0.5 * h * h * u_[k];
    v_[k + 1] = v_[k] + h * u_[k];
  }
}

Trajectory Trajectory::ConstantSpeed(double t0, RobotState start) {
  return FromControls({t0}, start, {});
}

int Trajectory::StepIndex(double t) const {
  // upper_bound gives the first node > t; the step is the one before it.
  const auto it = std::upper_bound(t_.begin(), t_.end(), t);
  const int idx = static_cast<int>(it - t_.begin()) - 1;
  return std::clamp(idx, 0, static_cast<int>(t_.size()) - 1);
}

RobotState Trajectory::At(double t) const {
  const int k = StepIndex(t);
  const double s = t - t_[static_cast<size_t>(k)];
  const double x = x_[static_cast<size_t>(k)], v = v_[static_cast<size_t>(k)];
  if (k >= num_steps()) return {x + v * s, v};
  const double u = u_[static_cast<size_t>(k)];
  return {x + v * s + 0.5 * u * s * s, v + u * s};
}

std::vector<RobotState> Trajectory::SampleAt(const std::vector<double>& sorted_times) const {
  std::vector<RobotState> out;
  SampleAt(sorted_times, out);
  return out;
}

void Trajectory::SampleAt(const std::vector<double>& sorted_times,
                          std::vector<RobotState>& out) const {
  out.clear();
  out.reserve(sorted_times.size());
  const size_t n = t_.size();
  size_t k = 0;  // the step of the previous time; At() picks the same
  for (double t : sorted_times) {
    while (k + 1 < n && t_[k + 1] <= t) ++k;
    const double s = t - t_[k];
    const double x = x_[k], v = v_[k];
    if (k + 1 >= n) {
      out.push_back({x + v * s, v});
    } else {
      const double u = u_[k];
      out.push_back({x + v * s + 0.5 * u * s * s, v + u * s});
    }
  }
}

double Trajectory::AccelAt(double t) const {
  const int k = StepIndex(t);
  return k >= num_steps() ? 0.0 : u_[static_cast<size_t>(k)];
}

std::optional<double> Trajectory::FirstTimeAtOrBeyond(double position) const {
  if (x_.front() >= position) return t_.front();
  for (int k = 0; k < num_steps(); ++k) {
    const size_t i = static_cast<size_t>(k);
    if (auto s = FirstReach(x_[i], v_[i], u_[i], t_[i + 1] - t_[i], position)) return t_[i] + *s;
  }
  const double xn = x_.back(), vn = v_.back();
  if (vn > 0) return t_.back() + (position - xn) / vn;
  return std::nullopt;
}

std::optional<double> Trajectory::FirstTimeBeyond(double position) const {
  // x is non-decreasing for v >= 0, so "first time strictly beyond" equals the
  // first time at the position unless the robot rests there; skip the resting.
  auto t = FirstTimeAtOrBeyond(position);
  if (!t) return t;
  const double eps = 1e-12;
  if (At(*t).v > eps || At(*t).x > position) return t;
  // Resting at the position: find the first node after *t with positive speed.
  for (size_t k = 0; k < t_.size(); ++k) {
    if (t_[k] < *t) continue;
    if (k < u_.size() && u_[k] > 0) return t_[k];
    if (k == u_.size() && v_[k] > 0) return t_[k];
  }
  return std::nullopt;
}

Trajectory Trajectory::TruncatedAt(double t_cut) const {
  std::vector<double> times, controls;
  for (size_t k = 0; k < t_.size() && t_[k] < t_cut - 1e-12; ++k) {
    times.push_back(t_[k]);
    controls.push_back(AccelAt(t_[k]));
  }
  if (times.empty()) return ConstantSpeed(t_cut, At(t_cut));
  times.push_back(t_cut);
  return FromControls(std::move(times), {x_.front(), v_.front()}, std::move(controls));
}

Trajectory Trajectory::ShiftedBy(double dx_m) const {
  Trajectory out = *this;
  for (double& x : out.x_) x += dx_m;
  return out;
}

Trajectory Trajectory::Concatenate(const Trajectory& first, const Trajectory& next) {
  if (first.empty()) return next;
  const double t_join = next.start_time();
  Trajectory head = first.TruncatedAt(t_join);
  std::vector<double> times = head.t_;
  std::vector<double> controls = head.u_;
  times.insert(times.end(), next.t_.begin() + 1, next.t_.end());
  controls.insert(controls.end(), next.u_.begin(), next.u_.end());
  Trajectory out =
      FromControls(std::move(times), {head.x_.front(), head.v_.front()}, std::move(controls));
  // Keep the second part's nodes bit-identical to the plan that was computed.
  const size_t offset = head.t_.size() - 1;
  for (size_t k = 0; k < next.x_.size(); ++k) {
    out.x_[offset + k] = next.x_[k];
    out.v_[offset + k] = next.v_[k];
  }
  return out;
}

std::vector<double> PlanNodeTimes(double t_start, double t_end, double h) {
  if (!(h > 0)) throw std::invalid_argument("plan step must be positive");
  if (!(t_end > t_start)) throw std::invalid_argument("plan horizon must be positive");
  std::vector<double> nodes{t_start};
  // First grid index strictly after t_start (with a 1e-9 s tolerance).
  long long k = static_cast<long long>(std::floor(t_start / h + 1e-9)) + 1;
  const long long k_end = std::llround(t_end / h);
  if (std::abs(static_cast<double>(k_end) * h - t_end) > 1e-9)
    throw std::invalid_argument("plan horizon end must lie on the plan grid");
  for (; k <= k_end; ++k) nodes.push_back(static_cast<double>(k) * h);
  return nodes;
}

}  // namespace intman
