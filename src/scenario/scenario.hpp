#pragma once
// Scenario configuration (docs/design.md §3.3, §11.1; paper §V.A.1 and Table 3): the
// traffic demand, the robots' parameters, the time steps and horizons, and the
// run's seed and policy. Plain structs with the paper's defaults, checked by
// Validate(); loaded from a TOML file by LoadScenario and echoed into run
// outputs by ScenarioToJson / ScenarioToToml. The key layout is described in
// scenarios/README.md; every key is the field's name, tables are the structs.
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "scenario/fault_spec.hpp"

namespace intman {

// How the average arrival rate λ_l(t) [robots/lane/s] depends on the lane and
// on time (paper §V.A.1).
enum class TrafficMode {
  kHomogeneous,        // "homogeneous": λ_l(t) = rate_per_lane on every lane
  kHeterogeneous,      // "heterogeneous": λ_l(t) = lane_rates[l], constant in time
  kBurst,              // "burst": every period_s, high_rate for high_duration_s, then low_rate
  kRandomTimeVarying,  // "random": every resample_period_s, each lane draws its rate from
                       // rate_choices uniformly and independently
};
std::string_view to_string(TrafficMode mode);
// Throws InputError listing the accepted names for anything else.
TrafficMode ParseTrafficMode(std::string_view text);
std::optional<TrafficMode> TryParseTrafficMode(std::string_view text);

// Whether robots differ in priority and speed bound (paper §V.A.1).
enum class ParameterMode {
  kHomogeneous,    // "homogeneous": r_i = 1, vmax_i = vmax_mps
  kHeterogeneous,  // "heterogeneous": r_i drawn from priorities, vmax_i from lane_vmax_mps
};
std::string_view to_string(ParameterMode mode);
ParameterMode ParseParameterMode(std::string_view text);  // throws InputError
std::optional<ParameterMode> TryParseParameterMode(std::string_view text);

// Burst-mode time-varying traffic: the same on every lane, high rate first.
struct BurstConfig {
  double high_rate = 0.15;        // rate during the burst [robots/lane/s]
  double low_rate = 0.05;         // rate for the rest of the period [robots/lane/s]
  double period_s = 30.0;         // burst period [s]
  double high_duration_s = 10.0;  // burst length at the start of each period [s], <= period_s

  bool operator==(const BurstConfig&) const = default;
};

// Random time-varying traffic: piecewise-constant rates, resampled per lane.
struct RandomRateConfig {
  // candidate rates, drawn uniformly [robots/lane/s]
  std::vector<double> rate_choices = {0.05, 0.06, 0.07, 0.08, 0.09, 0.10,
                                      0.11, 0.12, 0.13, 0.14, 0.15};
  double resample_period_s = 100.0;  // a lane keeps its rate this long [s]

  bool operator==(const RandomRateConfig&) const = default;
};

struct TrafficConfig {
  TrafficMode mode = TrafficMode::kHomogeneous;
  // Homogeneous static traffic: rate on every lane [robots/lane/s]. Also the
  // rate of lanes that lane_rates does not list in heterogeneous mode.
  double rate_per_lane = 0.15;
  // The rate set of a sweep (Table 3), e.g. {0.11, ..., 0.2} [robots/lane/s].
  // Informational for a single run: the run uses rate_per_lane; a sweep runs
  // once per entry with rate_per_lane set to it. Empty: no sweep set.
  std::vector<double> rates;
  // Heterogeneous static traffic: lane id -> rate [robots/lane/s] (paper defaults).
  std::map<int, double> lane_rates = {{1, 0.13}, {2, 0.18}, {3, 0.08}, {4, 0.15},
                                      {5, 0.19}, {6, 0.09}, {7, 0.05}, {8, 0.16}};
  BurstConfig burst;
  RandomRateConfig random;
  // On a network of several junctions: SUMO edge id -> rate on each lane of
  // that edge where robots enter the network, in place of what the mode gives
  // it [robots/lane/s] (a hot-spot aisle; homogeneous or heterogeneous mode).
  std::map<std::string, double> entry_rates;

