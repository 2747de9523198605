#include "scenario/scenario.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <unordered_map>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <toml++/toml.h>
#include <nlohmann/json.hpp>

#include "intman/policy_registry.hpp"
#include "scenario/baseline_policies.hpp"
#include "scenario/fault_toml.hpp"
#include "util/input_error.hpp"

namespace intman {

// --- enums -----------------------------------------------------------------

std::string_view to_string(TrafficMode mode) {
  switch (mode) {
    case TrafficMode::kHomogeneous:
      return "homogeneous";
    case TrafficMode::kHeterogeneous:
      return "heterogeneous";
    case TrafficMode::kBurst:
      return "burst";
    case TrafficMode::kRandomTimeVarying:
      return "random";
  }
  return "?";
}

std::optional<TrafficMode> TryParseTrafficMode(std::string_view text) {
  for (auto mode : {TrafficMode::kHomogeneous, TrafficMode::kHeterogeneous, TrafficMode::kBurst,
                    TrafficMode::kRandomTimeVarying}) {
    if (text == to_string(mode)) return mode;
  }
  return std::nullopt;
}

TrafficMode ParseTrafficMode(std::string_view text) {
  if (auto mode = TryParseTrafficMode(text)) return *mode;
  throw InputError(fmt::format(
      "unknown traffic mode '{}' (expected homogeneous, heterogeneous, burst or random)", text));
}

std::string_view to_string(ParameterMode mode) {
  switch (mode) {
    case ParameterMode::kHomogeneous:
      return "homogeneous";
    case ParameterMode::kHeterogeneous:
      return "heterogeneous";
  }
  return "?";
}

std::optional<ParameterMode> TryParseParameterMode(std::string_view text) {
  for (auto mode : {ParameterMode::kHomogeneous, ParameterMode::kHeterogeneous}) {
    if (text == to_string(mode)) return mode;
  }
  return std::nullopt;
}

ParameterMode ParseParameterMode(std::string_view text) {
  if (auto mode = TryParseParameterMode(text)) return *mode;
  throw InputError(
      fmt::format("unknown parameter mode '{}' (expected homogeneous or heterogeneous)", text));
}

bool IsBuiltinNetwork(std::string_view network) {
  return !network.empty() && network.front() == '@';
}

// --- value checks ----------------------------------------------------------

namespace {

struct FieldError {
  std::string field;    // dotted key, e.g. "timing.plan_step_s"
  std::string problem;  // e.g. "must be > 0, got -1"
};

// True iff a / b is a positive integer, to 1e-9 on the ratio.
bool IsPositiveMultiple(double a, double b) {
  const double ratio = a / b;
  const double nearest = std::round(ratio);
  return nearest >= 1.0 && std::abs(ratio - nearest) <= 1e-9;
}

std::string Num(double v) { return fmt::format("{}", v); }
std::string Unit(std::string_view unit) { return unit.empty() ? "" : " " + std::string(unit); }

class Checker {
 public:
  std::optional<FieldError> error;

