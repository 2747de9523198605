#pragma once
// The features of a robot of V_p(k) at kT_c (paper Remark 6, docs/design.md §8.1), the
// joint state of the MDP of §IV.A (V_p padded with pseudo robots to N_r), and
// N_r itself from the geometry. A learned policy (learned_policy.hpp) maps a
// robot's scaled features to its precedence index; the training program
// (training/) builds its replay buffers from the same functions.
#include <array>
#include <string>
#include <vector>

#include "intman/geometry.hpp"
#include "intman/precedence_policy.hpp"

namespace intman {

inline constexpr int kFeatureCount = 10;
using FeatureVector = std::array<double, kFeatureCount>;

// Two layouts of ten features each (docs/design.md §8.1): kRemark6, the
// paper's, in metres and seconds scaled by constants of one junction (its
// longest approach, its number of lanes); kJunction, the same quantities made
// dimensionless by the robot's own lane and limits, with the lane's id
// replaced by its conflict structure, so that one policy reads any junction.
// A policy file or replay buffer names its layout.
enum class FeatureLayout { kRemark6, kJunction };

// kRemark6, in order:
//   0 distance_covered_m  x_i(kT_c) + d(q_i): distance since RoI entry
//   1 speed_mps           v_i(kT_c)
//   2 priority            r_i
//   3 lane                q_i (its id)
//   4 vmax_mps            v̄_i
//   5 umax_mps2           ū_i
//   6 time_since_arrival_s  kT_c - t_i^A
//   7 min_wait_s          τ̄_i - kT_c, τ̄_i the latest planned exit of a
//                         robot of V_s(k) on its lane or a conflicting one
//                         (0 when none is later than kT_c)
//   8 followers           robots of V_p(k) behind it on its lane
//   9 follower_spacing_m  mean gap between it and its followers, front to
//                         front (0 without followers)
// kJunction, in order (robot i on lane q, d the approach and w the crossing
// length of q, n the junction's lanes):
//   0 approach_fraction   (x_i + d) / d: the part of its approach covered
//   1 speed_fraction      v_i / v̄_i
//   2 priority            r_i
//   3 conflict_fraction   lanes conflicting with q / (n - 1)
//   4 time_to_clear_s     (w + L_i - x_i) / v̄_i: the least time to leave
//                         the zone, at its speed bound
//   5 speed_up_time_s     v̄_i / ū_i
//   6 time_since_arrival_s, 7 min_wait_s   as kRemark6's
//   8 follower_fraction   followers / (floor(d / L_i) + 1), the most q holds
//   9 follower_spacing_fraction   kRemark6's spacing / d
const std::array<std::string, kFeatureCount>& FeatureNames(
    FeatureLayout layout = FeatureLayout::kRemark6);
// "remark6-v1" or "junction-v1"; bumped when a layout changes.
const std::string& FeatureLayoutId(FeatureLayout layout = FeatureLayout::kRemark6);
// The layout of an id; throws std::invalid_argument naming the ids known.
FeatureLayout FeatureLayoutOf(const std::string& id);

// Divisors that bring each feature to about [0, 1] (docs/design.md §8.1); stored with a
// policy and in a replay buffer's header, so a policy is evaluated with the
// scales it was trained with.
struct FeatureScales {
  FeatureLayout layout = FeatureLayout::kRemark6;  // of the features they scale
  FeatureVector divisor{};
  // From the geometry and the robots' bounds: longest approach, fastest
  // robot, largest priority and acceleration, the horizon for times, N_r per
  // lane for followers. Throws std::invalid_argument for a non-positive bound.
  static FeatureScales For(const Geometry& geometry, double vmax_mps, double umax_mps2,
                           double max_priority, double horizon_s, double min_length_m);
  // kJunction's: 1 for the fractions, the largest priority, T_c for the
  // robot's own times, the horizon for the waits; nothing of the junction, so
  // that junctions of a family share them. Throws as For does.
  static FeatureScales ForAnyJunction(double max_priority, double coordination_period_s,
                                      double horizon_s);
  FeatureVector Apply(const FeatureVector& raw) const;
  bool operator==(const FeatureScales& o) const {
    return layout == o.layout && divisor == o.divisor;
  }
};

// Raw features (SI units or fractions) of every robot of snapshot.pending, in
// its order.
std::vector<FeatureVector> RobotFeatures(const CoordinationSnapshot& snapshot,
                                         FeatureLayout layout = FeatureLayout::kRemark6);

// The features of a pseudo robot (§IV): one that has not entered the RoI
// (distance covered -1 scaled, everything else 0). Each index depends on its
// own robot's features only, so pseudo robots never change the order of the
// real ones; in the joint action they hold 0.
const FeatureVector& PseudoRobotFeatures();

// N_r (§IV): the most robots V_p(k) can hold. A provisional robot is still on
// its approach, and (6) keeps fronts at least L apart at standstill, so a
// lane holds at most floor(d(q) / L) + 1 of them.
int MaxPendingRobots(const Geometry& geometry, double min_length_m);
int MaxPendingOnLane(const LaneGeometry& lane, double min_length_m);

// The joint state s of §IV.A: the scaled features of the robots of V_p,
// padded with pseudo robots to N_r rows (row-major, N_r x kFeatureCount).
// Throws std::length_error when V_p holds more than N_r robots.
std::vector<double> JointState(const std::vector<FeatureVector>& raw, const FeatureScales& scales,
                               int n_r);

}  // namespace intman