  bool operator==(const TrafficConfig&) const = default;
};

struct RobotConfig {
  double length_m = 0.75;  // L_i [m]
  // Body width [m]: SUMO's vehicle width and the footprint the checker poses.
  // 5 mm narrower per side than the paper's 0.7 m lanes: a robot exactly as
  // wide as its lane cannot take the warehouse's chord turns without a rear
  // corner leaving the lane by 1.8 mm (src/network/footprint_clearance.hpp).
  double width_m = 0.69;
  // b of paper §VI: the bound on a robot's position tracking error [m]. Every
  // constraint plans with L̂ = L + 2b: the conflict zones are padded by b at
  // entry and exit and (6) keeps 2b more (NetworkCache::Get).
  double tracking_error_bound_m = 0.0;
  double umin_mps2 = -2.0;  // braking bound, < 0 [m/s^2]
  double umax_mps2 = 2.0;   // acceleration bound, > 0 [m/s^2]
  double vmax_mps = 1.5;    // speed bound; with heterogeneous parameters, of lanes
                            // that lane_vmax_mps does not list [m/s]
  // Heterogeneous parameters: lane id -> speed bound [m/s] (paper defaults).
  std::map<int, double> lane_vmax_mps = {{1, 1.5}, {2, 1.0}, {3, 1.0}, {4, 1.5},
                                         {5, 1.5}, {6, 1.0}, {7, 1.0}, {8, 1.5}};
  // Heterogeneous parameters: priority r_i drawn from priorities with
  // priority_probabilities (same size, sum 1).
  std::vector<double> priorities = {1.0, 2.0, 4.0, 5.0};
  std::vector<double> priority_probabilities = {0.5, 0.3, 0.15, 0.05};

  bool operator==(const RobotConfig&) const = default;
};

// When each junction of a network coordinates (docs/design.md §18.2): every
// junction at kT_c (in_phase), junction i of the network at (i mod T_c/h) h +
// kT_c (staggered), or the junctions named at their offsets [s] and the rest
// at 0 (by_junction: timing.coordination_offsets = { JUNCTION = s, ... }).
struct CoordinationOffsets {
  std::string mode = "in_phase";  // in_phase, staggered or by_junction
  std::map<std::string, double> by_junction_s;

  bool operator==(const CoordinationOffsets&) const = default;
};

struct TimingConfig {
  double plan_step_s = 1.0;                  // h: plan discretization [s]
  double sim_step_s = 0.1;                   // simulation step [s]; must divide h
  double coordination_period_s = 6.0;        // T_c [s]; a multiple of h
  double horizon_s = 60.0;                   // T_h: coordinated-phase horizon [s]; a multiple of
                                             // h, >= T_c
  double reward_horizon_s = 30.0;            // T_r: reward look-ahead (eq. 14) [s]
  double duration_s = 300.0;                 // arrival window: tentative times in [0, duration) [s]
  double warmup_s = 90.0;                    // robots arriving before this are not counted [s]
  double drain_limit_s = 600.0;              // the run may continue this long after the window
                                             // so that counted robots finish crossing [s]
  CoordinationOffsets coordination_offsets;  // a network's, per junction

