// The certified upper bound on combined optimization (certified_bound.hpp):
// on random instances it lies above combined, which lies above bestseq (the
// best of every lane order, by brute force), which lies above ttr's order;
// with nothing to relax (one robot, no leader in V_p) it is that robot's
// problem (12) itself; and (4) in it bites: two robots that cannot both cross
// at full speed get less than their solo optima added up.
#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <random>

#include "crossing_orders.hpp"
#include "fixtures.hpp"
#include "intman/certified_bound.hpp"
#include "intman/intersection_controller.hpp"
#include "intman/policy_registry.hpp"

namespace intman {
namespace {

using testing::AllLaneOrders;
using testing::Coordinate;
using testing::Instance;
using testing::PaperGeometry;
using testing::PaperRobot;
using testing::RandomInstance;

ControllerConfig Config(double horizon_s) {
  ControllerConfig c;
  c.plan_step_s = 0.5;
  c.coordination_period_s = 6.0;
  c.horizon_s = horizon_s;
  c.rear_end_check_interval_s = 0.1;
  return c;
}

// At the coordination: the bound, combined's outcome, bestseq's (brute force),
// ttr's, and each robot's solo optimum of (12) against V_s.
class BoundReferee final : public CoordinationStrategy {
 public:
  std::string name() const override { return "combined"; }
  CoordinationDecision Decide(const CoordinationSnapshot& s, const SequentialOptimizer& optimizer,
                              const PlanningWorld& world) override {
    bound = CertifiedUpperBound(optimizer, world, s.t, s.horizon_s, s.pending);
    auto objective = [&](const std::vector<size_t>& order) {
      return optimizer.Evaluate(world, s.t, OrderEntries(s.pending, order)).objective;
    };
    bestseq = -1e300;
    for (const auto& order : AllLaneOrders(s.pending))
      bestseq = std::max(bestseq, objective(order));
    ttr = objective(PrecedenceOrder(s.pending, MakePolicy("ttr")->Indices(s)));
    solo_sum = 0;
    for (size_t i = 0; i < s.pending.size(); ++i)
      solo_sum +=
          optimizer.Evaluate(world, s.t, {{s.pending[i].params.id, s.pending[i].state}}).objective;
    CoordinationDecision d = combined_->Decide(s, optimizer, world);
    std::vector<OrderEntry> all;
    for (const PendingRobot& p : s.pending) all.push_back({p.params.id, p.state});
    combined = d.joint_plans ? optimizer.VerifyJointPlans(world, s.t, all, *d.joint_plans).objective
                             : objective(d.order);
    return d;
  }
  CertifiedBound bound;
  double bestseq = 0, ttr = 0, combined = 0, solo_sum = 0;

