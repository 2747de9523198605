#pragma once
// Stopping distances, continuous and on the plan grid.
//
// The paper's (9) and the second inequality of (6) use the continuous stopping
// distance v^2 / (2|umin|) of the maximum braking maneuver (MBM). A plan with
// piecewise-constant acceleration on a grid of step h cannot stop mid-step, so
// its shortest stop is longer: braking at umin on full steps and, in the step
// where the speed would cross zero, at -v/h, covers
//   D_h(v) = (v^2 - r^2) / (2|umin|) + r h / 2,   r = v mod (|umin| h),
// the piecewise-linear interpolant of v^2/(2|umin|) at multiples of |umin| h
// (exactly v h / 2 while v <= |umin| h). It exceeds v^2/(2|umin|) by at most
// |umin| h^2 / 8. Imposing x + D_h(v) <= limit at the plan nodes keeps every
// later provisional problem feasible (grid braking leaves x + D_h(v) unchanged),
// which the continuous form does not at h = 1 s. See docs/design.md §4.3.
#include <vector>

#include "intman/robot.hpp"
#include "intman/trajectory.hpp"

namespace intman {

inline double StoppingDistance(double v, double umin_mps2) { return v * v / (-2.0 * umin_mps2); }

// D_h(v) above [m].
double GridStoppingDistance(double v, double h, double umin_mps2);

// D_h on [0, vmax] as the maximum of affine pieces slope * v + offset.
struct AffinePiece {
  double slope = 0.0;   // [s]
  double offset = 0.0;  // [m]
};
std::vector<AffinePiece> GridStoppingPieces(double vmax, double h, double umin_mps2);
// The same into `pieces`, reusing its storage.
void GridStoppingPieces(double vmax, double h, double umin_mps2, std::vector<AffinePiece>& pieces);

// Grid braking on the given nodes: u_k = max(umin, -v_k / h_k), the fastest
// stop a piecewise-constant plan can make. It keeps x + D_h(v) constant, so it
// keeps (9) and (6) in their grid forms: the safe fallback of every plan.
Trajectory GridBrakingPlan(const std::vector<double>& node_times, RobotState start,
                           double umin_mps2);
// Its controls u_0..u_{N-1} into `controls`, reusing their storage.
void GridBrakingControls(const std::vector<double>& node_times, RobotState start, double umin_mps2,
                         std::vector<double>& controls);

// Distance covered by grid braking u_k = max(umin, -v_k / h_k) over the given
// step lengths followed by steps of h until rest [m] (a first step may be short).
double GridBrakingDistance(double v, const std::vector<double>& first_steps, double h,
                           double umin_mps2);

}  // namespace intman