  bool operator==(const TimingConfig&) const = default;
};

// The largest (and smallest) values a scenario may ask for: beyond them a
// run is not a run this program can do in memory and time on one machine, and
// Validate() refuses it in one line before any work starts (scenarios/README.md
// "Bounds"). GenerateStream also bounds the expected number of robots.
namespace limits {
inline constexpr double kMaxDurationS = 86400.0;         // arrival window, drain limit [s]
inline constexpr double kMinSimStepS = 1e-3;             // SUMO's time resolution [s]
inline constexpr double kMaxPlanStepS = 60.0;            // h [s]
inline constexpr double kMaxHorizonS = 3600.0;           // T_h, T_r, T_c [s]
inline constexpr double kMaxPlanSteps = 10000.0;         // T_h / h: the size of one problem
inline constexpr double kMaxSimulationSteps = 2e7;       // (duration + drain) / sim step
inline constexpr double kMaxRatePerLane = 10.0;          // [robots/lane/s]
inline constexpr double kMaxExpectedRobots = 200000.0;   // Σ_l λ_l · duration
inline constexpr double kMaxSpeedMps = 100.0;            // vmax [m/s]
inline constexpr double kMaxAccelerationMps2 = 100.0;    // |umin|, umax [m/s^2]
inline constexpr double kMaxRobotLengthM = 100.0;        // L [m]
inline constexpr double kMaxRobotWidthM = 20.0;          // [m]
inline constexpr double kMaxTrackingErrorBoundM = 10.0;  // b [m]
inline constexpr double kMaxPriority = 1e6;              // r_i
}  // namespace limits

// Network token for the paper's warehouse intersection built from
// sumo_net/warehouse. Any network value starting with '@' names a built-in
// network (sumo_net/NAME) and is kept verbatim; others are file paths.
inline constexpr std::string_view kWarehouseNetwork = "@warehouse";
bool IsBuiltinNetwork(std::string_view network);

struct ScenarioConfig {
  std::string name = "default";
  std::string description;
  // SUMO .net.xml path (resolved against the scenario file's directory when
  // loaded) or a built-in token such as "@warehouse".
  std::string network = std::string(kWarehouseNetwork);
  // A SUMO .rou.xml holding the robots as explicit vehicles (resolved against
  // the scenario file's directory when loaded, like network). Empty: the
  // stream is generated from `traffic` and `seed` (GenerateStream).
  std::string routes;
  TrafficConfig traffic;
  RobotConfig robots;
  ParameterMode parameter_mode = ParameterMode::kHomogeneous;
  TimingConfig timing;
  uint64_t seed = 1;           // demand seed (GenerateStream); sweeps derive their own
  std::string policy = "ttr";  // precedence policy name (docs/design.md §7)
  // The learned policy (cml, cmlcen) this scenario runs when its policy names
  // no file= (resolved against the scenario file's directory when loaded);
  // empty: none.
  std::string policy_file;
  bool rear_end_check = true;  // check rear-end safety (6) at every simulation step
  // Plans keep the margins that make a stall or a lag of any robot safe
  // (docs/design.md §17.4); the paper's plans when false.
  bool fault_tolerant = false;
  // The faults injected into the run ([[faults]], fault_seed; docs/design.md §17);
  // empty: none, and the run is as without them.
  FaultList faults;

  // The file this came from, for error messages; empty if built in code.
  // Not part of the scenario's value (operator== ignores it).
  std::string source_path;

  // All value checks; throws InputError "SOURCE: field: problem" (SOURCE is
  // source_path, or "scenario" when empty). Call again after overriding fields.
  void Validate() const;

  // The speed bound of a robot on `lane` under this scenario's parameter mode [m/s].
  double VmaxForLane(int lane) const;

  bool operator==(const ScenarioConfig& other) const;
};

// Parses and validates a scenario TOML file. Keys absent from the file keep
// their defaults; unknown keys, wrong types and invalid values throw
// InputError naming the file, the key (dotted, e.g. timing.plan_step_s) and
// the line; malformed TOML names the file, line and column.
ScenarioConfig LoadScenario(const std::string& path);
// Same, from TOML text; `source` names it in messages and relative network
// paths resolve against `base_dir` (unchanged when empty).
ScenarioConfig ParseScenario(std::string_view toml_text, const std::string& source,
                             const std::string& base_dir = "");

// One `--set KEY=VALUE` override of a scenario: KEY is a dotted key of the
// scenario file (e.g. "timing.plan_step_s", "traffic.lane_rates.3"), VALUE a
// TOML value; a VALUE that is not valid TOML and does not start with a quote
// or bracket is taken as a string, so that traffic.mode=burst works.
struct ScenarioOverride {
  std::string key;
  std::string value;
};
// `base` with `overrides` applied in order, read and checked exactly as a
// scenario file is (unknown keys, wrong types and invalid values are errors
// naming the key). Errors are InputError "SOURCE with --set K=V, ...: key:
// problem" (no line: the text they would point into is generated). A
// relative network or routes path given in an override is kept as given, so
// it is taken from the current directory.
ScenarioConfig ApplyOverrides(const ScenarioConfig& base,
                              const std::vector<ScenarioOverride>& overrides);

// The effective scenario, every field included (source_path excepted).
nlohmann::json ScenarioToJson(const ScenarioConfig& config);
// The same as TOML text that LoadScenario reads back to an equal scenario.
std::string ScenarioToToml(const ScenarioConfig& config);

}  // namespace intman