  void Fail(std::string field, std::string problem) {
    if (!error) error = FieldError{std::move(field), std::move(problem)};
  }
  void Positive(const std::string& field, double v) {
    if (!std::isfinite(v) || !(v > 0)) Fail(field, "must be a finite number > 0, got " + Num(v));
  }
  void NonNegative(const std::string& field, double v) {
    if (!std::isfinite(v) || !(v >= 0)) Fail(field, "must be a finite number >= 0, got " + Num(v));
  }
  void Negative(const std::string& field, double v) {
    if (!std::isfinite(v) || !(v < 0)) Fail(field, "must be a finite number < 0, got " + Num(v));
  }
  // v <= max (after the checks above; NaN fails those): the documented bound.
  void AtMost(const std::string& field, double v, double max, std::string_view unit) {
    if (v > max) Fail(field, fmt::format("must be at most {}{}, got {}", max, Unit(unit), Num(v)));
  }
  void AtLeast(const std::string& field, double v, double min, std::string_view unit) {
    if (v < min) Fail(field, fmt::format("must be at least {}{}, got {}", min, Unit(unit), Num(v)));
  }
  void LaneMap(const std::string& field, const std::map<int, double>& m, bool strictly_positive,
               double max, std::string_view unit) {
    for (const auto& [lane, v] : m) {
      const std::string f = fmt::format("{}.{}", field, lane);
      if (lane <= 0) Fail(f, fmt::format("lane id must be a positive integer, got {}", lane));
      strictly_positive ? Positive(f, v) : NonNegative(f, v);
      AtMost(f, v, max, unit);
    }
  }
  void Rate(const std::string& field, double v) {
    NonNegative(field, v);
    AtMost(field, v, limits::kMaxRatePerLane, "robots/lane/s");
  }
  void Duration(const std::string& field, double v, bool positive) {
    positive ? Positive(field, v) : NonNegative(field, v);
    AtMost(field, v, limits::kMaxDurationS, "s");
  }
};

// The scenario's names and policy.
void CheckNames(Checker& k, const ScenarioConfig& c) {
  if (c.name.empty()) k.Fail("name", "must not be empty");
  if (c.network.empty()) k.Fail("network", "must not be empty");
  if (c.policy.empty()) {
    k.Fail("policy", "must not be empty");
  } else if (auto why = PolicyProblem(c.policy)) {
    k.Fail("policy", *why);
  }
}

// Rates and the traffic modes' periods.
void CheckTraffic(Checker& k, const TrafficConfig& t) {
  k.Rate("traffic.rate_per_lane", t.rate_per_lane);
  for (size_t i = 0; i < t.rates.size(); ++i)
    k.Rate(fmt::format("traffic.rates[{}]", i), t.rates[i]);
  k.LaneMap("traffic.lane_rates", t.lane_rates, /*strictly_positive=*/false,
            limits::kMaxRatePerLane, "robots/lane/s");
  for (const auto& [edge, rate] : t.entry_rates) k.Rate("traffic.entry_rates." + edge, rate);
  if (!t.entry_rates.empty() && t.mode != TrafficMode::kHomogeneous &&
      t.mode != TrafficMode::kHeterogeneous)
    k.Fail("traffic.entry_rates",
           "only with traffic.mode = \"homogeneous\" or \"heterogeneous\" (constant rates)");
  k.Rate("traffic.burst.high_rate", t.burst.high_rate);
  k.Rate("traffic.burst.low_rate", t.burst.low_rate);
  k.Duration("traffic.burst.period_s", t.burst.period_s, /*positive=*/true);
  k.NonNegative("traffic.burst.high_duration_s", t.burst.high_duration_s);
  if (t.burst.high_duration_s > t.burst.period_s)
    k.Fail("traffic.burst.high_duration_s",
           fmt::format("must be <= traffic.burst.period_s = {}, got {}", t.burst.period_s,
                       t.burst.high_duration_s));
  if (t.random.rate_choices.empty()) k.Fail("traffic.random.rate_choices", "must not be empty");
  for (size_t i = 0; i < t.random.rate_choices.size(); ++i)
    k.Rate(fmt::format("traffic.random.rate_choices[{}]", i), t.random.rate_choices[i]);
  k.Duration("traffic.random.resample_period_s", t.random.resample_period_s, /*positive=*/true);
}

// The robots' size, bounds (3) and priorities.
void CheckRobots(Checker& k, const RobotConfig& r) {
  k.Positive("robots.length_m", r.length_m);
  k.AtMost("robots.length_m", r.length_m, limits::kMaxRobotLengthM, "m");
  k.Positive("robots.width_m", r.width_m);
  k.AtMost("robots.width_m", r.width_m, limits::kMaxRobotWidthM, "m");
  k.NonNegative("robots.tracking_error_bound_m", r.tracking_error_bound_m);
  k.AtMost("robots.tracking_error_bound_m", r.tracking_error_bound_m,
           limits::kMaxTrackingErrorBoundM, "m");
  k.Negative("robots.umin_mps2", r.umin_mps2);
  k.AtLeast("robots.umin_mps2", r.umin_mps2, -limits::kMaxAccelerationMps2, "m/s^2");
  k.Positive("robots.umax_mps2", r.umax_mps2);
  k.AtMost("robots.umax_mps2", r.umax_mps2, limits::kMaxAccelerationMps2, "m/s^2");
  k.Positive("robots.vmax_mps", r.vmax_mps);
  k.AtMost("robots.vmax_mps", r.vmax_mps, limits::kMaxSpeedMps, "m/s");
  k.LaneMap("robots.lane_vmax_mps", r.lane_vmax_mps, /*strictly_positive=*/true,
            limits::kMaxSpeedMps, "m/s");
  if (r.priorities.empty()) k.Fail("robots.priorities", "must not be empty");
  for (size_t i = 0; i < r.priorities.size(); ++i) {
    k.Positive(fmt::format("robots.priorities[{}]", i), r.priorities[i]);
    k.AtMost(fmt::format("robots.priorities[{}]", i), r.priorities[i], limits::kMaxPriority, "");
  }
  if (r.priority_probabilities.size() != r.priorities.size())
    k.Fail("robots.priority_probabilities",
           fmt::format("must have as many entries as robots.priorities ({}), got {}",
                       r.priorities.size(), r.priority_probabilities.size()));
  double sum = 0.0;
  for (size_t i = 0; i < r.priority_probabilities.size(); ++i) {
    k.NonNegative(fmt::format("robots.priority_probabilities[{}]", i), r.priority_probabilities[i]);
    sum += r.priority_probabilities[i];
  }
  if (!k.error && std::abs(sum - 1.0) > 1e-6)
    k.Fail("robots.priority_probabilities", fmt::format("must sum to 1, got {}", sum));
}

// Each step, period and duration on its own.
void CheckTimingBounds(Checker& k, const TimingConfig& m) {
  k.Positive("timing.plan_step_s", m.plan_step_s);
  k.AtMost("timing.plan_step_s", m.plan_step_s, limits::kMaxPlanStepS, "s");
  k.Positive("timing.sim_step_s", m.sim_step_s);
  k.AtLeast("timing.sim_step_s", m.sim_step_s, limits::kMinSimStepS, "s");
  k.Positive("timing.coordination_period_s", m.coordination_period_s);
  k.AtMost("timing.coordination_period_s", m.coordination_period_s, limits::kMaxHorizonS, "s");
  k.Positive("timing.horizon_s", m.horizon_s);
  k.AtMost("timing.horizon_s", m.horizon_s, limits::kMaxHorizonS, "s");
  k.Positive("timing.reward_horizon_s", m.reward_horizon_s);
  k.AtMost("timing.reward_horizon_s", m.reward_horizon_s, limits::kMaxHorizonS, "s");
  k.Duration("timing.duration_s", m.duration_s, /*positive=*/true);
  k.NonNegative("timing.warmup_s", m.warmup_s);
  k.Duration("timing.drain_limit_s", m.drain_limit_s, /*positive=*/false);
}

// The steps against each other (they are positive by now).
void CheckTimingRatios(Checker& k, const TimingConfig& m) {
  if (m.sim_step_s > m.plan_step_s * (1 + 1e-9) || !IsPositiveMultiple(m.plan_step_s, m.sim_step_s))
    k.Fail("timing.sim_step_s",
           fmt::format("must divide timing.plan_step_s = {} (a whole number of simulation steps "
                       "per plan step), got {}",
                       m.plan_step_s, m.sim_step_s));
  if (!IsPositiveMultiple(m.coordination_period_s, m.plan_step_s))
    k.Fail("timing.plan_step_s",
           fmt::format("must divide timing.coordination_period_s = {}, got {}",
                       m.coordination_period_s, m.plan_step_s));
  if (!IsPositiveMultiple(m.horizon_s, m.plan_step_s))
    k.Fail("timing.horizon_s", fmt::format("must be a multiple of timing.plan_step_s = {}, got {}",
                                           m.plan_step_s, m.horizon_s));
  if (m.horizon_s / m.plan_step_s > limits::kMaxPlanSteps)
    k.Fail("timing.horizon_s",
           fmt::format("must be at most {} plan steps of timing.plan_step_s = {} (the size of one "
                       "trajectory problem), got {} ({} steps)",
                       limits::kMaxPlanSteps, m.plan_step_s, m.horizon_s,
                       m.horizon_s / m.plan_step_s));
  if ((m.duration_s + m.drain_limit_s) / m.sim_step_s > limits::kMaxSimulationSteps)
    k.Fail("timing.sim_step_s",
           fmt::format("gives {:.3g} simulation steps over timing.duration_s + "
                       "timing.drain_limit_s = {} s; at most {:.0e} (a larger step or a shorter "
                       "run)",
                       (m.duration_s + m.drain_limit_s) / m.sim_step_s,
                       m.duration_s + m.drain_limit_s, limits::kMaxSimulationSteps));
  if (m.horizon_s < m.coordination_period_s)
    k.Fail("timing.horizon_s", fmt::format("must be >= timing.coordination_period_s = {}, got {}",
                                           m.coordination_period_s, m.horizon_s));
  for (const auto& [junction, offset] : m.coordination_offsets.by_junction_s)
    if (!(offset >= 0 && offset < m.coordination_period_s - 1e-9) ||
        (offset > 0 && !IsPositiveMultiple(offset, m.plan_step_s)))
      k.Fail("timing.coordination_offsets." + junction,
             fmt::format("must lie in [0, timing.coordination_period_s = {}) and be a multiple of "
                         "timing.plan_step_s = {}, got {}",
                         m.coordination_period_s, m.plan_step_s, offset));
  if (m.warmup_s >= m.duration_s)
    k.Fail("timing.warmup_s", fmt::format("must be < timing.duration_s = {} (else no robot is "
                                          "counted), got {}",
                                          m.duration_s, m.warmup_s));
}

std::optional<FieldError> FindError(const ScenarioConfig& c) {
  Checker k;
  CheckNames(k, c);
  CheckTraffic(k, c.traffic);
  CheckRobots(k, c.robots);
  CheckTimingBounds(k, c.timing);
  if (k.error) return k.error;  // the ratios below need positive steps
  CheckTimingRatios(k, c.timing);
  return k.error;
}

std::string SourceLabel(const std::string& source) {
  return source.empty() ? std::string("scenario") : source;
}

}  // namespace

void ScenarioConfig::Validate() const {
  if (auto e = FindError(*this))
    ThrowInputError(SourceLabel(source_path), e->field + ": " + e->problem);
}

double ScenarioConfig::VmaxForLane(int lane) const {
  if (parameter_mode == ParameterMode::kHeterogeneous) {
    auto it = robots.lane_vmax_mps.find(lane);
    if (it != robots.lane_vmax_mps.end()) return it->second;
  }
  return robots.vmax_mps;
}

bool ScenarioConfig::operator==(const ScenarioConfig& o) const {
  return name == o.name && description == o.description && network == o.network &&
         routes == o.routes && traffic == o.traffic && robots == o.robots &&
         parameter_mode == o.parameter_mode && timing == o.timing && seed == o.seed &&
         policy == o.policy && policy_file == o.policy_file && rear_end_check == o.rear_end_check &&
         fault_tolerant == o.fault_tolerant && faults == o.faults;
}

// --- TOML loading ----------------------------------------------------------

namespace {

std::string_view TypeName(const toml::node& n) {
  switch (n.type()) {
    case toml::node_type::table:
      return "a table";
    case toml::node_type::array:
      return "an array";
    case toml::node_type::string:
      return "a string";
    case toml::node_type::integer:
      return "an integer";
    case toml::node_type::floating_point:
      return "a float";
    case toml::node_type::boolean:
      return "a boolean";
    case toml::node_type::date:
      return "a date";
    case toml::node_type::time:
      return "a time";
    case toml::node_type::date_time:
      return "a date-time";
    default:
      return "nothing";
  }
}

// Reads one TOML document into a ScenarioConfig, remembering the line of every
// field so that value errors found later can point at it.
class Reader {
 public:
  // report_lines = false for generated text, whose lines mean nothing to the user.
  explicit Reader(std::string source, bool report_lines = true)
      : source_(std::move(source)), report_lines_(report_lines) {}

