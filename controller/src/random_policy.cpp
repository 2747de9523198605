// A random crossing order, from the run's seed: the baseline of docs/design.md §7.4.
#include <random>

#include "intman/policy_registry.hpp"

namespace intman {
namespace {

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

PolicyEntry RandomPolicyEntry() {
  PolicyEntry e;
  e.name = "random";
  e.description = "a random crossing order at each coordination instant (from the run's seed)";
  e.make = [](const PolicySpec&, const PolicyContext& c) {
    return std::make_unique<RandomPolicy>(c.seed);
  };
  return e;
}

}  // namespace intman
