#pragma once
// Every crossing-order policy by name (docs/design.md §7.5): what it is, what it needs,
// and how to make one from a spec such as "random" or "cml:file=sim2.policy".
// The command line (run, `intman policies`, compare, optgap), the scenario
// loader and the tests read the list from here; a tools script that remakes a
// data set keeps the fixed list that set was made with.
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "intman/coordination_strategy.hpp"
#include "intman/precedence_policy.hpp"

namespace intman {

// The policy of a callable named by a dotted path ("python:MODULE.FUNCTION"),
// whose entry the composition root adds (AddBuiltinPolicy): its first item
// is the path itself, kept as the parameter "callable".
inline constexpr char kPathPolicyName[] = "python";
inline constexpr char kPathPolicyParameter[] = "callable";

// A policy named with its parameters: "name" or "name:key=value,key=value";
// "python:PATH[,key=value...]" too.
struct PolicySpec {
  std::string name;
  std::map<std::string, std::string> parameters;
  // Throws std::invalid_argument on a malformed spec (an empty name, a
  // parameter without '=' but python's path, a parameter given twice).
  static PolicySpec Parse(const std::string& text);
  std::string ToString() const;  // back to the text form (python's path first)
};

// What a run gives the policies: the stream's seed (random's order). Those that
// solve problems of their own (ocp, bestseq, combined) get the sequential
// optimizer, and its solvers, in CoordinationStrategy::Decide.
struct PolicyContext {
  uint64_t seed = 0;
  // The scenario's policy file (its policy_file), for a learned policy named
  // without file=; empty when it names none.
  std::string policy_file;
  // The general policy of the junction features (docs/design.md §8.6), which
  // cml runs when neither file= nor the scenario names a file; empty: none.
  std::string general_policy_file{};
};

struct PolicyEntry {
  std::string name;
  std::string description;  // one line, for --help and `intman policies`
  // A learned policy: its file, from file= or the scenario (or, with
  // runs_general_policy, the general policy when neither names one).
  bool needs_file = false;
  // A shared learned policy: with no file from either, it runs the general
  // policy (PolicyContext::general_policy_file).
  bool runs_general_policy = false;
  // The named parameters it takes, each with a one-line description.
  std::map<std::string, std::string> parameters;
  // A policy of precedence indices (the heuristics, a learned policy) has
  // `make`; one that searches or optimizes over V_p (ocp, bestseq, combined)
  // decides with the sequential optimizer's help and has `make_strategy` only.
  std::function<std::unique_ptr<PrecedencePolicy>(const PolicySpec&, const PolicyContext&)> make;
  std::function<std::unique_ptr<CoordinationStrategy>(const PolicySpec&, const PolicyContext&)>
      make_strategy;
  // Its policies live in this process (a Python callable): a comparison
  // runs its streams here, not in forked workers.
  bool in_process = false;
};

class PolicyRegistry {
 public:
  // Throws std::invalid_argument when the name is taken.
  void Add(PolicyEntry entry);
  const PolicyEntry* Find(const std::string& name) const;
  const std::vector<PolicyEntry>& entries() const { return entries_; }
  std::vector<std::string> Names() const;
  // Why `spec` names no policy of this registry (unknown name or parameter),
  // in one line; nullopt when it does.
  std::optional<std::string> Problem(const PolicySpec& spec) const;
  // The policy of `spec`; throws std::invalid_argument with Problem()'s
  // message, or the policy's own for a bad parameter value or file.
  // Only for policies of precedence indices (throws for the others).
  std::unique_ptr<PrecedencePolicy> Make(const PolicySpec& spec,
                                         const PolicyContext& context) const;
  // Any policy as the controller's coordination strategy: a policy of
  // indices in Algorithm 2's order, or the strategy itself.
  std::unique_ptr<CoordinationStrategy> MakeStrategy(const PolicySpec& spec,
                                                     const PolicyContext& context) const;

 private:
  std::vector<PolicyEntry> entries_;
};

// max_orders of the crossing-order searches (bestseq, combined): the orders a
// coordinated phase tries at most, a whole number from 1 to 10^12 in decimal
// digits; kDefaultMaxOrders when `spec` does not give it. Throws
// std::invalid_argument "policy 'NAME': max_orders=VALUE: must be ...".
inline constexpr long kDefaultMaxOrders = 5000;
long MaxOrdersParameter(const PolicySpec& spec);

// The registry of every policy this build has (policy_registry.cpp), and
// the entries the composition root added after them.
PolicyRegistry BuiltinPolicies();
// The one plug-in point for policies whose code the controller does not
// link (docs/design.md §7.5): the program (src/cli/main.cpp) or the Python
// module adds the entry "python" once at start-up, before any
// BuiltinPolicies(); an entry of the same name replaces the earlier one.
void AddBuiltinPolicy(PolicyEntry entry);

// BuiltinPolicies().Make(PolicySpec::Parse(spec), {seed}).
std::unique_ptr<PrecedencePolicy> MakePolicy(const std::string& spec, uint64_t seed = 0);
// BuiltinPolicies().MakeStrategy(PolicySpec::Parse(spec), {seed}).
std::unique_ptr<CoordinationStrategy> MakeStrategy(const std::string& spec, uint64_t seed = 0);

}  // namespace intman