 private:
  std::unique_ptr<CoordinationStrategy> combined_ = MakeStrategy("combined");
};

TEST(CertifiedBound, LiesAboveCombinedAboveBestSequenceAboveTtrOnRandomInstances) {
  const Geometry geometry = PaperGeometry();
  const auto solver = MakeSolver("ipm");
  std::mt19937_64 rng(4242);
  int strict = 0;  // instances where (4) costs something: bound below the solo sum
  for (int trial = 0; trial < 16; ++trial) {
    const Instance in = RandomInstance(rng, 1 + trial % 5);
    BoundReferee referee;
    IntersectionController ctl(geometry, Config(trial % 2 == 0 ? 12.0 : 7.0), *solver, referee);
    Coordinate(ctl, in);
    const CertifiedBound& b = referee.bound;
    ASSERT_TRUE(b.solved) << "trial " << trial << ": " << b.message;
    EXPECT_TRUE(b.proven_optimal) << "trial " << trial;
    const double tol = 1e-6 * std::max(1.0, referee.combined);
    EXPECT_GE(b.upper_bound, referee.combined - tol) << "trial " << trial;
    EXPECT_GE(referee.combined, referee.bestseq - tol) << "trial " << trial;
    EXPECT_GE(referee.bestseq, referee.ttr - tol) << "trial " << trial;
    // With one robot per lane, each robot's value in the relaxation is at
    // most its solo optimum (the relaxation keeps its rows against V_s).
    std::map<int, int> per_lane;
    for (const RobotParams& r : in.robots) ++per_lane[r.lane];
    if (std::all_of(per_lane.begin(), per_lane.end(),
                    [](const auto& l) { return l.second == 1; })) {
      EXPECT_LE(b.upper_bound, referee.solo_sum * (1 + 1e-3) + 1e-3) << "trial " << trial;
      if (b.upper_bound < referee.solo_sum - 1e-3) ++strict;
    }
  }
  EXPECT_GE(strict, 2);
}

TEST(CertifiedBound, WithNothingToRelaxItIsTheRobotsOwnOptimum) {
  const Geometry geometry = PaperGeometry();
  const auto solver = MakeSolver("ipm");
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int trial = 0; trial < 6; ++trial) {
    Instance in;
    in.robots.push_back(PaperRobot(1, 1 + trial, 1.0 + 3.0 * unit(rng), 1.0 + 0.5 * unit(rng)));
    const double x = -0.3 - 3.0 * unit(rng);
    in.at_six[1] = {x, std::min(in.robots[0].vmax_mps, std::sqrt(4.0 * -x)) * unit(rng)};
    BoundReferee referee;
    IntersectionController ctl(geometry, Config(trial % 2 == 0 ? 12.0 : 4.0), *solver, referee);
    Coordinate(ctl, in);
    ASSERT_TRUE(referee.bound.solved) << referee.bound.message;
    // (12) of one robot with no leader is an LP the relaxation poses exactly.
    EXPECT_NEAR(referee.bound.upper_bound, referee.bestseq, 1e-5 * std::max(1.0, referee.bestseq))
        << "trial " << trial;
  }
}

TEST(CertifiedBound, TwoRobotsInConflictCannotBothHaveTheirSoloOptimum) {
  const Geometry geometry = PaperGeometry();
  const auto solver = MakeSolver("ipm");
  // Lanes 1 and 3 conflict (PaperGeometry); both at 1 m, at full speed.
  Instance in;
  in.robots.push_back(PaperRobot(1, 1, 1.0, 1.5));
  in.robots.push_back(PaperRobot(2, 3, 1.0, 1.5));
  ASSERT_TRUE(geometry.Conflict(1, 3));
  in.at_six[1] = {-1.0, 1.0};
  in.at_six[2] = {-1.0, 1.0};
  BoundReferee referee;
  IntersectionController ctl(geometry, Config(12.0), *solver, referee);
  Coordinate(ctl, in);
  ASSERT_TRUE(referee.bound.solved) << referee.bound.message;
  EXPECT_TRUE(referee.bound.proven_optimal);
  EXPECT_GE(referee.bound.upper_bound, referee.combined - 1e-6);
  // One of them waits about an intersection's crossing time: metres lost.
  EXPECT_LT(referee.bound.upper_bound, referee.solo_sum - 0.5);
}

}  // namespace
}  // namespace intman

namespace intman {
namespace {

// combined:bound=1 puts the bound in each phase's decision, and the
// controller's statistics carry it: above the phase's Σ J.
TEST(CertifiedBound, CombinedWithBoundReportsItPerPhase) {
  const Geometry geometry = testing::PaperGeometry();
  const auto solver = MakeSolver("ipm");
  std::mt19937_64 rng(99);
  for (int trial = 0; trial < 4; ++trial) {
    const testing::Instance in = testing::RandomInstance(rng, 2 + trial);
    auto strategy = MakeStrategy("combined:bound=1");
    ControllerConfig c;
    c.plan_step_s = 0.5;
    c.horizon_s = 12.0;
    IntersectionController ctl(geometry, c, *solver, *strategy);
    const CoordinationStats stats = testing::Coordinate(ctl, in);
    ASSERT_TRUE(stats.upper_bound.has_value()) << "trial " << trial;
    EXPECT_GE(*stats.upper_bound, stats.objective - 1e-6 * std::max(1.0, stats.objective));
  }
  EXPECT_THROW(MakeStrategy("combined:bound=2"), std::invalid_argument);
}

}  // namespace
}  // namespace intman
