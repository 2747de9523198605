#include "intman/coordination_strategy.hpp"

#include <map>

namespace intman {

CoordinationDecision PrecedenceOrderStrategy::Decide(const CoordinationSnapshot& snapshot,
                                                     const SequentialOptimizer&,
                                                     const PlanningWorld&) {
  CoordinationDecision d;
  d.order = PrecedenceOrder(snapshot.pending, policy_.Indices(snapshot));
  return d;
}

std::vector<OrderEntry> OrderEntries(const std::vector<PendingRobot>& pending,
                                     const std::vector<size_t>& positions) {
  std::vector<OrderEntry> entries;
  entries.reserve(positions.size());
  for (const size_t i : positions) entries.push_back({pending.at(i).params.id, pending[i].state});
  return entries;
}

std::vector<std::vector<size_t>> HeuristicOrders(const std::vector<PendingRobot>& pending) {
  std::vector<std::vector<size_t>> orders;
  for (auto index : {TimeToReactIndex, ProductDistanceTimeIndex, CombinedDistanceTimeIndex,
                     +[](const PendingRobot& r) { return -r.t_arrival; }}) {
    std::vector<double> indices;
    for (const PendingRobot& r : pending) indices.push_back(index(r));
    orders.push_back(PrecedenceOrder(pending, indices));
  }
  return orders;
}

LaneQueues LaneQueuesOf(const std::vector<PendingRobot>& pending) {
  std::map<int, std::vector<size_t>> queues;  // lane -> positions, front first
  for (size_t i = 0; i < pending.size(); ++i) queues[pending[i].params.lane].push_back(i);
  LaneQueues lanes;
  for (auto& [lane, q] : queues) lanes.push_back({std::move(q), 0});
  return lanes;
}

}  // namespace intman