  [[noreturn]] void Fail(const toml::source_region& where, const std::string& message) const {
    if (report_lines_ && where.begin.line > 0)
      ThrowInputError(fmt::format("{}:{}", source_, where.begin.line), message);
    ThrowInputError(source_, message);
  }

  // Rejects keys of `table` that are not in `known`.
  void CheckKeys(const toml::table& table, const std::string& prefix,
                 std::initializer_list<std::string_view> known) const {
    const toml::key* unknown = nullptr;
    for (auto&& [key, node] : table) {
      (void)node;
      if (std::find(known.begin(), known.end(), key.str()) != known.end()) continue;
      if (!unknown || key.source().begin.line < unknown->source().begin.line) unknown = &key;
    }
    if (unknown)
      Fail(unknown->source(), fmt::format("unknown key '{}{}' (known keys: {})", prefix,
                                          unknown->str(), fmt::join(known, ", ")));
  }

  const toml::node* Find(const toml::table& table, const std::string& prefix,
                         std::string_view key) {
    const toml::node* node = table.get(key);
    if (node) lines_[prefix + std::string(key)] = node->source().begin.line;
    return node;
  }

  void Double(const toml::table& t, const std::string& prefix, std::string_view key, double& out) {
    if (const toml::node* n = Find(t, prefix, key)) out = AsDouble(*n, prefix + std::string(key));
  }
  void String(const toml::table& t, const std::string& prefix, std::string_view key,
              std::string& out) {
    const toml::node* n = Find(t, prefix, key);
    if (!n) return;
    if (!n->is_string())
      Fail(n->source(), fmt::format("{}{}: expected a string, got {}", prefix, key, TypeName(*n)));
    out = n->as_string()->get();
  }
  void Bool(const toml::table& t, const std::string& prefix, std::string_view key, bool& out) {
    const toml::node* n = Find(t, prefix, key);
    if (!n) return;
    if (!n->is_boolean())
      Fail(n->source(), fmt::format("{}{}: expected a boolean, got {}", prefix, key, TypeName(*n)));
    out = n->as_boolean()->get();
  }
  void DoubleArray(const toml::table& t, const std::string& prefix, std::string_view key,
                   std::vector<double>& out) {
    const toml::node* n = Find(t, prefix, key);
    if (!n) return;
    const std::string field = prefix + std::string(key);
    if (!n->is_array())
      Fail(n->source(),
           fmt::format("{}: expected an array of numbers, got {}", field, TypeName(*n)));
    out.clear();
    const toml::array& a = *n->as_array();
    for (size_t i = 0; i < a.size(); ++i)
      out.push_back(AsDouble(a[i], fmt::format("{}[{}]", field, i)));
  }
  // A table { LANE = number, ... }; replaces the default map entirely.
  void LaneMap(const toml::table& t, const std::string& prefix, std::string_view key,
               std::map<int, double>& out) {
    const toml::node* n = Find(t, prefix, key);
    if (!n) return;
    const std::string field = prefix + std::string(key);
    if (!n->is_table())
      Fail(n->source(), fmt::format("{}: expected a table {{ LANE = number, ... }}, got {}", field,
                                    TypeName(*n)));
    out.clear();
    for (auto&& [k, v] : *n->as_table()) {
      const std::string_view s = k.str();
      int lane = 0;
      auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), lane);
      if (ec != std::errc() || end != s.data() + s.size() || lane <= 0)
        Fail(k.source(),
             fmt::format("{}: key '{}' is not a lane id (a positive integer)", field, s));
      const std::string sub = fmt::format("{}.{}", field, lane);
      lines_[sub] = v.source().begin.line;
      out[lane] = AsDouble(v, sub);
    }
  }
  // A table { EDGE = number, ... } of SUMO edge ids.
  void EdgeMap(const toml::table& t, const std::string& prefix, std::string_view key,
               std::map<std::string, double>& out, std::string_view what = "edge") {
    const toml::node* n = Find(t, prefix, key);
    if (!n) return;
    const std::string field = prefix + std::string(key);
    if (!n->is_table())
      Fail(n->source(), fmt::format("{}: expected a table {{ EDGE = number, ... }}, got {}", field,
                                    TypeName(*n)));
    out.clear();
    for (auto&& [k, v] : *n->as_table()) {
      const std::string edge(k.str());
      if (edge.empty()) Fail(k.source(), fmt::format("{}: an empty {} id", field, what));
      const std::string sub = fmt::format("{}.{}", field, edge);
      lines_[sub] = v.source().begin.line;
      out[edge] = AsDouble(v, sub);
    }
  }
  // "in_phase", "staggered" or { JUNCTION = seconds, ... }.
  void Offsets(const toml::table& t, const std::string& prefix, std::string_view key,
               CoordinationOffsets& out) {
    const toml::node* n = Find(t, prefix, key);
    if (!n) return;
    const std::string field = prefix + std::string(key);
    if (n->is_string()) {
      const std::string mode = n->as_string()->get();
      if (mode != "in_phase" && mode != "staggered")
        Fail(n->source(), fmt::format("{}: expected \"in_phase\", \"staggered\" or a table {{ "
                                      "JUNCTION = seconds, ... }}, got \"{}\"",
                                      field, mode));
      out = {mode, {}};
      return;
    }
    if (!n->is_table())
      Fail(n->source(), fmt::format("{}: expected \"in_phase\", \"staggered\" or a table {{ "
                                    "JUNCTION = seconds, ... }}, got {}",
                                    field, TypeName(*n)));
    EdgeMap(t, prefix, key, out.by_junction_s, "junction");
    out.mode = out.by_junction_s.empty() ? "in_phase" : "by_junction";  // {}: every one at 0
  }
  // A sub-table, or nullptr if absent; throws if the key holds something else.
  const toml::table* Table(const toml::table& t, const std::string& prefix, std::string_view key) {
    const toml::node* n = Find(t, prefix, key);
    if (!n) return nullptr;
    if (!n->is_table())
      Fail(n->source(), fmt::format("{}{}: expected a table, got {}", prefix, key, TypeName(*n)));
    return n->as_table();
  }

