#include "scenario/scenario.hpp"

#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "run_helpers.hpp"
#include "util/input_error.hpp"

namespace intman {
namespace {

namespace fs = std::filesystem;

fs::path ScenarioDir() { return intman::testing::SourceDir() / "scenarios"; }

// Substrings that an error message must contain (gtest only, no gmock).
struct Substrings {
  std::vector<std::string> parts;
};
Substrings HasSubstr(std::string s) { return {{std::move(s)}}; }
template <typename... T>
Substrings AllOf(const T&... each) {
  Substrings all;
  (all.parts.insert(all.parts.end(), each.parts.begin(), each.parts.end()), ...);
  return all;
}
::testing::AssertionResult ContainsAll(const std::string& message, const Substrings& expected) {
  for (const auto& part : expected.parts)
    if (message.find(part) == std::string::npos)
      return ::testing::AssertionFailure() << "'" << message << "' lacks '" << part << "'";
  return ::testing::AssertionSuccess();
}
#define EXPECT_MSG(message, expected) EXPECT_TRUE(ContainsAll((message), (expected)))

// Writes `text` to a fresh file and returns its path.
std::string WriteScenario(const std::string& name, const std::string& text) {
  const fs::path dir = intman::testing::FreshTempDir("scenario_test_" + name);
  const fs::path path = dir / (name + ".toml");
  std::ofstream(path) << text;
  return path.string();
}

// The message of the InputError that `f` throws ("" if it throws none).
template <typename F>
std::string ErrorOf(F&& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

std::string LoadError(const std::string& name, const std::string& text) {
  const std::string path = WriteScenario(name, text);
  return ErrorOf([&] { LoadScenario(path); });
}

TEST(Scenario, DefaultsValidate) {
  ScenarioConfig c;
  EXPECT_NO_THROW(c.Validate());
  EXPECT_EQ(c.timing.plan_step_s, 1.0);
  EXPECT_EQ(c.timing.coordination_period_s, 6.0);
  EXPECT_EQ(c.robots.priorities, (std::vector<double>{1, 2, 4, 5}));
  EXPECT_EQ(c.traffic.lane_rates.at(5), 0.19);
  EXPECT_EQ(c.network, "@warehouse");
}

TEST(Scenario, EnumsRoundTrip) {
  for (auto m : {TrafficMode::kHomogeneous, TrafficMode::kHeterogeneous, TrafficMode::kBurst,
                 TrafficMode::kRandomTimeVarying})
    EXPECT_EQ(ParseTrafficMode(to_string(m)), m);
  EXPECT_EQ(to_string(TrafficMode::kRandomTimeVarying), "random");
  for (auto m : {ParameterMode::kHomogeneous, ParameterMode::kHeterogeneous})
    EXPECT_EQ(ParseParameterMode(to_string(m)), m);
  EXPECT_MSG(ErrorOf([] { ParseTrafficMode("bursty"); }), HasSubstr("bursty"));
  EXPECT_FALSE(TryParseParameterMode("mixed").has_value());
}

TEST(Scenario, EveryPresetLoadsAndValidates) {
  int count = 0;
  for (const auto& entry : fs::directory_iterator(ScenarioDir())) {
    if (entry.path().extension() != ".toml") continue;
    SCOPED_TRACE(entry.path().string());
    ScenarioConfig c;
    ASSERT_NO_THROW(c = LoadScenario(entry.path().string()));
    EXPECT_NO_THROW(c.Validate());
    EXPECT_EQ(c.name, entry.path().stem().string());
    if (c.name == "lab") {  // paper §VII: its own network and time steps
      EXPECT_EQ(c.network, "@lab");
      EXPECT_EQ(c.timing.coordination_period_s, 3.0);
      EXPECT_EQ(c.timing.horizon_s, 20.0);
      ++count;
      continue;
    }
    // docs/design.md §18.4: the shipped grid of the paper's junction, and its variants.
    if (c.name.rfind("grid3x3", 0) == 0) {
      EXPECT_EQ(c.network, "@grid3x3");
      ++count;
      continue;
    }
    // long-approach: the warehouse with 40 m approaches (the |V_p| scaling run).
    EXPECT_EQ(c.network, c.name == "long-approach" ? "@warehouse_long" : "@warehouse");
    EXPECT_EQ(c.timing.plan_step_s, 1.0);
    EXPECT_EQ(c.timing.coordination_period_s, 6.0);
    EXPECT_EQ(c.timing.duration_s, 300.0);
    EXPECT_EQ(c.timing.warmup_s, 90.0);
    ++count;
  }
  EXPECT_GE(count, 10);
  for (const std::string name : {"default", "sim-1", "sim-2", "sim-3", "sim-4", "sim-5", "sim-6",
                                 "sim-7", "sim-8", "sim-9", "lab"})
    EXPECT_TRUE(fs::exists(ScenarioDir() / (name + ".toml"))) << name;
}

// Paper Table 3, testing column; blank cells continue the cell above.
struct PresetRow {
  int sim;
  TrafficMode traffic;
  ParameterMode params;
  double horizon_s;
  double default_rate;  // < 0: not a homogeneous sweep
  size_t num_rates;
};

TEST(Scenario, PresetsMatchPaperTable3) {
  const auto hm = ParameterMode::kHomogeneous;
  const auto ht = ParameterMode::kHeterogeneous;
  const std::vector<PresetRow> rows = {
      {1, TrafficMode::kHomogeneous, ht, 30, 0.05, 10},
      {2, TrafficMode::kHomogeneous, ht, 60, 0.15, 10},
      {3, TrafficMode::kHomogeneous, hm, 30, 0.05, 10},
      {4, TrafficMode::kHomogeneous, hm, 60, 0.15, 10},
      {5, TrafficMode::kHeterogeneous, ht, 60, -1, 0},
      {6, TrafficMode::kHomogeneous, ht, 30, 0.05, 10},
      {7, TrafficMode::kHomogeneous, ht, 60, 0.24, 12},
      {8, TrafficMode::kBurst, ht, 30, -1, 0},
      {9, TrafficMode::kRandomTimeVarying, ht, 30, -1, 0},
  };
  for (const auto& row : rows) {
    SCOPED_TRACE("sim-" + std::to_string(row.sim));
    const ScenarioConfig c =
        LoadScenario((ScenarioDir() / ("sim-" + std::to_string(row.sim) + ".toml")).string());
    EXPECT_EQ(c.traffic.mode, row.traffic);
    EXPECT_EQ(c.parameter_mode, row.params);
    EXPECT_EQ(c.timing.horizon_s, row.horizon_s);
    EXPECT_EQ(c.traffic.rates.size(), row.num_rates);
    if (row.default_rate >= 0) {
      EXPECT_DOUBLE_EQ(c.traffic.rate_per_lane, row.default_rate);
    }
  }
  const ScenarioConfig s7 = LoadScenario((ScenarioDir() / "sim-7.toml").string());
  EXPECT_DOUBLE_EQ(s7.traffic.rates.front(), 0.125);
  EXPECT_DOUBLE_EQ(s7.traffic.rates[1], 0.175);
  EXPECT_DOUBLE_EQ(s7.traffic.rates.back(), 0.3);
  const ScenarioConfig s5 = LoadScenario((ScenarioDir() / "sim-5.toml").string());
  EXPECT_EQ(
      s5.traffic.lane_rates,
      (std::map<int, double>{
          {1, 0.13}, {2, 0.18}, {3, 0.08}, {4, 0.15}, {5, 0.19}, {6, 0.09}, {7, 0.05}, {8, 0.16}}));
  EXPECT_EQ(s5.VmaxForLane(2), 1.0);
  EXPECT_EQ(s5.VmaxForLane(5), 1.5);
  const ScenarioConfig s3 = LoadScenario((ScenarioDir() / "sim-3.toml").string());
  EXPECT_EQ(s3.VmaxForLane(2), 1.5);  // homogeneous parameters ignore lane_vmax_mps
  const ScenarioConfig def = LoadScenario((ScenarioDir() / "default.toml").string());
  EXPECT_EQ(def.traffic.rate_per_lane, 0.15);
  EXPECT_EQ(def.parameter_mode, ParameterMode::kHeterogeneous);
  EXPECT_EQ(def.timing.horizon_s, 60.0);
}

TEST(Scenario, AbsentKeysKeepDefaultsAndNameIsFileStem) {
  const std::string path = WriteScenario("minimal", "[timing]\nhorizon_s = 30\n");
  const ScenarioConfig c = LoadScenario(path);
  EXPECT_EQ(c.name, "minimal");
  EXPECT_EQ(c.timing.horizon_s, 30.0);  // an integer is accepted for a number
  EXPECT_EQ(c.timing.plan_step_s, 1.0);
  EXPECT_EQ(c.source_path, path);
}

TEST(Scenario, RelativeNetworkResolvesAgainstScenarioDirectory) {
  const std::string path = WriteScenario("relnet", "network = \"nets/x.net.xml\"\n");
  const ScenarioConfig c = LoadScenario(path);
  EXPECT_EQ(fs::path(c.network), (fs::path(path).parent_path() / "nets" / "x.net.xml"));
  const ScenarioConfig b = LoadScenario(WriteScenario("absnet", "network = \"/abs/x.net.xml\"\n"));
  EXPECT_EQ(b.network, "/abs/x.net.xml");
  EXPECT_TRUE(
      IsBuiltinNetwork(LoadScenario(WriteScenario("builtin", "network = \"@lab\"\n")).network));
}

TEST(Scenario, RoutesResolveAgainstScenarioDirectoryAndEcho) {
  const std::string path = WriteScenario("routes", "routes = \"demand/robots.rou.xml\"\n");
  const ScenarioConfig c = LoadScenario(path);
  EXPECT_EQ(fs::path(c.routes), fs::path(path).parent_path() / "demand" / "robots.rou.xml");
  EXPECT_EQ(LoadScenario(WriteScenario("routes_abs", "routes = \"/x/r.rou.xml\"\n")).routes,
            "/x/r.rou.xml");
  EXPECT_EQ(LoadScenario(WriteScenario("no_routes", "")).routes, "");  // generated stream
  // Echoed, read back equal, and part of the scenario's value.
  EXPECT_EQ(ScenarioToJson(c).at("routes"), c.routes);
  EXPECT_EQ(LoadScenario(WriteScenario("routes_echo", ScenarioToToml(c))), c);
  ScenarioConfig d = c;
  d.routes = "other.rou.xml";
  EXPECT_FALSE(d == c);
  EXPECT_MSG(LoadError("routes_type", "routes = 3\n"),
             AllOf(HasSubstr("routes_type.toml:1"), HasSubstr("routes: expected a string")));
}

TEST(Scenario, OverridesAreReadLikeFileKeys) {
  const ScenarioConfig base = LoadScenario((ScenarioDir() / "sim-2.toml").string());
  const ScenarioConfig c =
      ApplyOverrides(base, {{"timing.plan_step_s", "0.1"},
                            {"traffic.mode", "burst"},  // a bare word is a string
                            {"traffic.burst.period_s", "60"},
                            {"robots.lane_vmax_mps.2", "0.5"},  // one entry of a lane map
                            {"traffic.rates", "[0.1, 0.2]"},
                            {"seed", "18446744073709551615"},
                            {"parameter_mode", "\"homogeneous\""}});
  EXPECT_EQ(c.timing.plan_step_s, 0.1);
  EXPECT_EQ(c.traffic.mode, TrafficMode::kBurst);
  EXPECT_EQ(c.traffic.burst.period_s, 60.0);
  EXPECT_EQ(c.robots.lane_vmax_mps.at(2), 0.5);
  EXPECT_EQ(c.robots.lane_vmax_mps.at(1), 1.5);  // the rest of the map stays
  EXPECT_EQ(c.traffic.rates, (std::vector<double>{0.1, 0.2}));
  EXPECT_EQ(c.seed, 18446744073709551615ull);
  EXPECT_EQ(c.parameter_mode, ParameterMode::kHomogeneous);
  ScenarioConfig expected = base;
  expected.timing.plan_step_s = 0.1;
  expected.traffic.mode = TrafficMode::kBurst;
  expected.traffic.burst.period_s = 60;
  expected.robots.lane_vmax_mps[2] = 0.5;
  expected.traffic.rates = {0.1, 0.2};
  expected.seed = 18446744073709551615ull;
  expected.parameter_mode = ParameterMode::kHomogeneous;
  EXPECT_EQ(c, expected);
  EXPECT_EQ(ApplyOverrides(base, {}), base);
}

TEST(ScenarioErrors, OverrideErrorsNameTheKey) {
  const ScenarioConfig base = LoadScenario((ScenarioDir() / "sim-2.toml").string());
  auto error = [&](std::string key, std::string value) {
    return ErrorOf([&] { ApplyOverrides(base, {{key, value}}); });
  };
  EXPECT_MSG(error("timing.plan_stp_s", "1"),
             AllOf(HasSubstr("sim-2.toml with --set timing.plan_stp_s=1"),
                   HasSubstr("unknown key 'timing.plan_stp_s'"), HasSubstr("plan_step_s")));
  EXPECT_MSG(error("timing.plan_step_s", "fast"),
             HasSubstr("timing.plan_step_s: expected a number, got a string"));
  EXPECT_MSG(error("timing.plan_step_s", "0.7"),
             AllOf(HasSubstr("timing.plan_step_s: must divide timing.coordination_period_s")));
  EXPECT_MSG(error("traffic.mode", "bursty"), HasSubstr("traffic.mode: unknown value 'bursty'"));
  EXPECT_MSG(error("seed.x", "1"), HasSubstr("--set seed.x=1: 'seed' is not a table"));
  EXPECT_MSG(error("timing..x", "1"), HasSubstr("expected a dotted key"));
  EXPECT_MSG(error("traffic.rates", "[0.1,"), HasSubstr("not a TOML value"));
  EXPECT_MSG(error("name", "a\nseed = 3"), HasSubstr("one line"));
  // Lines of the generated text would mean nothing: none are given.
  EXPECT_EQ(error("timing.warmup_s", "1000").find(".toml:"), std::string::npos);
}

TEST(Scenario, LaneMapsReplaceDefaults) {
  const ScenarioConfig c = LoadScenario(WriteScenario(
      "lanemap", "[traffic]\nmode = \"heterogeneous\"\nlane_rates = { 1 = 0.2, 3 = 0 }\n"));
  EXPECT_EQ(c.traffic.lane_rates, (std::map<int, double>{{1, 0.2}, {3, 0.0}}));
}

TEST(Scenario, TomlAndJsonEchoRoundTrip) {
  ScenarioConfig c = LoadScenario((ScenarioDir() / "sim-8.toml").string());
  c.seed = 18446744073709551615ull;  // above what a TOML integer holds
  c.timing.sim_step_s = 0.05;
  c.traffic.rate_per_lane = 0.1 + 0.2;  // not a short decimal
  c.description = "quotes \" and \\ backslash\nand a newline, a DEL \x7f and \xf0\x9f\x9a\x97";
  c.traffic.lane_rates = {};
  c.robots.priorities = {1e-7, 3};
  c.robots.priority_probabilities = {0.25, 0.75};
  const std::string text = ScenarioToToml(c);
  const ScenarioConfig back = LoadScenario(WriteScenario("echo", text));
  EXPECT_EQ(back, c) << text;

  const nlohmann::json j = ScenarioToJson(c);
  EXPECT_EQ(j.at("traffic").at("mode"), "burst");
  EXPECT_EQ(j.at("seed").get<uint64_t>(), c.seed);
  EXPECT_EQ(j.at("timing").at("horizon_s"), 30.0);
  EXPECT_EQ(j.at("robots").at("lane_vmax_mps").at("2"), 1.0);
  EXPECT_EQ(j.at("traffic").at("burst").at("period_s"), 30.0);
}

// A network's entry rates (scenarios/grid3x3-hotspot.toml) echo too, edge
// ids with characters TOML quotes; burst traffic refuses them.
TEST(Scenario, EntryRatesRoundTripAndNeedConstantRates) {
  ScenarioConfig c = LoadScenario((ScenarioDir() / "grid3x3-hotspot.toml").string());
  EXPECT_EQ(c.traffic.entry_rates,
            (std::map<std::string, double>{{"left1A1", 0.15}, {"right1C1", 0.15}}));
  c.traffic.entry_rates["-edge.#1 \"q\""] = 0.07;
  const std::string text = ScenarioToToml(c);
  const ScenarioConfig back = LoadScenario(WriteScenario("entry", text));
  EXPECT_EQ(back, c) << text;
  EXPECT_EQ(ScenarioToJson(c).at("traffic").at("entry_rates").at("left1A1"), 0.15);
  EXPECT_FALSE(ScenarioToJson(ScenarioConfig{}).at("traffic").contains("entry_rates"));
  c.traffic.mode = TrafficMode::kBurst;
  try {
    c.Validate();
    ADD_FAILURE() << "burst traffic took entry rates";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("traffic.entry_rates: only with"), std::string::npos)
        << e.what();
  }
}

// timing.coordination_offsets (docs/design.md §18.2): "staggered" or a table
// of junctions, echoed both ways; a bad mode, an offset off the plan grid or
// not below T_c are refused naming the field.
TEST(Scenario, CoordinationOffsetsRoundTripAndStayOnThePlanGrid) {
  ScenarioConfig c = LoadScenario((ScenarioDir() / "grid3x3.toml").string());
  EXPECT_EQ(c.timing.coordination_offsets.mode, "in_phase");
  EXPECT_FALSE(ScenarioToJson(c).at("timing").contains("coordination_offsets"));
  for (const CoordinationOffsets& o :
       {CoordinationOffsets{"staggered", {}},
        CoordinationOffsets{"by_junction", {{"B1", 3.0}, {"-j.#1", 5.0}}}}) {
    c.timing.coordination_offsets = o;
    const std::string text = ScenarioToToml(c);
    EXPECT_EQ(LoadScenario(WriteScenario("offsets", text)), c) << text;
  }
  EXPECT_EQ(ScenarioToJson(c).at("timing").at("coordination_offsets").at("B1"), 3.0);
  // An empty table: every junction at 0, as in phase.
  EXPECT_EQ(LoadScenario(WriteScenario("offsets_empty", "[timing]\ncoordination_offsets = {}\n"))
                .timing.coordination_offsets,
            CoordinationOffsets{});
  EXPECT_MSG(
      ErrorOf([] {
        LoadScenario(WriteScenario("bad_mode", "[timing]\ncoordination_offsets = \"wave\"\n"));
      }),
      AllOf(HasSubstr("timing.coordination_offsets"), HasSubstr("\"wave\"")));
  EXPECT_MSG(
      ErrorOf([] {
        LoadScenario(WriteScenario(
            "off_grid", "[timing]\nplan_step_s = 1.0\ncoordination_offsets = { A0 = 1.5 }\n"));
      }),
      AllOf(HasSubstr("timing.coordination_offsets.A0"), HasSubstr("multiple")));
  EXPECT_MSG(ErrorOf([] {
               LoadScenario(WriteScenario(
                   "past_tc",
                   "[timing]\ncoordination_period_s = 6.0\ncoordination_offsets = { A0 = 6.0 }\n"));
             }),
             HasSubstr("timing.coordination_offsets.A0"));
}

// --- errors: one line naming the file, the field and the problem -----------

TEST(ScenarioErrors, MissingFile) {
  const std::string path = (intman::testing::BinaryDir() / "no_such_scenario.toml").string();
  EXPECT_MSG(ErrorOf([&] { LoadScenario(path); }),
             AllOf(HasSubstr(path), HasSubstr("does not exist")));
}

TEST(ScenarioErrors, MalformedTomlNamesFileAndLine) {
  const std::string path = WriteScenario("malformed", "name = \"x\"\n[timing\nplan_step_s = 1\n");
  const std::string msg = ErrorOf([&] { LoadScenario(path); });
  EXPECT_MSG(msg, AllOf(HasSubstr(path + ":2:"), HasSubstr("TOML syntax error")));
  EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
}

TEST(ScenarioErrors, UnknownKey) {
  const std::string msg = LoadError("unknown", "[traffic]\nmode = \"burst\"\nrate_per_lan = 0.1\n");
  EXPECT_MSG(msg, AllOf(HasSubstr("unknown.toml:3"), HasSubstr("'traffic.rate_per_lan'"),
                        HasSubstr("rate_per_lane")));
  EXPECT_MSG(LoadError("unknown_top", "colour = 1\n"), HasSubstr("unknown key 'colour'"));
  EXPECT_MSG(LoadError("unknown_sub", "[traffic.burst]\nperiod = 3\n"),
             HasSubstr("unknown key 'traffic.burst.period'"));
  EXPECT_MSG(LoadError("unknown_table", "[timings]\nhorizon_s = 3\n"),
             HasSubstr("unknown key 'timings'"));
}

TEST(ScenarioErrors, WrongTypeNamesKey) {
  EXPECT_MSG(LoadError("type1", "[timing]\nplan_step_s = \"1.0\"\n"),
             AllOf(HasSubstr("type1.toml:2"), HasSubstr("timing.plan_step_s"),
                   HasSubstr("expected a number, got a string")));
  EXPECT_MSG(LoadError("type2", "rear_end_check = 1\n"),
             AllOf(HasSubstr("rear_end_check"), HasSubstr("expected a boolean")));
  EXPECT_MSG(LoadError("type3", "[traffic]\nrates = [0.1, \"x\"]\n"),
             HasSubstr("traffic.rates[1]: expected a number"));
  EXPECT_MSG(LoadError("type4", "traffic = 3\n"), HasSubstr("traffic: expected a table"));
  EXPECT_MSG(LoadError("type5", "[robots]\nlane_vmax_mps = { a = 1.0 }\n"),
             HasSubstr("robots.lane_vmax_mps: key 'a' is not a lane id"));
  EXPECT_MSG(LoadError("type6", "seed = -3\n"), HasSubstr("seed: must be >= 0"));
  EXPECT_MSG(LoadError("type7", "[traffic]\nmode = \"bursty\"\n"),
             AllOf(HasSubstr("traffic.mode"), HasSubstr("'bursty'")));
  EXPECT_MSG(LoadError("type8", "parameter_mode = \"mixed\"\n"),
             AllOf(HasSubstr("parameter_mode"), HasSubstr("'mixed'")));
}

TEST(ScenarioErrors, NegativeRate) {
  EXPECT_MSG(LoadError("negrate", "[traffic]\nrate_per_lane = -0.1\n"),
             AllOf(HasSubstr("negrate.toml:2"), HasSubstr("traffic.rate_per_lane"),
                   HasSubstr(">= 0"), HasSubstr("-0.1")));
  EXPECT_MSG(
      LoadError("neglane", "[traffic.lane_rates]\n1 = 0.1\n4 = -2\n"),
      AllOf(HasSubstr("neglane.toml:3"), HasSubstr("traffic.lane_rates.4"), HasSubstr("-2")));
  EXPECT_MSG(LoadError("negburst", "[traffic.burst]\nlow_rate = -1\n"),
             HasSubstr("traffic.burst.low_rate"));
  EXPECT_MSG(LoadError("negsweep", "[traffic]\nrates = [0.1, -0.2]\n"),
             HasSubstr("traffic.rates[1]"));
}

TEST(ScenarioErrors, PlanStepMustDivideCoordinationPeriod) {
  const std::string msg = LoadError("hdiv", "[timing]\nplan_step_s = 0.7\nsim_step_s = 0.1\n");
  EXPECT_MSG(msg, AllOf(HasSubstr("hdiv.toml:2"), HasSubstr("timing.plan_step_s"),
                        HasSubstr("timing.coordination_period_s")));
  // 0.1 s and the reference's 1.0 s both work; so do steps that are inexact in binary.
  EXPECT_EQ(LoadError("h01", "[timing]\nplan_step_s = 0.1\nsim_step_s = 0.1\n"), "");
  EXPECT_EQ(LoadError("h03", "[timing]\nplan_step_s = 0.3\nsim_step_s = 0.1\n"), "");
}

TEST(ScenarioErrors, SimStepMustDividePlanStep) {
  EXPECT_MSG(LoadError("sdiv", "[timing]\nsim_step_s = 0.3\n"),
             AllOf(HasSubstr("sdiv.toml:2"), HasSubstr("timing.sim_step_s"),
                   HasSubstr("timing.plan_step_s")));
  EXPECT_MSG(LoadError("sbig", "[timing]\nsim_step_s = 2.0\n"), HasSubstr("timing.sim_step_s"));
}

TEST(ScenarioErrors, StepsMustBePositive) {
  EXPECT_MSG(LoadError("zero", "[timing]\nplan_step_s = 0\n"),
             AllOf(HasSubstr("timing.plan_step_s"), HasSubstr("> 0")));
  EXPECT_MSG(LoadError("negsim", "[timing]\nsim_step_s = -0.1\n"), HasSubstr("timing.sim_step_s"));
  EXPECT_MSG(LoadError("nanh", "[timing]\nhorizon_s = nan\n"), HasSubstr("timing.horizon_s"));
}

TEST(ScenarioErrors, OtherValueChecks) {
  EXPECT_MSG(LoadError("hor", "[timing]\nhorizon_s = 6.5\n"),
             AllOf(HasSubstr("timing.horizon_s"), HasSubstr("multiple")));
  EXPECT_MSG(LoadError("warm", "[timing]\nwarmup_s = 300\n"), HasSubstr("timing.warmup_s"));
  EXPECT_MSG(LoadError("umin", "[robots]\numin_mps2 = 2\n"), HasSubstr("robots.umin_mps2"));
  EXPECT_MSG(LoadError("prob", "[robots]\npriority_probabilities = [0.5, 0.5, 0.5, 0.5]\n"),
             AllOf(HasSubstr("robots.priority_probabilities"), HasSubstr("sum to 1")));
  EXPECT_MSG(LoadError("probn", "[robots]\npriorities = [1, 2]\n"),
             HasSubstr("robots.priority_probabilities"));
  EXPECT_MSG(LoadError("burstd", "[traffic.burst]\nhigh_duration_s = 40\n"),
             HasSubstr("traffic.burst.high_duration_s"));
  EXPECT_MSG(LoadError("choices", "[traffic.random]\nrate_choices = []\n"),
             HasSubstr("traffic.random.rate_choices"));
}

TEST(ScenarioErrors, ValidateAfterOverrideNamesSourceAndField) {
  ScenarioConfig c = LoadScenario((ScenarioDir() / "sim-1.toml").string());
  c.timing.plan_step_s = 4.0;  // e.g. from a command-line override
  const std::string msg = ErrorOf([&] { c.Validate(); });
  EXPECT_MSG(msg, AllOf(HasSubstr("sim-1.toml"), HasSubstr("timing.plan_step_s")));
  ScenarioConfig d;
  d.traffic.rate_per_lane = -1;
  EXPECT_MSG(ErrorOf([&] { d.Validate(); }), HasSubstr("scenario: traffic.rate_per_lane"));
}

}  // namespace
}  // namespace intman
