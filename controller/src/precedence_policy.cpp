#include "intman/precedence_policy.hpp"

#include <algorithm>
#include <stdexcept>

namespace intman {
namespace {

double Distance(const PendingRobot& r) { return std::max(0.0, -r.state.x); }
double Speed(const PendingRobot& r) { return std::max(r.state.v, 1e-6); }

// A policy whose index is a pure function of one robot's state.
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

class RandomPolicy final : public PrecedencePolicy {
 public:
  explicit RandomPolicy(uint64_t seed) : rng_(seed) {}
  std::string name() const override { return "random"; }
  std::vector<double> Indices(const CoordinationSnapshot& s) override {
    std::vector<double> p;
    p.reserve(s.pending.size());
    // 53 random bits per index; portable across standard libraries.
    for (size_t i = 0; i < s.pending.size(); ++i)
      p.push_back(static_cast<double>(rng_() >> 11) * 0x1.0p-53);
    return p;
  }

 private:
  std::mt19937_64 rng_;
};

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

std::vector<std::string> HeuristicPolicyNames() {
  return {"fcfs", "cfifo", "ttr", "pdt", "cdt", "random"};
}

std::unique_ptr<PrecedencePolicy> MakeHeuristicPolicy(const std::string& name, uint64_t seed) {
  // FCFS only orders the robots that fell back to the provisional phase after a
  // failed solve at arrival; it orders them by arrival, as cfifo does.
  if (name == "fcfs") return std::make_unique<PerRobotPolicy>("fcfs", EarlierArrivalFirst, true);
  if (name == "cfifo") return std::make_unique<PerRobotPolicy>("cfifo", EarlierArrivalFirst);
  if (name == "ttr") return std::make_unique<PerRobotPolicy>("ttr", TimeToReactIndex);
  if (name == "pdt") return std::make_unique<PerRobotPolicy>("pdt", ProductDistanceTimeIndex);
  if (name == "cdt") return std::make_unique<PerRobotPolicy>("cdt", CombinedDistanceTimeIndex);
  if (name == "random") return std::make_unique<RandomPolicy>(seed);
  std::string known;
  for (const auto& n : HeuristicPolicyNames()) known += (known.empty() ? "" : ", ") + n;
  throw std::invalid_argument("unknown policy '" + name + "' (known: " + known + ")");
}

}  // namespace intman