  void Seed(const toml::table& t, uint64_t& out) {
    const toml::node* n = Find(t, "", "seed");
    if (!n) return;
    if (n->is_integer()) {
      const int64_t v = n->as_integer()->get();
      if (v < 0) Fail(n->source(), fmt::format("seed: must be >= 0, got {}", v));
      out = static_cast<uint64_t>(v);
      return;
    }
    if (n->is_string()) {  // for seeds above 2^63 - 1, which TOML integers cannot hold
      const std::string& s = n->as_string()->get();
      auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), out);
      if (ec == std::errc() && end == s.data() + s.size() && !s.empty()) return;
      Fail(n->source(), fmt::format("seed: '{}' is not an unsigned 64-bit integer", s));
    }
    Fail(n->source(), fmt::format("seed: expected an integer, got {}", TypeName(*n)));
  }

  int LineOf(const std::string& field) const {
    if (!report_lines_) return 0;
    // "traffic.rates[3]" -> line of "traffic.rates"
    std::string f = field;
    if (auto b = f.find('['); b != std::string::npos) f.resize(b);
    auto it = lines_.find(f);
    return it == lines_.end() ? 0 : static_cast<int>(it->second);
  }

  const std::string& source() const { return source_; }

 private:
  double AsDouble(const toml::node& n, const std::string& field) const {
    if (n.is_floating_point()) return n.as_floating_point()->get();
    if (n.is_integer()) return static_cast<double>(n.as_integer()->get());
    Fail(n.source(), fmt::format("{}: expected a number, got {}", field, TypeName(n)));
  }

  std::string source_;
  bool report_lines_ = true;

 public:
  bool report_lines() const { return report_lines_; }

 private:
  std::unordered_map<std::string, toml::source_index> lines_;
};

