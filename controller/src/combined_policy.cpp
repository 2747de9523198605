// Combined optimization (docs/design.md §5.5, §7.3): for every lane-order-preserving
// crossing order σ of V_p(k), Algorithm 2's outcome on σ (the robots S it
// schedules and their plans), then one joint NLP over S in σ
// (combined_optimization.hpp) started from those plans. The joint plans are
// kept only when every one of them passes its own problem (12)
// (VerifyJointPlans) and their Σ J beats the sequential one, so each order
// gives at least its sequential objective: combined >= bestseq by
// construction. The best over the orders wins (ties: the first found).
//
// Orders that schedule the same robots in the same order (Algorithm 2
// stopped at the same robot) pose the same joint problem: it is solved once.
// Like bestseq, the search tries the heuristics' orders first and stops at
// `max_orders` orders, saying so. With `bound=1` every phase also gets the
// certified upper bound on (11) (certified_bound.hpp) in its decision.
#include <algorithm>
#include <cmath>
#include <limits>
#include <set>
#include <stdexcept>

#include "intman/certified_bound.hpp"
#include "intman/combined_optimization.hpp"
#include "intman/policy_registry.hpp"

namespace intman {
namespace {

class CombinedStrategy final : public CoordinationStrategy {
 public:
  CombinedStrategy(long max_orders, bool bound) : max_orders_(max_orders), bound_(bound) {}
  std::string name() const override { return "combined"; }

  CoordinationDecision Decide(const CoordinationSnapshot& s, const SequentialOptimizer& optimizer,
                              const PlanningWorld& world) override {
    Search search{s, optimizer, world, max_orders_};
    for (const auto& order : HeuristicOrders(s.pending)) search.Try(order);
    LaneQueues lanes = LaneQueuesOf(s.pending);
    std::vector<size_t> order;
    search.Walk(lanes, order);

    CoordinationDecision d;
    d.orders_evaluated = search.evaluated;
    d.search_capped = search.capped;
    if (search.best_joint) {
      d.joint_plans = std::move(search.best_plans);
    } else {
      d.order = search.best_order;
    }
    if (bound_) {
      const CertifiedBound b = CertifiedUpperBound(optimizer, world, s.t, s.horizon_s, s.pending);
      if (b.solved) d.upper_bound = b.upper_bound;
    }
    return d;
  }

 private:
  struct Search {
    const CoordinationSnapshot& s;
    const SequentialOptimizer& optimizer;
    const PlanningWorld& world;
    long max_orders;
    int evaluated = 0;
    bool capped = false;
    double best_objective = -std::numeric_limits<double>::infinity();
    std::vector<size_t> best_order = {};
    bool best_joint = false;  // the best is a joint solution (best_plans), not best_order's
    std::vector<JointPlan> best_plans = {};
    std::set<std::vector<int>> solved = {};  // scheduled sequences whose joint problem ran

    void Try(const std::vector<size_t>& order) {
      if (evaluated >= max_orders) {
        capped = true;
        return;
      }
      ++evaluated;
      const std::vector<OrderEntry> entries = OrderEntries(s.pending, order);
      const SequenceOutcome seq = optimizer.Evaluate(world, s.t, entries);
      if (seq.objective > best_objective) {
        best_objective = seq.objective;
        best_order = order;
        best_joint = false;
      }
      std::vector<int> scheduled;
      for (const CoordinatedPlan& c : seq.scheduled) scheduled.push_back(c.id);
      // One robot alone: its joint problem is its own (12), already solved.
      if (scheduled.size() < 2 || !solved.insert(scheduled).second) return;
      std::vector<JointPlan> plans = Joint(seq);
      if (plans.empty()) return;
      const SequenceOutcome check = optimizer.VerifyJointPlans(world, s.t, AllPending(), plans);
      if (check.refused || check.scheduled.size() != scheduled.size()) return;
      // Strictly better, beyond the solver's tolerance: a tie keeps the
      // sequential plans, which Algorithm 2 gives again bit for bit.
      if (check.objective > best_objective + 1e-9 * std::max(1.0, std::abs(best_objective))) {
        best_objective = check.objective;
        best_joint = true;
        best_plans = std::move(plans);
      }
    }

    std::vector<OrderEntry> AllPending() const {
      std::vector<OrderEntry> all;
      for (const PendingRobot& p : s.pending) all.push_back({p.params.id, p.state});
      return all;
    }

    // The joint NLP over the robots `seq` scheduled, in its order, from its plans.
    std::vector<JointPlan> Joint(const SequenceOutcome& seq) const {
      const JointSolution joint =
          SolveJointProblem(JointProblemOf(optimizer, world, s.t, s.horizon_s, AllPending(), seq));
      std::vector<JointPlan> plans;
      if (!joint.solved) return plans;
      for (size_t i = 0; i < joint.plans.size(); ++i)
        plans.push_back({seq.scheduled[i].id, joint.plans[i]});
      return plans;
    }

    void Walk(LaneQueues& lanes, std::vector<size_t>& order) {
      if (capped) return;
      if (order.size() == s.pending.size()) {
        Try(order);
        return;
      }
      for (auto& [queue, next] : lanes) {
        if (next == queue.size()) continue;
        order.push_back(queue[next++]);
        Walk(lanes, order);
        order.pop_back();
        --next;
        if (capped) return;
      }
    }
  };

  long max_orders_;
  bool bound_;
};

}  // namespace

PolicyEntry CombinedPolicyEntry() {
  PolicyEntry e;
  e.name = "combined";
  e.description =
      "combined optimization: problem (11) jointly over V_p, one Ipopt NLP per "
      "lane-order-preserving crossing order from its sequential plans, never worse than them";
  e.parameters = {
      {"max_orders", "crossing orders tried per coordinated phase at most (default " +
                         std::to_string(kDefaultMaxOrders) + ")"},
      {"bound", "1: also the certified upper bound on (11) per phase, in phases.csv (default 0)"}};
  e.make_strategy = [](const PolicySpec& spec, const PolicyContext&) {
    const long orders = MaxOrdersParameter(spec);
    bool bound = false;
    if (const auto it = spec.parameters.find("bound"); it != spec.parameters.end()) {
      if (it->second != "0" && it->second != "1")
        throw std::invalid_argument("policy 'combined': bound=" + it->second + ": must be 0 or 1");
      bound = it->second == "1";
    }
    return std::make_unique<CombinedStrategy>(orders, bound);
  };
  return e;
}

}  // namespace intman
