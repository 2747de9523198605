#include "run/run_config.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <charconv>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "intman/trajectory_solver.hpp"
#include "run/world_registry.hpp"
#include "scenario/baseline_policies.hpp"
#include "util/data_paths.hpp"
#include "util/input_error.hpp"

namespace intman {

std::string WorldOptionValues::Text(const std::string& name) const {
  const auto it = text.find(name);
  return it == text.end() ? std::string() : it->second;
}

double WorldOptionValues::Number(const std::string& name, double otherwise) const {
  const auto it = number.find(name);
  return it == number.end() ? otherwise : it->second;
}

bool WorldOptionValues::Given(const std::string& name) const {
  if (name.empty()) return !args.empty();
  return !Text(name).empty() || Flag(name);
}

bool ScenarioOverrides::any() const {
  return fault_tolerant || policy || rate || !lane_rates.empty() || seed || duration_s ||
         warmup_s || plan_step_s || sim_step_s || horizon_s || !network.empty() ||
         !coordination_offsets.empty();
}

std::string RunConfig::RatesOption() const {
  if (!rates_option.empty()) return rates_option;
  if (!overrides.lane_rates.empty()) return "--lane-rates";
  return overrides.rate ? "--rate" : "";
}

namespace {

void CheckMember(const std::string& option, const std::string& value,
                 const std::vector<std::string>& known, const char* what) {
  if (std::find(known.begin(), known.end(), value) == known.end())
    throw InputError(fmt::format("{}: unknown {} '{}' (known: {})", option, what, value,
                                 fmt::join(known, ", ")));
}

// An option given to a world that does not take it: named with the world
// that does ("--traci: only with --backend sumo").
void RefuseForeignOptions(const RunConfig& config, const WorldRegistry& worlds,
                          const WorldEntry& chosen) {
  const auto takes = [&](const std::string& name) {
    if (name.empty()) return !chosen.args_label.empty();
    return std::any_of(chosen.options.begin(), chosen.options.end(),
                       [&](const WorldOption& o) { return o.name == name; });
  };
  for (const WorldEntry& e : worlds.entries()) {
    std::vector<std::string> names;
    for (const WorldOption& o : e.options) names.push_back(o.name);
    if (!e.args_label.empty()) names.emplace_back();
    for (const std::string& name : names)
      if (config.world_options.Given(name) && !takes(name))
        throw InputError(fmt::format("--{}: only with --backend {}",
                                     name.empty() ? e.args_label : name, e.name));
  }
}

}  // namespace

void RunConfig::Validate(const WorldRegistry& worlds) const {
  const std::vector<std::string> solvers = TrajectorySolverNames();
  CheckMember("--solver", solver, solvers, "solver");
  std::vector<std::string> fallbacks = solvers;
  fallbacks.emplace_back("none");
  CheckMember("--fallback-solver", fallback_solver, fallbacks, "solver");
  CheckMember("--save-problems", save_problems, {"none", "failed", "slow", "all"}, "value");
  for (const WorldEntry& e : worlds.entries())
    if (e.check_options) e.check_options(world_options);
  const WorldEntry* chosen = worlds.Find(world);
  if (!chosen)
    throw InputError(fmt::format("--backend: unknown backend '{}' (known: {})", world,
                                 fmt::join(worlds.Names(), ", ")));
  RefuseForeignOptions(*this, worlds, *chosen);
}

uint64_t ParseSeed(const std::string& text) {
  uint64_t v = 0;
  const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (text.empty() || ec != std::errc() || ptr != text.data() + text.size())
    throw InputError(fmt::format("--seed: '{}' is not a seed (an integer from 0 to {})", text,
                                 std::numeric_limits<uint64_t>::max()));
  return v;
}

std::map<int, double> ParseLaneRates(const std::string& text) {
  std::map<int, double> rates;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    const auto eq = item.find('=');
    try {
      if (eq == std::string::npos) throw std::invalid_argument("no '='");
      size_t used = 0;
      const int lane = std::stoi(item.substr(0, eq), &used);
      if (used != eq) throw std::invalid_argument("lane");
      const std::string r = item.substr(eq + 1);
      const double rate = std::stod(r, &used);
      if (used != r.size()) throw std::invalid_argument("rate");
      if (!rates.emplace(lane, rate).second)
        throw InputError(fmt::format("--lane-rates: lane {} is given twice", lane));
    } catch (const InputError&) {
      throw;
    } catch (const std::exception&) {
      throw InputError("--lane-rates: expected LANE=RATE[,LANE=RATE...], got '" + item + "'");
    }
  }
  return rates;
}