void ReadDocument(const toml::table& doc, Reader& rd, ScenarioConfig& c) {
  rd.CheckKeys(doc, "",
               {"name", "description", "network", "routes", "seed", "policy", "policy_file",
                "parameter_mode", "rear_end_check", "fault_tolerant", "traffic", "robots", "timing",
                "faults", "fault_seed"});
  rd.String(doc, "", "name", c.name);
  rd.String(doc, "", "description", c.description);
  rd.String(doc, "", "network", c.network);
  rd.String(doc, "", "routes", c.routes);
  rd.Seed(doc, c.seed);
  rd.String(doc, "", "policy", c.policy);
  rd.String(doc, "", "policy_file", c.policy_file);
  std::string text;
  if (const toml::node* n = rd.Find(doc, "", "parameter_mode")) {
    rd.String(doc, "", "parameter_mode", text);
    auto mode = TryParseParameterMode(text);
    if (!mode)
      rd.Fail(n->source(), fmt::format("parameter_mode: unknown value '{}' (expected homogeneous "
                                       "or heterogeneous)",
                                       text));
    c.parameter_mode = *mode;
  }
  rd.Bool(doc, "", "rear_end_check", c.rear_end_check);
  rd.Bool(doc, "", "fault_tolerant", c.fault_tolerant);

  if (const toml::table* t = rd.Table(doc, "", "traffic")) {
    const std::string p = "traffic.";
    rd.CheckKeys(
        *t, p, {"mode", "rate_per_lane", "rates", "lane_rates", "entry_rates", "burst", "random"});
    if (const toml::node* n = rd.Find(*t, p, "mode")) {
      rd.String(*t, p, "mode", text);
      auto mode = TryParseTrafficMode(text);
      if (!mode)
        rd.Fail(n->source(), fmt::format("traffic.mode: unknown value '{}' (expected homogeneous, "
                                         "heterogeneous, burst or random)",
                                         text));
      c.traffic.mode = *mode;
    }
    rd.Double(*t, p, "rate_per_lane", c.traffic.rate_per_lane);
    rd.DoubleArray(*t, p, "rates", c.traffic.rates);
    rd.LaneMap(*t, p, "lane_rates", c.traffic.lane_rates);
    rd.EdgeMap(*t, p, "entry_rates", c.traffic.entry_rates);
    if (const toml::table* b = rd.Table(*t, p, "burst")) {
      const std::string q = "traffic.burst.";
      rd.CheckKeys(*b, q, {"high_rate", "low_rate", "period_s", "high_duration_s"});
      rd.Double(*b, q, "high_rate", c.traffic.burst.high_rate);
      rd.Double(*b, q, "low_rate", c.traffic.burst.low_rate);
      rd.Double(*b, q, "period_s", c.traffic.burst.period_s);
      rd.Double(*b, q, "high_duration_s", c.traffic.burst.high_duration_s);
    }
    if (const toml::table* r = rd.Table(*t, p, "random")) {
      const std::string q = "traffic.random.";
      rd.CheckKeys(*r, q, {"rate_choices", "resample_period_s"});
      rd.DoubleArray(*r, q, "rate_choices", c.traffic.random.rate_choices);
      rd.Double(*r, q, "resample_period_s", c.traffic.random.resample_period_s);
    }
  }

  if (const toml::table* t = rd.Table(doc, "", "robots")) {
    const std::string p = "robots.";
    rd.CheckKeys(*t, p,
                 {"length_m", "width_m", "tracking_error_bound_m", "umin_mps2", "umax_mps2",
                  "vmax_mps", "lane_vmax_mps", "priorities", "priority_probabilities"});
    rd.Double(*t, p, "length_m", c.robots.length_m);
    rd.Double(*t, p, "width_m", c.robots.width_m);
    rd.Double(*t, p, "tracking_error_bound_m", c.robots.tracking_error_bound_m);
    rd.Double(*t, p, "umin_mps2", c.robots.umin_mps2);
    rd.Double(*t, p, "umax_mps2", c.robots.umax_mps2);
    rd.Double(*t, p, "vmax_mps", c.robots.vmax_mps);
    rd.LaneMap(*t, p, "lane_vmax_mps", c.robots.lane_vmax_mps);
    rd.DoubleArray(*t, p, "priorities", c.robots.priorities);
    rd.DoubleArray(*t, p, "priority_probabilities", c.robots.priority_probabilities);
  }

  if (const toml::table* t = rd.Table(doc, "", "timing")) {
    const std::string p = "timing.";
    rd.CheckKeys(
        *t, p,
        {"plan_step_s", "sim_step_s", "coordination_period_s", "horizon_s", "reward_horizon_s",
         "duration_s", "warmup_s", "drain_limit_s", "coordination_offsets"});
    rd.Double(*t, p, "plan_step_s", c.timing.plan_step_s);
    rd.Double(*t, p, "sim_step_s", c.timing.sim_step_s);
    rd.Double(*t, p, "coordination_period_s", c.timing.coordination_period_s);
    rd.Double(*t, p, "horizon_s", c.timing.horizon_s);
    rd.Double(*t, p, "reward_horizon_s", c.timing.reward_horizon_s);
    rd.Double(*t, p, "duration_s", c.timing.duration_s);
    rd.Double(*t, p, "warmup_s", c.timing.warmup_s);
    rd.Double(*t, p, "drain_limit_s", c.timing.drain_limit_s);
    rd.Offsets(*t, p, "coordination_offsets", c.timing.coordination_offsets);
  }
}

