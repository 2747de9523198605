// The heuristics whose index is a function of one robot's state (docs/design.md §7.2).
#include "intman/policy_registry.hpp"

namespace intman {
namespace {

class PerRobotPolicy final : public PrecedencePolicy {
 public:
  using IndexFn = double (*)(const PendingRobot&);
  PerRobotPolicy(std::string name, IndexFn fn, bool on_arrival = false)
      : name_(std::move(name)), fn_(fn), on_arrival_(on_arrival) {}
  std::string name() const override { return name_; }
  bool schedules_on_arrival() const override { return on_arrival_; }
  std::vector<double> Indices(const CoordinationSnapshot& s) override {
    std::vector<double> p;
    p.reserve(s.pending.size());
    for (const auto& r : s.pending) p.push_back(fn_(r));
    return p;
  }

 private:
  std::string name_;
  IndexFn fn_;
  bool on_arrival_;
};

double EarlierArrivalFirst(const PendingRobot& r) { return -r.t_arrival; }

PolicyEntry PerRobotEntry(std::string name, std::string description, PerRobotPolicy::IndexFn fn,
                          bool on_arrival = false) {
  PolicyEntry e;
  e.name = name;
  e.description = std::move(description);
  e.make = [name, fn, on_arrival](const PolicySpec&, const PolicyContext&) {
    return std::make_unique<PerRobotPolicy>(name, fn, on_arrival);
  };
  return e;
}

}  // namespace

PolicyEntry FcfsPolicyEntry() {
  // FCFS only orders the robots that fell back to the provisional phase after a
  // failed solve at arrival; it orders them by arrival, as cfifo does.
  return PerRobotEntry("fcfs",
                       "first come, first served: each robot solves (12) when it arrives, "
                       "behind every robot before it",
                       EarlierArrivalFirst, /*on_arrival=*/true);
}
PolicyEntry CfifoPolicyEntry() {
  return PerRobotEntry("cfifo", "crossing first in, first out: earlier arrival crosses first",
                       EarlierArrivalFirst);
}
PolicyEntry TtrPolicyEntry() {
  return PerRobotEntry("ttr", "time to react: shorter d / v crosses first", TimeToReactIndex);
}
PolicyEntry PdtPolicyEntry() {
  return PerRobotEntry("pdt", "product of distance and time: smaller d * d / v crosses first",
                       ProductDistanceTimeIndex);
}
PolicyEntry CdtPolicyEntry() {
  return PerRobotEntry("cdt", "combined distance and time: smaller 0.5 d + 0.5 d / v crosses first",
                       CombinedDistanceTimeIndex);
}

}  // namespace intman