// --coordination-offsets: "in_phase", "staggered" or JUNCTION=SECONDS,...
CoordinationOffsets ParseCoordinationOffsets(const std::string& text) {
  if (text == "in_phase" || text == "staggered") return {text, {}};
  CoordinationOffsets out{"by_junction", {}};
  if (text.back() == ',')
    throw InputError("--coordination-offsets: expected JUNCTION=SECONDS[,...], got '" + text +
                     "' (a trailing comma)");
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    const auto eq = item.find('=');
    try {
      if (eq == std::string::npos || eq == 0) throw std::invalid_argument("no junction");
      const std::string value = item.substr(eq + 1);
      size_t used = 0;
      const double offset = std::stod(value, &used);
      if (used != value.size()) throw std::invalid_argument("offset");
      if (!out.by_junction_s.emplace(item.substr(0, eq), offset).second)
        throw InputError(
            fmt::format("--coordination-offsets: junction {} is given twice", item.substr(0, eq)));
    } catch (const InputError&) {
      throw;
    } catch (const std::exception&) {
      throw InputError(
          "--coordination-offsets: expected in_phase, staggered or JUNCTION=SECONDS[,...], got '" +
          item + "'");
    }
  }
  if (out.by_junction_s.empty())
    throw InputError("--coordination-offsets: expected in_phase, staggered or JUNCTION=SECONDS");
  return out;
}

ScenarioConfig ApplyOverrides(ScenarioConfig sc, const ScenarioOverrides& o) {
  if (o.policy) {
    if (auto why = PolicyProblem(*o.policy)) throw InputError("--policy: " + *why);
    sc.policy = *o.policy;
  }
  if (o.rate) {
    sc.traffic.mode = TrafficMode::kHomogeneous;
    sc.traffic.rate_per_lane = *o.rate;
  }
  if (!o.lane_rates.empty()) {
    sc.traffic.mode = TrafficMode::kHeterogeneous;
    sc.traffic.lane_rates = ParseLaneRates(o.lane_rates);
  }
  if (o.seed) sc.seed = ParseSeed(*o.seed);
  if (o.duration_s) sc.timing.duration_s = *o.duration_s;
  if (o.warmup_s) sc.timing.warmup_s = *o.warmup_s;
  if (o.plan_step_s) sc.timing.plan_step_s = *o.plan_step_s;
  if (o.sim_step_s) sc.timing.sim_step_s = *o.sim_step_s;
  if (o.horizon_s) sc.timing.horizon_s = *o.horizon_s;
  if (o.fault_tolerant) sc.fault_tolerant = true;
  if (!o.network.empty()) sc.network = o.network;
  if (!o.coordination_offsets.empty())
    sc.timing.coordination_offsets = ParseCoordinationOffsets(o.coordination_offsets);
  if (o.rate && !(*o.rate >= 0))
    throw InputError(fmt::format("--rate: must be a rate >= 0 [robots/lane/s], got {}", *o.rate));
  if (o.any()) sc.source_path += " (with command-line options)";
  sc.Validate();
  return sc;
}

ScenarioConfig LoadRunScenario(const RunConfig& config) {
  ScenarioConfig sc =
      ApplyOverrides(LoadScenario(ResolveScenarioPath(config.scenario)), config.overrides);
  if (!config.faults_file.empty())
    sc.faults = MergeFaults(std::move(sc.faults), LoadFaultFile(config.faults_file));
  return sc;
}

}  // namespace intman