// Reads `doc` over `c`, resolves relative paths against `base_dir` (unless
// empty) and runs the value checks.
ScenarioConfig FromDocument(const toml::table& doc, Reader& rd, ScenarioConfig c,
                            const std::string& base_dir) {
  ReadDocument(doc, rd, c);
  c.faults = ReadFaultList(doc, rd.source(), rd.report_lines());
  if (!base_dir.empty()) {
    auto resolve = [&base_dir](std::string& path) {
      const std::filesystem::path p(path);
      if (p.is_relative()) path = (std::filesystem::path(base_dir) / p).lexically_normal().string();
    };
    if (!IsBuiltinNetwork(c.network)) resolve(c.network);
    if (!c.routes.empty()) resolve(c.routes);
    if (!c.policy_file.empty()) resolve(c.policy_file);
  }
  if (auto e = FindError(c)) {
    const int line = rd.LineOf(e->field);
    ThrowInputError(line > 0 ? fmt::format("{}:{}", rd.source(), line) : rd.source(),
                    e->field + ": " + e->problem);
  }
  return c;
}

}  // namespace

ScenarioConfig ParseScenario(std::string_view toml_text, const std::string& source,
                             const std::string& base_dir) {
  const std::string label = SourceLabel(source);
  toml::table doc;
  try {
    doc = toml::parse(toml_text, label);
  } catch (const toml::parse_error& e) {
    ThrowInputError(fmt::format("{}:{}:{}", label, e.source().begin.line, e.source().begin.column),
                    fmt::format("TOML syntax error: {}", e.description()));
  }
  ScenarioConfig c;
  if (!source.empty()) c.name = std::filesystem::path(source).stem().string();
  c.source_path = source;
  Reader rd(label);
  return FromDocument(doc, rd, std::move(c), base_dir);
}

