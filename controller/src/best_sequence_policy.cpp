// Best sequence (docs/design.md §7.3): the crossing order of V_p(k), among all that keep
// each lane's order, whose Algorithm 2 outcome has the largest Σ J.
//
// The orders are interleavings of the lanes' queues: a multinomial number of
// them (|V_p| = 6 over 4 lanes with two robots on each of two lanes: 180).
// The search
//   - first evaluates the heuristics' orders (ttr, pdt, cdt, cfifo), so that
//     whatever cap stops it, it never returns worse than the best of them;
//   - then walks the interleavings depth first, planning each prefix once
//     (SequenceBuilder), and skips every order that shares the prefix up to a
//     robot that could not cross: Algorithm 2 stops there, so all those
//     orders have the same outcome;
//   - stops at `max_orders` evaluated orders (and, if given, after
//     `max_seconds`), and says so (CoordinationDecision::search_capped).
// Ties keep the first order found, heuristics first. The search is
// deterministic unless `max_seconds` stops it.
#include <chrono>
#include <limits>
#include <map>
#include <stdexcept>

#include "intman/policy_registry.hpp"

namespace intman {
namespace {

class BestSequenceStrategy final : public CoordinationStrategy {
 public:
  BestSequenceStrategy(long max_orders, double max_seconds)
      : max_orders_(max_orders), max_seconds_(max_seconds) {}
  std::string name() const override { return "bestseq"; }

  CoordinationDecision Decide(const CoordinationSnapshot& s, const SequentialOptimizer& optimizer,
                              const PlanningWorld& world) override {
    Search search{s, optimizer, world, max_orders_, max_seconds_};
    for (const auto& order : HeuristicOrders(s.pending)) search.Try(order);
    LaneQueues lanes = LaneQueuesOf(s.pending);
    std::vector<size_t> order;
    SequenceBuilder prefix(optimizer, world, s.t);
    search.Walk(lanes, order, prefix);
    CoordinationDecision d;
    d.order = search.best;
    d.orders_evaluated = search.evaluated;
    d.search_capped = search.capped;
    return d;
  }

 private:
  struct Search {
    const CoordinationSnapshot& s;
    const SequentialOptimizer& optimizer;
    const PlanningWorld& world;
    long max_orders;
    double max_seconds;
    std::chrono::steady_clock::time_point start = std::chrono::steady_clock::now();
    std::vector<size_t> best = {};
    double best_objective = -std::numeric_limits<double>::infinity();
    int evaluated = 0;
    bool capped = false;

    bool OutOfBudget() {
      if (evaluated >= max_orders ||
          (max_seconds > 0 &&
           std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() >=
               max_seconds))
        capped = true;
      return capped;
    }

    // Evaluates one order; returns the position of the robot that could not
    // cross (order.size() when all crossed).
    size_t Try(const std::vector<size_t>& order) {
      const SequenceOutcome out = optimizer.Evaluate(world, s.t, OrderEntries(s.pending, order));
      ++evaluated;
      if (out.objective > best_objective) {
        best_objective = out.objective;
        best = order;
      }
      return out.scheduled.size();
    }

    // The outcome of every order that starts with `order`, whose robots
    // `prefix` has planned (all of them, or all but the last, which was refused):
    // recorded under the first of those orders in the walk's own order, which
    // takes the remaining robots lane by lane.
    void Record(const LaneQueues& lanes, const std::vector<size_t>& order,
                const SequenceBuilder& prefix) {
      ++evaluated;
      if (prefix.objective() > best_objective) {
        best_objective = prefix.objective();
        best = order;
        for (const auto& [queue, next] : lanes)
          best.insert(best.end(), queue.begin() + next, queue.end());
      }
    }

    // Depth first over the interleavings that extend `order`, each robot
    // planned once per prefix (SequenceBuilder). A robot that cannot cross
    // ends Algorithm 2: every order with that prefix has the prefix's outcome,
    // evaluated once.
    void Walk(LaneQueues& lanes, std::vector<size_t>& order, SequenceBuilder& prefix) {
      if (order.size() == s.pending.size()) {
        if (!OutOfBudget()) Record(lanes, order, prefix);
        return;
      }
      for (auto& [queue, next] : lanes) {
        if (next == queue.size()) continue;
        const size_t robot = queue[next++];
        order.push_back(robot);
        if (prefix.Push(OrderEntry{s.pending[robot].params.id, s.pending[robot].state})) {
          Walk(lanes, order, prefix);
          prefix.Pop();
        } else if (!OutOfBudget()) {
          Record(lanes, order, prefix);
        }
        order.pop_back();
        --next;
        if (capped) return;
      }
    }
  };

  long max_orders_;
  double max_seconds_;
};

// A positive number at most `max` (`what_max` says it in the message).
double ParameterOr(const PolicySpec& spec, const std::string& key, double fallback, double max,
                   const std::string& what_max) {
  const auto it = spec.parameters.find(key);
  if (it == spec.parameters.end()) return fallback;
  size_t used = 0;
  double value = 0.0;
  try {
    value = std::stod(it->second, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != it->second.size() || !(value > 0) || !(value <= max))
    throw std::invalid_argument("policy 'bestseq': " + key + "=" + it->second +
                                ": must be a positive number, at most " + what_max);
  return value;
}

}  // namespace

PolicyEntry BestSequencePolicyEntry() {
  PolicyEntry e;
  e.name = "bestseq";
  e.description =
      "best sequence: the lane-order-preserving crossing order whose Algorithm 2 outcome has "
      "the largest objective (searched up to a cap)";
  e.parameters = {{"max_orders", "orders evaluated per coordinated phase at most (default " +
                                     std::to_string(kDefaultMaxOrders) + ")"},
                  {"max_seconds",
                   "wall time per coordinated phase at most [s] (default: none; not "
                   "reproducible when it stops the search)"}};
  e.make_strategy = [](const PolicySpec& spec, const PolicyContext&) {
    return std::make_unique<BestSequenceStrategy>(
        MaxOrdersParameter(spec), ParameterOr(spec, "max_seconds", 0.0, 86400, "86400 s"));
  };
  return e;
}

}  // namespace intman
