#include "intman/precedence_policy.hpp"

#include <algorithm>

namespace intman {
namespace {

double Distance(const PendingRobot& r) { return std::max(0.0, -r.state.x); }
double Speed(const PendingRobot& r) { return std::max(r.state.v, 1e-6); }

}  // namespace

double TimeToReactIndex(const PendingRobot& r) { return -Distance(r) / Speed(r); }
double ProductDistanceTimeIndex(const PendingRobot& r) {
  const double d = Distance(r);
  return -d * (d / Speed(r));
}
double CombinedDistanceTimeIndex(const PendingRobot& r) {
  const double d = Distance(r);
  return -(0.5 * d + 0.5 * d / Speed(r));
}

}  // namespace intman