ScenarioConfig ApplyOverrides(const ScenarioConfig& base,
                              const std::vector<ScenarioOverride>& overrides) {
  std::vector<std::string> items;
  for (const auto& o : overrides) items.push_back(o.key + "=" + o.value);
  const std::string label =
      fmt::format("{} with --set {}", SourceLabel(base.source_path), fmt::join(items, ", "));
  // The base as a complete document (every field), so that the overrides are
  // read over it exactly as a file's keys are read over the defaults.
  toml::table doc = toml::parse(ScenarioToToml(base));
  for (const auto& o : overrides) {
    const std::string where = fmt::format("--set {}={}", o.key, o.value);
    std::vector<std::string> path;
    std::stringstream ss(o.key);
    for (std::string part; std::getline(ss, part, '.');) path.push_back(part);
    if (o.key.empty() || o.key.back() == '.' ||
        std::any_of(path.begin(), path.end(), [](const std::string& p) { return p.empty(); }))
      ThrowInputError(where, "expected a dotted key such as timing.plan_step_s");
    if (o.value.find_first_of("\r\n") != std::string::npos)
      ThrowInputError(where, "the value must be one line");
    toml::table holder;
    try {
      holder = toml::parse("v = " + o.value);
      if (holder.size() != 1) throw std::invalid_argument("more than one value");
    } catch (const std::exception& e) {
      // A bare word (burst, heterogeneous, a path) is a string; text that
      // looks like a TOML string, array or table but is not one is an error.
      if (!o.value.empty() && std::string_view("\"'[{").find(o.value.front()) != std::string::npos)
        ThrowInputError(where, "not a TOML value");
      holder = toml::table{{"v", o.value}};
    }
    toml::table* table = &doc;
    std::string prefix;
    for (size_t i = 0; i + 1 < path.size(); ++i) {
      prefix += (i ? "." : "") + path[i];
      toml::node* n = table->get(path[i]);
      if (!n) n = table->insert(path[i], toml::table{}).first->second.as_table();
      if (!n->is_table()) ThrowInputError(where, fmt::format("'{}' is not a table", prefix));
      table = n->as_table();
    }
    holder.get("v")->visit([&](const auto& value) { table->insert_or_assign(path.back(), value); });
  }
  ScenarioConfig c;
  c.source_path = label;
  Reader rd(label, /*report_lines=*/false);
  return FromDocument(doc, rd, std::move(c), "");
}

ScenarioConfig LoadScenario(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec))
    ThrowInputError(path, std::filesystem::exists(path, ec) ? "scenario is not a regular file"
                                                            : "scenario file does not exist");
  std::ifstream in(path, std::ios::binary);
  if (!in) ThrowInputError(path, "cannot open scenario file");
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) ThrowInputError(path, "cannot read scenario file");
  std::string base = std::filesystem::path(path).parent_path().string();
  if (base.empty()) base = ".";
  return ParseScenario(text.str(), path, base);
}

// --- echo ------------------------------------------------------------------

namespace {

nlohmann::json LaneMapJson(const std::map<int, double>& m) {
  nlohmann::json j = nlohmann::json::object();
  for (const auto& [lane, v] : m) j[std::to_string(lane)] = v;
  return j;
}

// A number as TOML: shortest text that reads back to the same double, always a float.
std::string TomlNumber(double v) {
  std::string s = fmt::format("{}", v);
  if (s.find_first_of(".eEn") == std::string::npos) s += ".0";  // "n": inf, nan
  return s;
}

// A TOML basic string: JSON's escapes are a subset of TOML's.
// A JSON string is a TOML basic string but for DEL, which JSON leaves as it
// is and TOML allows only escaped.
std::string TomlString(const std::string& s) {
  std::string out =
      nlohmann::json(s).dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  for (size_t i = out.find('\x7f'); i != std::string::npos; i = out.find('\x7f', i))
    out.replace(i, 1, "\\u007f");
  return out;
}

std::string TomlArray(const std::vector<double>& v) {
  std::vector<std::string> items;
  for (double x : v) items.push_back(TomlNumber(x));
  return fmt::format("[{}]", fmt::join(items, ", "));
}

std::string TomlLaneMap(const std::map<int, double>& m) {
  std::vector<std::string> items;
  for (const auto& [lane, v] : m) items.push_back(fmt::format("{} = {}", lane, TomlNumber(v)));
  return items.empty() ? std::string("{}") : fmt::format("{{ {} }}", fmt::join(items, ", "));
}

}  // namespace

nlohmann::json ScenarioToJson(const ScenarioConfig& c) {
  const TrafficConfig& t = c.traffic;
  const RobotConfig& r = c.robots;
  const TimingConfig& m = c.timing;
  nlohmann::json j = {
      {"name", c.name},
      {"description", c.description},
      {"network", c.network},
      {"routes", c.routes},
      {"seed", c.seed},
      {"policy", c.policy},
      {"policy_file", c.policy_file},
      {"parameter_mode", std::string(to_string(c.parameter_mode))},
      {"rear_end_check", c.rear_end_check},
      {"traffic",
       {{"mode", std::string(to_string(t.mode))},
        {"rate_per_lane", t.rate_per_lane},
        {"rates", t.rates},
        {"lane_rates", LaneMapJson(t.lane_rates)},
        {"burst",
         {{"high_rate", t.burst.high_rate},
          {"low_rate", t.burst.low_rate},
          {"period_s", t.burst.period_s},
          {"high_duration_s", t.burst.high_duration_s}}},
        {"random",
         {{"rate_choices", t.random.rate_choices},
          {"resample_period_s", t.random.resample_period_s}}}}},
      {"robots",
       {{"length_m", r.length_m},
        {"width_m", r.width_m},
        {"tracking_error_bound_m", r.tracking_error_bound_m},
        {"umin_mps2", r.umin_mps2},
        {"umax_mps2", r.umax_mps2},
        {"vmax_mps", r.vmax_mps},
        {"lane_vmax_mps", LaneMapJson(r.lane_vmax_mps)},
        {"priorities", r.priorities},
        {"priority_probabilities", r.priority_probabilities}}},
      {"timing",
       {{"plan_step_s", m.plan_step_s},
        {"sim_step_s", m.sim_step_s},
        {"coordination_period_s", m.coordination_period_s},
        {"horizon_s", m.horizon_s},
        {"reward_horizon_s", m.reward_horizon_s},
        {"duration_s", m.duration_s},
        {"warmup_s", m.warmup_s},
        {"drain_limit_s", m.drain_limit_s}}},
  };
  // Only where asked: the echo of an in-phase run is as it was.
  if (m.coordination_offsets.mode == "staggered") j["timing"]["coordination_offsets"] = "staggered";
  if (m.coordination_offsets.mode == "by_junction")
    j["timing"]["coordination_offsets"] = m.coordination_offsets.by_junction_s;
  // Only with faults: the echo of a run without them is as it was.
  if (!c.faults.faults.empty()) j["faults"] = FaultsToJson(c.faults);
  if (c.faults.seed) j["fault_seed"] = *c.faults.seed;
  if (c.fault_tolerant) j["fault_tolerant"] = true;
  if (!t.entry_rates.empty()) j["traffic"]["entry_rates"] = t.entry_rates;
  return j;
}

