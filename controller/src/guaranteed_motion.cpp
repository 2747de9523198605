#include "intman/guaranteed_motion.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace intman {

Trajectory GuaranteedMotion(const Trajectory& plan, double t_replan, double umin_mps2) {
  if (!(umin_mps2 < 0.0 && std::isfinite(umin_mps2)))
    throw std::invalid_argument("guaranteed motion: the braking bound must be < 0");
  if (std::isinf(t_replan) && t_replan > 0) return plan;  // never replaced
  const double t = std::max(t_replan, plan.start_time());
  const RobotState at = plan.At(t);
  const double t_stop = t + at.v / -umin_mps2;
  // At rest (or so nearly that the stop is not a later instant) it stands; a
  // speed a rounding below 0 keeps its extension, lower still.
  if (!(t_stop > t)) return plan.TruncatedAt(t);
  const Trajectory stop = Trajectory::FromControls({t, t_stop}, at, {umin_mps2});
  return Trajectory::Concatenate(plan, stop);
}

}  // namespace intman
