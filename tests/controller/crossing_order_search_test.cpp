// The policies that decide a crossing order by solving problems (docs/design.md §7.3):
// bestseq against a brute-force search over every lane-order-preserving order
// on random instances, its cap, and OCP's order on instances built so that
// the answer is known.
#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "crossing_orders.hpp"
#include "fixtures.hpp"
#include "intman/combined_optimization.hpp"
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

ControllerConfig Config(double horizon_s = 20.0) {
  ControllerConfig c;
  c.plan_step_s = 0.5;
  c.coordination_period_s = 6.0;
  c.horizon_s = horizon_s;
  c.rear_end_check_interval_s = 0.1;
  return c;
}

// Wraps a strategy and records, at each decision, the objective of its order
// and of every order (brute force) and of the heuristics' orders.
class Referee final : public CoordinationStrategy {
 public:
  explicit Referee(std::unique_ptr<CoordinationStrategy> inner) : inner_(std::move(inner)) {}
  std::string name() const override { return inner_->name(); }
  CoordinationDecision Decide(const CoordinationSnapshot& s, const SequentialOptimizer& optimizer,
                              const PlanningWorld& world) override {
    CoordinationDecision d = inner_->Decide(s, optimizer, world);
    auto objective = [&](const std::vector<size_t>& order) {
      return optimizer.Evaluate(world, s.t, OrderEntries(s.pending, order)).objective;
    };
    chosen = objective(d.order);
    best = -1e300;
    orders = 0;
    for (const auto& order : AllLaneOrders(s.pending)) {
      best = std::max(best, objective(order));
      ++orders;
    }
    heuristic_best = -1e300;
    for (const char* h : {"ttr", "pdt", "cdt", "cfifo"})
      heuristic_best = std::max(heuristic_best,
                                objective(PrecedenceOrder(s.pending, MakePolicy(h)->Indices(s))));
    decision = d;
    return d;
  }
  double chosen = 0, best = 0, heuristic_best = 0;
  int orders = 0;
  CoordinationDecision decision;

 private:
  std::unique_ptr<CoordinationStrategy> inner_;
};

TEST(BestSequence, FindsTheBestOfEveryLaneOrderOnRandomInstances) {
  const Geometry geometry = PaperGeometry();
  const auto solver = MakeSolver("ipm");
  std::mt19937_64 rng(2026);
  int instances = 0, better_than_heuristics = 0, refusals = 0;
  for (int trial = 0; trial < 48; ++trial) {
    const Instance in = RandomInstance(rng, 2 + trial % 5);
    Referee referee(MakeStrategy("bestseq"));
    // A short horizon half the time: not everyone crosses, and the search
    // prunes the orders that share a prefix up to the robot that cannot.
    IntersectionController ctl(geometry, Config(trial % 2 == 0 ? 20.0 : 7.0), *solver, referee);
    const CoordinationStats stats = Coordinate(ctl, in);
    ASSERT_EQ(stats.n_provisional, static_cast<int>(in.robots.size()));
    EXPECT_FALSE(referee.decision.search_capped) << "trial " << trial;
    EXPECT_LE(referee.decision.orders_evaluated, referee.orders + 4) << "trial " << trial;
    // Algorithm 2 is deterministic: the best order is found exactly.
    EXPECT_NEAR(referee.chosen, referee.best, 1e-9 * std::max(1.0, referee.best))
        << "trial " << trial;
    EXPECT_GE(referee.chosen, referee.heuristic_best - 1e-9) << "trial " << trial;
    EXPECT_NEAR(stats.objective, referee.chosen, 1e-9 * std::max(1.0, referee.chosen));
    better_than_heuristics += referee.chosen > referee.heuristic_best + 1e-6;
    refusals += stats.n_deferred > 0;
    ++instances;
  }
  EXPECT_EQ(instances, 48);
  EXPECT_GT(refusals, 8);
  // Not a vacuous search: on some instances no heuristic finds the best order.
  EXPECT_GT(better_than_heuristics, 0);
}

