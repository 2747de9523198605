#pragma once
// One run's configuration: what the options of `intman run` give, filled by
// the command line or by a library caller (compare, optgap, training, tests),
// checked in one place (Validate) and turned into a prepared run by PrepareRun
// (run/prepared_run.hpp). RunSpec (run/run_spec.hpp) is derived from it: the
// run loop's own settings, not filled by hand.
#include <csignal>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "scenario/scenario.hpp"

namespace intman {

class WorldRegistry;

// The values of the worlds' options (world_registry.hpp: WorldOption), by name
// without the dashes.
struct WorldOptionValues {
  std::map<std::string, std::string> text;  // "traci" -> "localhost:8813"
  std::map<std::string, double> number;     // "traci-wait" -> 60
  std::set<std::string> flags;              // "gui"
  std::vector<std::string> args;            // after "--": for the world verbatim
  std::string Text(const std::string& name) const;
  double Number(const std::string& name, double otherwise) const;
  bool Flag(const std::string& name) const { return flags.count(name) > 0; }
  // Given: a non-empty text, a set flag; "" asks for the arguments after "--".
  // (A number always has a value, its default when not given.)
  bool Given(const std::string& name) const;
};

// The scenario's values a run replaces (--policy, --rate, ...); unset: the
// scenario's own.
struct ScenarioOverrides {
  std::optional<std::string> policy;
  std::optional<double> rate;
  std::string lane_rates;           // "1=0.1,2=0.2"
  std::optional<std::string> seed;  // parsed strictly (CLI11 wraps "-1" around)
  std::optional<double> duration_s, warmup_s, plan_step_s, sim_step_s, horizon_s;
  bool fault_tolerant = false;  // --fault-tolerant: the scenario's fault_tolerant = true
  std::string network;  // --network: a .net.xml (relative to the working directory) or @NAME
  // --coordination-offsets: in_phase, staggered or JUNCTION=s,... (timing.coordination_offsets)
  std::string coordination_offsets;
  bool any() const;
};

struct RunConfig {
  std::string scenario = "default";  // --scenario: preset, TOML file or scenario directory
  ScenarioOverrides overrides;
  std::string world = "sumo";  // --backend: a world of the registry
  WorldOptionValues world_options;
  std::string solver = "ipm";             // --solver (TrajectorySolverNames)
  std::string fallback_solver = "ipopt";  // --fallback-solver: a solver, or none
  std::string save_problems = "none";     // --save-problems: none, failed, slow, all
  bool show_progress = false;             // progress lines on stderr (not --quiet)
  // The option by which a caller replaced the scenario's rates itself
  // (compare's --rates): refused, as --rate is, when the robots come from a
  // route file. Empty: the overrides say.
  std::string rates_option;
  std::string out;    // --out: the run directory (empty: runs/NAME-POLICY-seedSEED)
  std::string video;  // --video: render the run to this file afterwards (empty: no)
  // --faults: a TOML file of [[faults]], injected after the scenario's
  // (scenario/fault_spec.hpp); empty: none.
  std::string faults_file;
  // Set (to the signal's number) by a signal handler to stop the run between
  // steps (RunSpec::interrupted).
  const volatile std::sig_atomic_t* interrupted = nullptr;

  // The option that replaced the scenario's rates ("--rate", "--lane-rates",
  // rates_option), or "".
  std::string RatesOption() const;
  // Throws InputError naming the option for every bad value: a solver, a
  // fallback solver or a --save-problems that is not one, an unknown world, a
  // world's option with a bad value or given to another world.
  void Validate(const WorldRegistry& worlds) const;
};

// The scenario of `config`: loaded (config.scenario), the overrides applied,
// validated. Throws InputError naming the option or scenario key.
ScenarioConfig LoadRunScenario(const RunConfig& config);
// `scenario` with the overrides applied and validated.
ScenarioConfig ApplyOverrides(ScenarioConfig scenario, const ScenarioOverrides& overrides);

// "1=0.1,2=0.2" -> {1: 0.1, 2: 0.2}; InputError naming --lane-rates.
std::map<int, double> ParseLaneRates(const std::string& text);
// "7" -> 7; anything but a decimal integer in [0, 2^64 - 1] is refused naming --seed.
uint64_t ParseSeed(const std::string& text);

}  // namespace intman
