#include "intman/policy_registry.hpp"

#include <charconv>
#include <stdexcept>

namespace intman {

// One entry per policy, each made in the policy's own file. A new policy is a
// new file with its entry function, declared and listed here.
PolicyEntry FcfsPolicyEntry();
PolicyEntry CfifoPolicyEntry();
PolicyEntry TtrPolicyEntry();
PolicyEntry PdtPolicyEntry();
PolicyEntry CdtPolicyEntry();
PolicyEntry RandomPolicyEntry();
PolicyEntry OcpPolicyEntry();
PolicyEntry BestSequencePolicyEntry();
PolicyEntry CombinedPolicyEntry();
PolicyEntry CmlPolicyEntry();
PolicyEntry CmlCentralPolicyEntry();

PolicyRegistry BuiltinPolicies() {
  PolicyRegistry r;
  for (auto entry : {FcfsPolicyEntry, CfifoPolicyEntry, TtrPolicyEntry, PdtPolicyEntry,
                     CdtPolicyEntry, OcpPolicyEntry, BestSequencePolicyEntry, CombinedPolicyEntry,
                     RandomPolicyEntry, CmlPolicyEntry, CmlCentralPolicyEntry})
    r.Add(entry());
  return r;
}

PolicySpec PolicySpec::Parse(const std::string& text) {
  PolicySpec spec;
  const size_t colon = text.find(':');
  spec.name = text.substr(0, colon);
  if (spec.name.empty()) throw std::invalid_argument("empty policy name in '" + text + "'");
  if (colon == std::string::npos) return spec;
  const std::string rest = text.substr(colon + 1);
  size_t begin = 0;
  while (begin <= rest.size()) {
    const size_t comma = std::min(rest.find(',', begin), rest.size());
    const std::string item = rest.substr(begin, comma - begin);
    const size_t eq = item.find('=');
    if (eq == std::string::npos || eq == 0)
      throw std::invalid_argument("policy '" + spec.name + "': expected key=value, got '" + item +
                                  "'");
    if (!spec.parameters.emplace(item.substr(0, eq), item.substr(eq + 1)).second)
      throw std::invalid_argument("policy '" + spec.name + "': parameter '" + item.substr(0, eq) +
                                  "' given twice");
    begin = comma + 1;
  }
  return spec;
}

std::string PolicySpec::ToString() const {
  std::string s = name;
  char sep = ':';
  for (const auto& [key, value] : parameters) {
    s += sep + key + "=" + value;
    sep = ',';
  }
  return s;
}

long MaxOrdersParameter(const PolicySpec& spec) {
  const auto it = spec.parameters.find("max_orders");
  if (it == spec.parameters.end()) return kDefaultMaxOrders;
  constexpr long kMax = 1'000'000'000'000;
  const std::string& text = it->second;
  long value = 0;
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (text.empty() || error != std::errc() || end != text.data() + text.size() || value < 1 ||
      value > kMax)
    throw std::invalid_argument("policy '" + spec.name + "': max_orders=" + text +
                                ": must be a whole number from 1 to 1000000000000");
  return value;
}

void PolicyRegistry::Add(PolicyEntry entry) {
  if (Find(entry.name)) throw std::invalid_argument("policy '" + entry.name + "' added twice");
  entries_.push_back(std::move(entry));
}

const PolicyEntry* PolicyRegistry::Find(const std::string& name) const {
  for (const PolicyEntry& e : entries_)
    if (e.name == name) return &e;
  return nullptr;
}

std::vector<std::string> PolicyRegistry::Names() const {
  std::vector<std::string> names;
  for (const PolicyEntry& e : entries_) names.push_back(e.name);
  return names;
}

std::optional<std::string> PolicyRegistry::Problem(const PolicySpec& spec) const {
  auto list = [](const auto& items) {
    std::string s;
    for (const auto& i : items) s += (s.empty() ? "" : ", ") + i;
    return s.empty() ? std::string("none") : s;
  };
  const PolicyEntry* e = Find(spec.name);
  if (!e) return "unknown policy '" + spec.name + "' (known: " + list(Names()) + ")";
  for (const auto& [key, value] : spec.parameters)
    if (!e->parameters.count(key)) {
      std::vector<std::string> known;
      for (const auto& [k, d] : e->parameters) known.push_back(k);
      return "policy '" + spec.name + "' takes no parameter '" + key +
             "' (it takes: " + list(known) + ")";
    }
  return std::nullopt;
}

std::unique_ptr<PrecedencePolicy> PolicyRegistry::Make(const PolicySpec& spec,
                                                       const PolicyContext& context) const {
  if (auto why = Problem(spec)) throw std::invalid_argument(*why);
  const PolicyEntry& e = *Find(spec.name);
  if (!e.make)
    throw std::invalid_argument("policy '" + spec.name +
                                "' decides crossing orders by optimization, not by indices");
  return e.make(spec, context);
}

std::unique_ptr<CoordinationStrategy> PolicyRegistry::MakeStrategy(
    const PolicySpec& spec, const PolicyContext& context) const {
  if (auto why = Problem(spec)) throw std::invalid_argument(*why);
  const PolicyEntry& e = *Find(spec.name);
  if (e.make_strategy) return e.make_strategy(spec, context);
  return std::make_unique<PrecedenceOrderStrategy>(Make(spec, context));
}

std::unique_ptr<PrecedencePolicy> MakePolicy(const std::string& spec, uint64_t seed) {
  return BuiltinPolicies().Make(PolicySpec::Parse(spec), {seed, {}});
}

std::unique_ptr<CoordinationStrategy> MakeStrategy(const std::string& spec, uint64_t seed) {
  return BuiltinPolicies().MakeStrategy(PolicySpec::Parse(spec), {seed, {}});
}

}  // namespace intman