// SequenceBuilder is Evaluate one robot at a time: for every lane order of a
// decision, pushing its robots until one is refused gives Evaluate's
// objective bit for bit and as many robots, with one builder reused across
// the orders (popped back to the prefix they share, which tests Pop).
class BuilderReferee final : public CoordinationStrategy {
 public:
  std::string name() const override { return "ttr"; }
  CoordinationDecision Decide(const CoordinationSnapshot& s, const SequentialOptimizer& optimizer,
                              const PlanningWorld& world) override {
    SequenceBuilder builder(optimizer, world, s.t);
    std::vector<size_t> pushed;
    for (const auto& order : AllLaneOrders(s.pending)) {
      size_t common = 0;
      while (common < pushed.size() && pushed[common] == order[common]) ++common;
      while (pushed.size() > common) {
        builder.Pop();
        pushed.pop_back();
      }
      for (size_t k = pushed.size(); k < order.size(); ++k) {
        const PendingRobot& r = s.pending[order[k]];
        if (!builder.Push({r.params.id, r.state})) break;
        pushed.push_back(order[k]);
      }
      const SequenceOutcome whole = optimizer.Evaluate(world, s.t, OrderEntries(s.pending, order));
      EXPECT_EQ(builder.objective(), whole.objective);
      EXPECT_EQ(builder.size(), whole.scheduled.size());
      ++compared;
      refused += whole.refused.has_value();
    }
    return MakeStrategy("ttr")->Decide(s, optimizer, world);
  }
  int compared = 0, refused = 0;
};

TEST(SequenceBuilder, PushingAnOrderGivesEvaluatesOutcomeBitForBit) {
  const Geometry geometry = PaperGeometry();
  const auto solver = MakeSolver("ipm");
  std::mt19937_64 rng(7);
  int compared = 0, refused = 0;
  for (int trial = 0; trial < 24; ++trial) {
    const Instance in = RandomInstance(rng, 2 + trial % 5);
    BuilderReferee referee;
    IntersectionController ctl(geometry, Config(trial % 2 == 0 ? 20.0 : 7.0), *solver, referee);
    Coordinate(ctl, in);
    compared += referee.compared;
    refused += referee.refused;
  }
  EXPECT_GT(compared, 300);
  EXPECT_GT(refused, 30);  // orders that stop at a refusal, and the pops after them
}

TEST(BestSequence, ACappedSearchSaysSoAndIsNeverWorseThanTheHeuristics) {
  const Geometry geometry = PaperGeometry();
  const auto solver = MakeSolver("ipm");
  std::mt19937_64 rng(7);
  for (int trial = 0; trial < 6; ++trial) {
    const Instance in = RandomInstance(rng, 6);
    Referee referee(MakeStrategy("bestseq:max_orders=5"));
    IntersectionController ctl(geometry, Config(), *solver, referee);
    Coordinate(ctl, in);
    if (referee.orders <= 1) continue;  // one order only: nothing to cap
    EXPECT_TRUE(referee.decision.search_capped) << "trial " << trial;
    EXPECT_EQ(referee.decision.orders_evaluated, 5) << "trial " << trial;
    EXPECT_GE(referee.chosen, referee.heuristic_best - 1e-9) << "trial " << trial;
  }
}

TEST(BestSequence, RefusesBadParameters) {
  for (const char* spec : {"bestseq:max_orders=0", "bestseq:max_orders=2.5",
                           "bestseq:max_seconds=-1", "bestseq:max_orders=many", "bestseq:k=1"})
    EXPECT_THROW(MakeStrategy(spec), std::invalid_argument) << spec;
  // It decides orders by search: it has no indices to give.
  EXPECT_THROW(MakePolicy("bestseq"), std::invalid_argument);
}