std::string ScenarioToToml(const ScenarioConfig& c) {
  const TrafficConfig& t = c.traffic;
  const RobotConfig& r = c.robots;
  const TimingConfig& m = c.timing;
  std::string out;
  auto line = [&out](std::string_view key, const std::string& value) {
    out += fmt::format("{} = {}\n", key, value);
  };
  auto num = [&line](std::string_view key, double v) { line(key, TomlNumber(v)); };
  line("name", TomlString(c.name));
  line("description", TomlString(c.description));
  line("network", TomlString(c.network));
  line("routes", TomlString(c.routes));
  line("parameter_mode", TomlString(std::string(to_string(c.parameter_mode))));
  line("policy", TomlString(c.policy));
  if (!c.policy_file.empty()) line("policy_file", TomlString(c.policy_file));
  // TOML integers are signed 64-bit: larger seeds are written as strings.
  line("seed", c.seed <= static_cast<uint64_t>(std::numeric_limits<int64_t>::max())
                   ? std::to_string(c.seed)
                   : TomlString(std::to_string(c.seed)));
  line("rear_end_check", c.rear_end_check ? "true" : "false");
  if (c.fault_tolerant) line("fault_tolerant", "true");
  if (c.faults.seed)
    line("fault_seed", *c.faults.seed <= static_cast<uint64_t>(std::numeric_limits<int64_t>::max())
                           ? std::to_string(*c.faults.seed)
                           : TomlString(std::to_string(*c.faults.seed)));
  out += "\n[traffic]\n";
  line("mode", TomlString(std::string(to_string(t.mode))));
  num("rate_per_lane", t.rate_per_lane);
  line("rates", TomlArray(t.rates));
  line("lane_rates", TomlLaneMap(t.lane_rates));
  if (!t.entry_rates.empty()) {
    std::string m = "{ ";
    for (const auto& [edge, rate] : t.entry_rates)
      m += fmt::format("{}{} = {}", m.size() > 2 ? ", " : "", TomlString(edge), TomlNumber(rate));
    line("entry_rates", m + " }");
  }
  out += "\n[traffic.burst]\n";
  num("high_rate", t.burst.high_rate);
  num("low_rate", t.burst.low_rate);
  num("period_s", t.burst.period_s);
  num("high_duration_s", t.burst.high_duration_s);
  out += "\n[traffic.random]\n";
  line("rate_choices", TomlArray(t.random.rate_choices));
  num("resample_period_s", t.random.resample_period_s);
  out += "\n[robots]\n";
  num("length_m", r.length_m);
  num("width_m", r.width_m);
  num("tracking_error_bound_m", r.tracking_error_bound_m);
  num("umin_mps2", r.umin_mps2);
  num("umax_mps2", r.umax_mps2);
  num("vmax_mps", r.vmax_mps);
  line("lane_vmax_mps", TomlLaneMap(r.lane_vmax_mps));
  line("priorities", TomlArray(r.priorities));
  line("priority_probabilities", TomlArray(r.priority_probabilities));
  out += "\n[timing]\n";
  num("plan_step_s", m.plan_step_s);
  num("sim_step_s", m.sim_step_s);
  num("coordination_period_s", m.coordination_period_s);
  num("horizon_s", m.horizon_s);
  num("reward_horizon_s", m.reward_horizon_s);
  num("duration_s", m.duration_s);
  num("warmup_s", m.warmup_s);
  num("drain_limit_s", m.drain_limit_s);
  if (m.coordination_offsets.mode == "staggered")
    line("coordination_offsets", TomlString("staggered"));
  if (m.coordination_offsets.mode == "by_junction") {
    std::string o = "{ ";
    for (const auto& [junction, offset] : m.coordination_offsets.by_junction_s)
      o += fmt::format("{}{} = {}", o.size() > 2 ? ", " : "", TomlString(junction),
                       TomlNumber(offset));
    line("coordination_offsets", o + " }");
  }
  out += FaultsToToml(c.faults);  // [[faults]] last: a table array ends the document
  return out;
}

}  // namespace intman
