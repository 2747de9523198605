#include "intman/coordination_strategy.hpp"

namespace intman {

CoordinationDecision PrecedenceOrderStrategy::Decide(const CoordinationSnapshot& snapshot,
                                                     const SequentialOptimizer&,
                                                     const PlanningWorld&) {
  CoordinationDecision d;
  d.order = PrecedenceOrder(snapshot.pending, policy_.Indices(snapshot));
  return d;
}

}  // namespace intman
