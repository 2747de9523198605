#pragma once
// A double-integrator trajectory with piecewise-constant acceleration (docs/design.md §4.1):
//   x_{k+1} = x_k + h_k v_k + h_k^2 u_k / 2,   v_{k+1} = v_k + h_k u_k.
// A value built from its controls by exact forward simulation, so its nodes
// always satisfy the dynamics; it changes only as a whole (AssignFromControls
// rebuilds it in the storage it has, so that a solve into a reused result
// allocates nothing, docs/design.md §6.2). Past its last node it is extended
// at constant speed (u = 0), as docs/design.md §4.6 prescribes for leaders.
#include <optional>
#include <span>
#include <vector>

#include "intman/robot.hpp"

namespace intman {

class Trajectory {
 public:
  Trajectory() = default;
  // node_times: t_0 < t_1 < ... < t_N; controls: u_0 .. u_{N-1}.
  // Throws std::invalid_argument if sizes mismatch or times do not increase.
  static Trajectory FromControls(std::vector<double> node_times, RobotState start,
                                 std::vector<double> controls);
  // The same trajectory as FromControls gives, built in this one's storage: it
  // allocates only where the arrays it has are too short.
  void AssignFromControls(std::span<const double> node_times, RobotState start,
                          std::span<const double> controls);
  // The empty trajectory, its storage kept.
  void Clear();
  // A trajectory with no nodes after t0 (pure constant-speed extension).
  static Trajectory ConstantSpeed(double t0, RobotState start);

  bool empty() const { return t_.empty(); }
  double start_time() const { return t_.front(); }
  double end_time() const { return t_.back(); }
  int num_steps() const { return static_cast<int>(u_.size()); }
  const std::vector<double>& node_times() const { return t_; }
  const std::vector<double>& x() const { return x_; }
  const std::vector<double>& v() const { return v_; }
  const std::vector<double>& u() const { return u_; }

  // State at time t >= start_time() (constant-speed extension past the end).
  RobotState At(double t) const;
  // States at non-decreasing times, each >= start_time(): At() for each, in one
  // walk over the steps instead of a search per time.
  std::vector<RobotState> SampleAt(const std::vector<double>& sorted_times) const;
  // The same into `states`, reusing its storage.
  void SampleAt(const std::vector<double>& sorted_times, std::vector<RobotState>& states) const;
  // Acceleration applied at t (right-continuous; 0 past the end).
  double AccelAt(double t) const;
  // First time t >= start_time() with x(t) > position (strictly), if any (the
  // extension is included when its speed is positive). Exact within a step.
  std::optional<double> FirstTimeBeyond(double position) const;
  // First time with x(t) >= position.
  std::optional<double> FirstTimeAtOrBeyond(double position) const;

  // The trajectory restricted to [start_time(), t_cut] with a node at t_cut.
  Trajectory TruncatedAt(double t_cut) const;
  // The same motion dx_m farther along the lane: every position plus dx_m
  // (a point of a link in the next junction's coordinate, docs/design.md §18.2).
  Trajectory ShiftedBy(double dx_m) const;
  // This trajectory up to t_join followed by `next` (which must start at t_join).
  static Trajectory Concatenate(const Trajectory& first, const Trajectory& next);

 private:
  int StepIndex(double t) const;  // k with t_k <= t < t_{k+1}; N if t >= t_N
  // x and v from t_ and u_ and the start, by the dynamics above.
  void Simulate(RobotState start);
  std::vector<double> t_, x_, v_, u_;
};

// Plan nodes from t_start to t_end on the global grid of plan step h: t_start,
// then every multiple of h strictly after it, ending exactly at t_end (which must
// lie on the grid). The first step may be shorter than h when t_start is off-grid.
std::vector<double> PlanNodeTimes(double t_start, double t_end, double h);

}  // namespace intman