// OCP on two robots whose order is known: A (lane 1) is 0.2 m from the stop
// line at rest with vmax 1 m/s, B is 0.8 m away at 1.5 m/s. Alone, A enters
// first (0.45 s against 0.53 s) but B leaves first (2.9 s against 4 s).
std::vector<int> OcpOrder(int lane_of_b) {
  const Geometry geometry = PaperGeometry();
  const auto solver = MakeSolver("ipm");
  Instance in;
  in.robots = {PaperRobot(1, 1, 1.0, 1.0), PaperRobot(2, lane_of_b, 1.0, 1.5)};
  in.at_six = {{1, {-0.2, 0.0}}, {2, {-0.8, 1.5}}};
  ControllerConfig c = Config();
  c.plan_step_s = 0.1;
  auto ocp = MakeStrategy("ocp");
  Referee referee(std::move(ocp));
  IntersectionController ctl(geometry, c, *solver, referee);
  Coordinate(ctl, in);
  std::vector<int> ids;
  for (size_t i : referee.decision.order) ids.push_back(in.robots[i].id);
  return ids;
}

TEST(Ocp, OrdersByVirtualEntryAndSwapsNonConflictingPairsThatLeaveEarlier) {
  // Lane 5 does not conflict with lane 1: B, leaving first, goes first.
  EXPECT_EQ(OcpOrder(5), (std::vector<int>{2, 1}));
  // Lane 3 conflicts with lane 1: the order of virtual entry stays.
  EXPECT_EQ(OcpOrder(3), (std::vector<int>{1, 2}));
}

TEST(Ocp, KeepsLaneOrderAndPlansSafelyOnRandomInstances) {
  const Geometry geometry = PaperGeometry();
  const auto solver = MakeSolver("ipm");
  std::mt19937_64 rng(11);
  for (int trial = 0; trial < 20; ++trial) {
    const Instance in = RandomInstance(rng, 2 + trial % 5);
    Referee referee(MakeStrategy("ocp"));
    IntersectionController ctl(geometry, Config(), *solver, referee);
    // Evaluate() throws on an order that breaks a lane's order.
    const CoordinationStats stats = Coordinate(ctl, in);
    EXPECT_EQ(referee.decision.order.size(), in.robots.size());
    EXPECT_LE(referee.chosen, referee.best + 1e-9);
    EXPECT_EQ(stats.n_scheduled + stats.n_deferred, static_cast<int>(in.robots.size()));
  }
}

// Combined optimization: on random instances its committed objective is at
// least bestseq's (the best of every lane order, by brute force), and the
// joint NLP of the best order, started from full braking (far from the
// sequential plans, infeasible), still reaches the sequential objective, with
// plans that pass each robot's own problem (12).
class JointReferee final : public CoordinationStrategy {
 public:
  std::string name() const override { return "combined"; }
  CoordinationDecision Decide(const CoordinationSnapshot& s, const SequentialOptimizer& optimizer,
                              const PlanningWorld& world) override {
    best = -1e300;
    SequenceOutcome best_seq;
    for (const auto& order : AllLaneOrders(s.pending)) {
      SequenceOutcome out = optimizer.Evaluate(world, s.t, OrderEntries(s.pending, order));
      if (out.objective > best) {
        best = out.objective;
        best_seq = std::move(out);
      }
    }
    std::vector<OrderEntry> pending;
    for (const PendingRobot& p : s.pending) pending.push_back({p.params.id, p.state});
    std::vector<JointRobot> robots =
        JointProblemOf(optimizer, world, s.t, s.horizon_s, pending, best_seq);
    for (JointRobot& jr : robots) {  // full braking from the start state
      const auto& grid = jr.problem.node_times;
      std::vector<double> u;
      double v = jr.problem.start.v;
      for (size_t k = 0; k + 1 < grid.size(); ++k) {
        const double h = grid[k + 1] - grid[k];
        u.push_back(std::max(jr.problem.robot.umin_mps2, -v / h));
        v = std::max(0.0, v + u.back() * h);
      }
      jr.start = Trajectory::FromControls(grid, jr.problem.start, u);
    }
    joint_robots = static_cast<int>(robots.size());
    if (robots.size() >= 2) {
      const JointSolution joint = SolveJointProblem(robots);
      solved = joint.solved;
      std::vector<JointPlan> plans;
      for (size_t i = 0; i < joint.plans.size(); ++i)
        plans.push_back({best_seq.scheduled[i].id, joint.plans[i]});
      const SequenceOutcome check = optimizer.VerifyJointPlans(world, s.t, pending, plans);
      verified = !check.refused && check.scheduled.size() == robots.size();
      joint_objective = check.objective;
      sequential_objective = best_seq.objective;
    }
    return inner_->Decide(s, optimizer, world);
  }
  double best = 0, joint_objective = 0, sequential_objective = 0;
  int joint_robots = 0;
  bool solved = false, verified = false;

