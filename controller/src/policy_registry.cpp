#include "intman/policy_registry.hpp"

#include <charconv>
#include <mutex>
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

namespace {

// The entries AddBuiltinPolicy added, in order.
std::vector<PolicyEntry>& AddedEntries() {
  static std::vector<PolicyEntry> entries;
  return entries;
}
std::mutex& AddedEntriesMutex() {
  static std::mutex mutex;
  return mutex;
}

}  // namespace

PolicyRegistry BuiltinPolicies() {
  PolicyRegistry r;
  for (auto entry : {FcfsPolicyEntry, CfifoPolicyEntry, TtrPolicyEntry, PdtPolicyEntry,
                     CdtPolicyEntry, OcpPolicyEntry, BestSequencePolicyEntry, CombinedPolicyEntry,
                     RandomPolicyEntry, CmlPolicyEntry, CmlCentralPolicyEntry})
    r.Add(entry());
  const std::lock_guard lock(AddedEntriesMutex());
  for (const PolicyEntry& e : AddedEntries()) r.Add(e);
  return r;
}

void AddBuiltinPolicy(PolicyEntry entry) {
  const std::lock_guard lock(AddedEntriesMutex());
  std::vector<PolicyEntry>& entries = AddedEntries();
  std::erase_if(entries, [&](const PolicyEntry& e) { return e.name == entry.name; });
  entries.push_back(std::move(entry));
}

PolicySpec PolicySpec::Parse(const std::string& text) {
  PolicySpec spec;
  const size_t colon = text.find(':');
  spec.name = text.substr(0, colon);
  if (spec.name.empty()) throw std::invalid_argument("empty policy name in '" + text + "'");
  if (colon == std::string::npos) return spec;
  const std::string rest = text.substr(colon + 1);
  const bool path_policy = spec.name == kPathPolicyName;
  size_t begin = 0;
  while (begin <= rest.size()) {
    const size_t comma = std::min(rest.find(',', begin), rest.size());
    std::string item = rest.substr(begin, comma - begin);
    // python:PATH: the first item without '=' is the path (a dotted name has none).
    if (path_policy && begin == 0 && item.find('=') == std::string::npos) {
      if (item.empty())
        throw std::invalid_argument("policy 'python': expected python:MODULE.FUNCTION, got '" +
                                    text + "'");
      item = std::string(kPathPolicyParameter) + "=" + item;
    }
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
  const auto path = parameters.find(kPathPolicyParameter);
  const bool path_first = name == kPathPolicyName && path != parameters.end();
  if (path_first) {
    s += sep + path->second;
    sep = ',';
  }
  for (const auto& [key, value] : parameters) {
    if (path_first && key == kPathPolicyParameter) continue;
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
