#include "intman/guaranteed_motion.hpp"

#include <algorithm>
#include <cmath>

namespace intman {

Trajectory GuaranteedMotion(const Trajectory& plan, double t_replan, double umin_mps2) {
  const double t = std::max(t_replan, plan.start_time());
  const RobotState at = plan.At(t);
  const double braking = std::abs(umin_mps2);
  const double t_stop = braking > 0.0 ? t + at.v / braking : t;
  // At rest (or so nearly that the stop is not a later instant): it stands.
  if (!(t_stop > t)) return plan.TruncatedAt(t);
  const Trajectory stop = Trajectory::FromControls({t, t_stop}, at, {-braking});
  return Trajectory::Concatenate(plan, stop);
}

}  // namespace intman
