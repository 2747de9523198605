#pragma once
// The coordination seam (docs/design.md §7.1): at each kT_c a strategy decides for V_p(k)
// either a crossing order, which Algorithm 2 then plans (the heuristics, OCP,
// best sequence, a learned policy), or joint plans from an optimization over
// V_p (combined optimization), with an upper bound on their J when it has one.
// Joint plans are never committed on trust: each is checked against its own
// problem (12) (SequentialOptimizer::VerifyJointPlans).
#include <cstddef>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "intman/precedence_policy.hpp"
#include "intman/sequential_optimizer.hpp"

namespace intman {

struct CoordinationDecision {
  // Positions in snapshot.pending, in crossing order (each lane front first);
  // used when joint_plans is empty.
  std::vector<size_t> order;
  // Or: plans for robots of V_p on the plan grid from kT_c over T_h.
  std::optional<std::vector<JointPlan>> joint_plans;
  // An upper bound on Σ J over V_p, when the strategy has one [m].
  std::optional<double> upper_bound;
  // For strategies that search crossing orders (bestseq): the orders whose
  // outcome they evaluated, and whether the search stopped at its cap before
  // it had seen every lane-order-preserving order.
  int orders_evaluated = 0;
  bool search_capped = false;
};

class CoordinationStrategy {
 public:
  virtual ~CoordinationStrategy() = default;
  virtual std::string name() const = 0;
  // `optimizer` evaluates trial orders against `world` without committing them.
  virtual CoordinationDecision Decide(const CoordinationSnapshot& snapshot,
                                      const SequentialOptimizer& optimizer,
                                      const PlanningWorld& world) = 0;
  // True for FCFS: every robot solves (12) when it arrives (docs/design.md §5.4).
  virtual bool schedules_on_arrival() const { return false; }
};

// A precedence policy as a strategy: its indices in Algorithm 2's order.
class PrecedenceOrderStrategy final : public CoordinationStrategy {
 public:
  explicit PrecedenceOrderStrategy(PrecedencePolicy& policy) : policy_(policy) {}
  explicit PrecedenceOrderStrategy(std::unique_ptr<PrecedencePolicy> policy)
      : owned_(std::move(policy)), policy_(*owned_) {}
  std::string name() const override { return policy_.name(); }
  CoordinationDecision Decide(const CoordinationSnapshot& snapshot, const SequentialOptimizer&,
                              const PlanningWorld&) override;
  bool schedules_on_arrival() const override { return policy_.schedules_on_arrival(); }

 private:
  std::unique_ptr<PrecedencePolicy> owned_;  // when made from a policy it owns
  PrecedencePolicy& policy_;
};

// The orders of `pending` (V_p, in lane order, front first) as OrderEntry
// lists, from positions in it.
std::vector<OrderEntry> OrderEntries(const std::vector<PendingRobot>& pending,
                                     const std::vector<size_t>& positions);

// For strategies that search the lane-order-preserving orders (bestseq,
// combined): the orders of the heuristics ttr, pdt, cdt and cfifo, which a
// search tries first so that no cap makes it worse than them; and the lanes'
// queues of positions in `pending` (front first), each with the next
// position to take (0), ascending by lane: the state of a walk over the
// interleavings.
std::vector<std::vector<size_t>> HeuristicOrders(const std::vector<PendingRobot>& pending);
using LaneQueues = std::vector<std::pair<std::vector<size_t>, size_t>>;
LaneQueues LaneQueuesOf(const std::vector<PendingRobot>& pending);

}  // namespace intman
