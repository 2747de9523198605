// GuaranteedMotion (docs/design.md §18.2): on random plans, instants and
// futures, every future a robot can follow from the instant on (accelerations
// within (3), speeds within [0, vmax], on any grid) lies at or above it in
// position and speed, braking at u_min from the instant attains it, and a
// follower that keeps (6) against it keeps (6) against every such future.
#include "intman/guaranteed_motion.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>
#include <vector>

#include "intman/rear_end.hpp"

namespace intman {
namespace {

constexpr double kUmin = -2.0, kUmax = 2.0, kVmax = 1.5;

// A plan of random admissible controls on a grid of step h from (t0, start).
Trajectory RandomPlan(std::mt19937& rng, double t0, RobotState start, double h, int steps) {
  std::uniform_real_distribution<double> u(kUmin, kUmax);
  std::bernoulli_distribution extreme(0.3);
  std::vector<double> times{t0}, controls;
  double v = start.v;
  for (int k = 0; k < steps; ++k) {
    const double lo = std::max(kUmin, -v / h), hi = std::min(kUmax, (kVmax - v) / h);
    const double a = extreme(rng) ? (extreme(rng) ? lo : hi) : std::clamp(u(rng), lo, hi);
    controls.push_back(a);
    v = std::clamp(v + h * a, 0.0, kVmax);
    times.push_back(t0 + h * (k + 1));
  }
  return Trajectory::FromControls(times, start, controls);
}

TEST(GuaranteedMotion, EveryAdmissibleFutureLiesAboveItAndMaximalBrakingAttainsIt) {
  std::mt19937 rng(20261224);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  int futures = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const double h = unit(rng) < 0.5 ? 1.0 : 0.1 + 0.4 * unit(rng);
    const Trajectory plan = RandomPlan(rng, 3.0, {-7.0 + unit(rng), kVmax * unit(rng)}, h, 30);
    const double t_r = 3.0 + 25.0 * unit(rng);
    const Trajectory floor = GuaranteedMotion(plan, t_r, kUmin);
    // The plan itself until t_r.
    for (double t = 3.0; t <= t_r; t += 0.05) {
      EXPECT_NEAR(floor.At(t).x, plan.At(t).x, 1e-9);
      EXPECT_NEAR(floor.At(t).v, plan.At(t).v, 1e-9);
    }
    const RobotState at = plan.At(t_r);
    // Maximal braking from t_r on a fine grid is the floor (to the grid's rounding).
    const Trajectory brake =
        at.v > 1e-9
            ? Trajectory::FromControls({t_r, t_r + at.v / 2.0, t_r + 60.0}, at, {kUmin, 0.0})
            : Trajectory::ConstantSpeed(t_r, {at.x, 0.0});
    for (double t = t_r; t < t_r + 30.0; t += 0.01) {
      EXPECT_NEAR(brake.At(t).x, floor.At(t).x, 1e-9) << t;
      EXPECT_NEAR(brake.At(t).v, floor.At(t).v, 1e-9) << t;
    }
    for (int f = 0; f < 10; ++f, ++futures) {
      const double hf = 0.05 + unit(rng);
      const Trajectory future = RandomPlan(rng, t_r, at, hf, 60);
      for (double t = t_r; t < t_r + 40.0; t += 0.037) {
        const RobotState mine = future.At(t), least = floor.At(t);
        ASSERT_GE(mine.x, least.x - 1e-9) << "trial " << trial << " t " << t;
        ASSERT_GE(mine.v, least.v - 1e-9) << "trial " << trial << " t " << t;
        // A follower at (6) with the floor is at (6) with the future.
        const RobotState follower{least.x - 0.8 - 1.5 * unit(rng), kVmax * unit(rng)};
        if (RearEndSlack(follower, least, 0.75, kUmin) >= 0)
          ASSERT_GE(RearEndSlack(follower, mine, 0.75, kUmin), -1e-9) << "trial " << trial;
      }
    }
  }
  EXPECT_EQ(futures, 3000);
}

TEST(GuaranteedMotion, AnInstantBeforeThePlanOrPastItOrAtRestIsHandled) {
  const Trajectory plan = Trajectory::FromControls({0.0, 1.0, 2.0}, {-5.0, 1.0}, {0.5, -1.0});
  // Before its start: braking from the start.
  EXPECT_NEAR(GuaranteedMotion(plan, -3.0, kUmin).At(10.0).x, -5.0 + 1.0 / 4.0, 1e-12);
  // Past its end: the constant-speed extension until then, then braking.
  const RobotState end = plan.At(2.0);  // v = 0.5
  const Trajectory late = GuaranteedMotion(plan, 4.0, kUmin);
  EXPECT_NEAR(late.At(4.0).x, end.x + 2.0 * end.v, 1e-12);
  EXPECT_NEAR(late.At(100.0).x, end.x + 2.0 * end.v + end.v * end.v / 4.0, 1e-12);
  EXPECT_NEAR(late.At(100.0).v, 0.0, 1e-12);
  // Never replaced: the plan itself; a braking bound that is none is refused.
  const Trajectory never = GuaranteedMotion(plan, INFINITY, kUmin);
  EXPECT_EQ(never.node_times(), plan.node_times());
  EXPECT_EQ(never.x(), plan.x());
  EXPECT_THROW(GuaranteedMotion(plan, 1.0, 0.0), std::invalid_argument);
  EXPECT_THROW(GuaranteedMotion(plan, 1.0, NAN), std::invalid_argument);
  // At rest it stands.
  const Trajectory rest = Trajectory::FromControls({0.0, 1.0}, {-2.0, 1.0}, {-1.0});
  EXPECT_NEAR(GuaranteedMotion(rest, 1.0, kUmin).At(50.0).x, -1.5, 1e-12);
}

}  // namespace
}  // namespace intman