 private:
  std::unique_ptr<CoordinationStrategy> inner_ = MakeStrategy("combined");
};

TEST(Combined, IsNeverWorseThanBestSequenceAndItsNlpReachesTheSequentialOptimum) {
  const Geometry geometry = PaperGeometry();
  const auto solver = MakeSolver("ipm");
  std::mt19937_64 rng(2027);
  int joint = 0;
  for (int trial = 0; trial < 12; ++trial) {
    const Instance in = RandomInstance(rng, 2 + trial % 3);
    JointReferee referee;
    IntersectionController ctl(geometry, Config(trial % 2 == 0 ? 20.0 : 7.0), *solver, referee);
    const CoordinationStats stats = Coordinate(ctl, in);
    EXPECT_GE(stats.objective, referee.best - 1e-9 * std::max(1.0, referee.best))
        << "trial " << trial;
    if (referee.joint_robots < 2) continue;
    ++joint;
    EXPECT_TRUE(referee.solved) << "trial " << trial;
    EXPECT_TRUE(referee.verified) << "trial " << trial;
    EXPECT_GE(referee.joint_objective,
              referee.sequential_objective - 1e-6 * std::max(1.0, referee.sequential_objective))
        << "trial " << trial;
  }
  EXPECT_GE(joint, 6);
}

TEST(Combined, RefusesBadParameters) {
  for (const char* spec : {"combined:max_orders=0", "combined:max_orders=2.5", "combined:k=1"})
    EXPECT_THROW(MakeStrategy(spec), std::invalid_argument) << spec;
  EXPECT_THROW(MakePolicy("combined"), std::invalid_argument);
}

// bestseq and combined read max_orders in one place: the same values, the same
// one-line refusal (bestseq took "1e3" and "2000.0" that combined refused, and
// each said it in words of its own).
TEST(SearchStrategies, ReadMaxOrdersTheSameWay) {
  for (const char* policy : {"bestseq", "combined"}) {
    const std::string name = policy;
    EXPECT_EQ(MaxOrdersParameter(PolicySpec::Parse(name)), 5000) << name;
    for (const auto& [text, value] : std::vector<std::pair<std::string, long>>{
             {"1", 1}, {"5", 5}, {"2000", 2000}, {"1000000000000", 1'000'000'000'000}}) {
      const PolicySpec spec = PolicySpec::Parse(name + ":max_orders=" + text);
      EXPECT_EQ(MaxOrdersParameter(spec), value) << spec.ToString();
      EXPECT_EQ(MakeStrategy(spec.ToString())->name(), name);
    }
    for (const std::string bad : {"", "0", "-1", "2.5", "1e3", "2000.0", "+5", " 5", "5 ", "0x10",
                                  "many", "1000000000001", "99999999999999999999"}) {
      const std::string spec = name + ":max_orders=" + bad;
      try {
        MakeStrategy(spec);
        ADD_FAILURE() << spec << " was taken";
      } catch (const std::invalid_argument& e) {
        EXPECT_EQ(std::string(e.what()), "policy '" + name + "': max_orders=" + bad +
                                             ": must be a whole number from 1 to 1000000000000");
      }
    }
  }
}

}  // namespace
}  // namespace intman
