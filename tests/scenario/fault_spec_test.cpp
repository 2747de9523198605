// Faults in a scenario ([[faults]]) and in a faults file (docs/design.md §17):
// every kind read, written back and read again to the same list, and each
// bad input refused in one line naming the file, the line and faults[I].KEY.
#include "scenario/fault_spec.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include <nlohmann/json.hpp>

#include "run_helpers.hpp"
#include "scenario/scenario.hpp"
#include "util/input_error.hpp"

namespace intman {
namespace {

const char* const kFaults = R"(
[[faults]]
kind = "stall"
robot = 12
at_s = 100.0
duration_s = 10.0

[[faults]]
kind = "stall"
lane = 3
nth = 2
at_m = 4.5

[[faults]]
kind = "lag"
lane = 1
fraction = 0.5
at_s = 20

[[faults]]
kind = "closure"
lanes = [1, 5]
start_s = 60.0
end_s = 90.0
announce_s = 10.0

[[faults]]
kind = "closure"
lane = 2
from_m = -3.0
to_m = -2.0
start_s = 30.0

[[faults]]
kind = "random"
stall_rate = 0.001
stall_duration_s = [2.0, 4.0]
lag_rate = 0.002
lag_fraction = [0.4, 0.6]
end_s = 200.0
)";

std::string ErrorOf(const std::string& text) {
  try {
    ParseScenario(text, "bad.toml");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(FaultSpec, EveryKindIsReadAsWritten) {
  const ScenarioConfig sc = ParseScenario(std::string("fault_seed = 99\n") + kFaults, "f.toml");
  const auto& f = sc.faults.faults;
  ASSERT_EQ(f.size(), 6u);
  EXPECT_EQ(sc.faults.seed, 99u);
  EXPECT_EQ(f[0].kind, FaultKind::kStall);
  EXPECT_EQ(f[0].target.robot, 12);
  EXPECT_EQ(f[0].at_s, 100.0);
  EXPECT_EQ(f[0].duration_s, 10.0);
  EXPECT_EQ(f[1].target.lane, 3);
  EXPECT_EQ(f[1].target.nth, 2);
  EXPECT_EQ(f[1].at_m, 4.5);
  EXPECT_FALSE(f[1].duration_s.has_value());  // for good
  EXPECT_EQ(f[2].kind, FaultKind::kLag);
  EXPECT_EQ(f[2].fraction, 0.5);
  EXPECT_EQ(f[2].target.nth, 1);
  EXPECT_EQ(f[3].kind, FaultKind::kClosure);
  EXPECT_EQ(f[3].lanes, (std::vector<int>{1, 5}));
  EXPECT_EQ(f[3].announce_s, 10.0);
  EXPECT_EQ(f[4].lane, 2);
  EXPECT_EQ(f[4].from_m, -3.0);
  EXPECT_FALSE(f[4].announce_s.has_value());  // found when a robot is in it
  EXPECT_FALSE(f[4].end_s.has_value());
  EXPECT_EQ(f[5].kind, FaultKind::kRandom);
  EXPECT_EQ(f[5].stall_duration_s, (std::vector<double>{2.0, 4.0}));
  EXPECT_EQ(f[5].lag_duration_s, (std::vector<double>{10.0, 60.0}));  // the default
  EXPECT_EQ(f[5].source, "f.toml");
  EXPECT_EQ(f[5].index, 5);
}

TEST(FaultSpec, TheScenarioWriterWritesThemBackAndTheyReloadEqual) {
  const ScenarioConfig sc = ParseScenario(std::string("fault_seed = 99\n") + kFaults, "f.toml");
  const ScenarioConfig again = ParseScenario(ScenarioToToml(sc), "again.toml");
  EXPECT_EQ(again.faults, sc.faults);
  EXPECT_TRUE(again == sc);
  const nlohmann::json echo = ScenarioToJson(sc);
  ASSERT_TRUE(echo.contains("faults"));
  EXPECT_EQ(echo["faults"].size(), 6u);
  EXPECT_EQ(echo["fault_seed"], 99u);
  // A scenario without faults is echoed and written as before: no key.
  const ScenarioConfig plain = ParseScenario("", "plain.toml");
  EXPECT_FALSE(ScenarioToJson(plain).contains("faults"));
  EXPECT_EQ(ScenarioToToml(plain).find("fault"), std::string::npos);
  EXPECT_FALSE(plain == sc);
}

TEST(FaultSpec, AFaultsFileIsMergedAfterTheScenariosAndItsSeedWins) {
  const auto dir = testing::FreshTempDir("file");
  const auto path = (dir / "faults.toml").string();
  std::ofstream(path) << "fault_seed = 5\n[[faults]]\nkind = \"stall\"\nrobot = 3\n";
  const FaultList file = LoadFaultFile(path);
  ASSERT_EQ(file.faults.size(), 1u);
  EXPECT_EQ(file.faults[0].source, path);
  const ScenarioConfig sc = ParseScenario(std::string("fault_seed = 99\n") + kFaults, "f.toml");
  const FaultList merged = MergeFaults(sc.faults, file);
  ASSERT_EQ(merged.faults.size(), 7u);
  EXPECT_EQ(merged.faults[6].target.robot, 3);
  EXPECT_EQ(merged.seed, 5u);
  // Derived from the run's seed unless given, and not the run's seed itself.
  EXPECT_EQ(FaultSeed(FaultList{}, 7), FaultSeed(FaultList{}, 7));
  EXPECT_NE(FaultSeed(FaultList{}, 7), FaultSeed(FaultList{}, 8));
  EXPECT_NE(FaultSeed(FaultList{}, 7), 7u);
  EXPECT_EQ(FaultSeed(merged, 7), 5u);

  std::ofstream(path) << "[[faults]]\nkind = \"stall\"\nrobot = 3\n[timing]\nsim_step_s = 1\n";
  try {
    LoadFaultFile(path);
    ADD_FAILURE() << "a faults file with other tables was read";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(path + ":4: unknown key 'timing'"), std::string::npos)
        << e.what();
  }
  EXPECT_THROW(LoadFaultFile((dir / "none.toml").string()), InputError);
}

struct BadFault {
  std::string toml;     // one [[faults]] table's keys
  std::string message;  // what the error says, after "bad.toml:LINE: "
};

TEST(FaultSpec, EveryBadFaultIsOneLineNamingTheFileLineIndexAndKey) {
  const std::vector<BadFault> cases = {
      {"kind = \"wobble\"", "faults[1].kind: unknown kind 'wobble'"},
      {"robot = 3", "faults[1].kind: expected one of stall, lag, closure, random"},
      {"kind = \"stall\"\nrobot = 3\nspeed = 2", "faults[1].speed: unknown key for a stall"},
      {"kind = \"stall\"\nrobot = 3\nfraction = 0.5", "faults[1].fraction: unknown key"},
      {"kind = \"stall\"\nat_s = 3", "exactly one of robot (an id), lane (with nth) and lab_robot"},
      {"kind = \"stall\"\nrobot = 3\nlane = 2", "exactly one of robot (an id), lane"},
      {"kind = \"stall\"\nrobot = 3\nlab_robot = 2\nat_s = 1",
       "faults[1].lab_robot: a stall needs"},
      {"kind = \"stall\"\nlab_robot = 2", "faults[1].at_s: a stall of a lab robot needs at_s"},
      {"kind = \"stall\"\nlab_robot = 0\nat_s = 1", "faults[1].lab_robot: must be an integer >= 1"},
      {"kind = \"lag\"\nlab_robot = 2\nat_s = 1\nfraction = 0.5",
       "faults[1].lab_robot: unknown key for a lag fault"},
      {"kind = \"lag\"\nat_s = 3\nfraction = 0.5",
       "a lag needs exactly one of robot (an id) and lane"},
      {"kind = \"stall\"\nrobot = 3\nnth = 2", "faults[1].nth: needs lane"},
      {"kind = \"stall\"\nlane = 2\nnth = 0", "faults[1].nth: must be an integer >= 1, got 0"},
      {"kind = \"stall\"\nrobot = -1", "faults[1].robot: must be an integer >= 0"},
      {"kind = \"stall\"\nrobot = 1.5", "faults[1].robot: expected an integer"},
      {"kind = \"stall\"\nrobot = 3\nat_s = -2", "faults[1].at_s: must be >= 0, got -2"},
      {"kind = \"stall\"\nrobot = 3\nat_s = 1\nat_m = 2", "faults[1].at_m: give at_s or at_m"},
      {"kind = \"stall\"\nrobot = 3\nduration_s = 0", "faults[1].duration_s: must be > 0"},
      {"kind = \"stall\"\nrobot = 3\nat_s = nan", "faults[1].at_s: must be a finite number"},
      {"kind = \"stall\"\nrobot = 3\nat_s = \"x\"", "faults[1].at_s: expected a number"},
      {"kind = \"lag\"\nrobot = 3", "faults[1].fraction: a lag needs a fraction in (0, 1]"},
      {"kind = \"lag\"\nrobot = 3\nfraction = 0", "faults[1].fraction: must be in (0, 1], got 0"},
      {"kind = \"lag\"\nrobot = 3\nfraction = 1.5", "faults[1].fraction: must be in (0, 1]"},
      {"kind = \"closure\"\nstart_s = 1", "exactly one of lanes (their conflict zones)"},
      {"kind = \"closure\"\nlanes = []", "faults[1].lanes: expected a non-empty array"},
      {"kind = \"closure\"\nlanes = [0]", "faults[1].lanes: must be an integer >= 1, got 0"},
      {"kind = \"closure\"\nlanes = [1.5]", "faults[1].lanes: expected lane ids"},
      // Past int's range: refused, not narrowed to lane 1.
      {"kind = \"closure\"\nlanes = [4294967297]",
       "lanes: must be an integer >= 1, got 4294967297"},
      {"kind = \"stall\"\nlane = 4294967297", "faults[1].lane: must be an integer >= 1, got 42949"},
      {"kind = \"closure\"\nlane = 2\nfrom_m = 1", "faults[1].to_m: a stretch of a lane needs"},
      {"kind = \"closure\"\nlane = 2\nfrom_m = 1\nto_m = 1", "faults[1].to_m: must be > from_m"},
      {"kind = \"closure\"\nlanes = [1]\nfrom_m = 1", "faults[1].from_m: only with lane"},
      {"kind = \"closure\"\nlanes = [1]\nstart_s = 5\nend_s = 5", "faults[1].end_s: must be >"},
      {"kind = \"closure\"\nlanes = [1]\nannounce_s = -1", "faults[1].announce_s: must be >= 0"},
      {"kind = \"random\"", "faults[1].stall_rate: a random fault needs stall_rate or lag_rate"},
      {"kind = \"random\"\nlag_rate = -1", "faults[1].lag_rate: must be >= 0"},
      {"kind = \"random\"\nlag_rate = 1\nlag_fraction = [0.5, 1.5]", "faults[1].lag_fraction"},
      {"kind = \"random\"\nstall_rate = 1\nstall_duration_s = [3, 2]", "must have 0 < lo <= hi"},
      {"kind = \"random\"\nstall_rate = 1\nstall_duration_s = 3", "expected [lo, hi]"},
  };
  const std::string first = "[[faults]]\nkind = \"stall\"\nrobot = 1\n\n[[faults]]\n";
  for (const BadFault& c : cases) {
    const std::string message = ErrorOf(first + c.toml + "\n");
    EXPECT_NE(message.find("bad.toml:"), std::string::npos) << c.toml << " -> " << message;
    EXPECT_NE(message.find(c.message), std::string::npos) << c.toml << " -> " << message;
    EXPECT_EQ(message.find('\n'), std::string::npos) << message;
  }
  EXPECT_NE(ErrorOf("faults = 3\n").find("faults: expected an array of tables"), std::string::npos);
  EXPECT_NE(ErrorOf("fault_seed = -3\n").find("fault_seed: expected an integer"),
            std::string::npos);
  // The line of the key at fault.
  EXPECT_NE(ErrorOf(first + "kind = \"lag\"\nrobot = 2\nfraction = 2\n").find("bad.toml:8:"),
            std::string::npos);
}

}  // namespace
}  // namespace intman
