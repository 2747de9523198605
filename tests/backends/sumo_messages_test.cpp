// What the SUMO backend says: an option SUMO rejects, an option that intman
// sets itself, and an error of libsumo during a run are each one line
// "intman: error: ..." with no output directory; a default run prints none
// of SUMO's warnings.
#include <gtest/gtest.h>

#include <fstream>
#include <regex>
#include <string>
#include <vector>

#include "run_helpers.hpp"

namespace intman {
namespace {

namespace fs = std::filesystem;
using testing::FreshTempDir;
using testing::IntmanExe;
using testing::RunCommand;

std::string IntmanRun(const std::string& args) { return IntmanExe() + " run --quiet " + args; }

size_t Lines(const std::string& text) {
  size_t n = 0;
  for (const char ch : text) n += ch == '\n' ? 1 : 0;
  return n;
}

TEST(SumoMessages, AnOptionSumoDoesNotKnowIsOneLine) {
  const fs::path dir = FreshTempDir("sumo_messages_unknown_option");
  const auto r = RunCommand(
      IntmanRun("--duration 30 --warmup 5 --out " + (dir / "o").string() + " -- --no-such-option"));
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_EQ(r.output,
            "intman: error: SUMO option --no-such-option: No option with the name "
            "'no-such-option' exists.\n");
  EXPECT_FALSE(fs::exists(dir / "o"));
}

TEST(SumoMessages, AnOptionIntmanSetsItselfPointsToIntmansOwn) {
  const fs::path dir = FreshTempDir("sumo_messages_owned_option");
  struct Case {
    std::string args, option, hint;
  };
  const std::vector<Case> cases = {
      {"--step-length 0.5", "--step-length", "use intman's --sim-step"},
      {"--step-length=0.5", "--step-length", "use intman's --sim-step"},
      {"--seed 3", "--seed", "use intman's --seed"},
      {"--srand 3", "--srand", "use intman's --seed"},
      {"--net-file x.net.xml", "--net-file", "the network is the scenario's"},
      {"-n x.net.xml", "-n", "the network is the scenario's"},
      {"--time-to-teleport 5", "--time-to-teleport", "never be teleported"},
      {"--collision.action teleport", "--collision.action", "registers every collision"},
  };
  for (const Case& c : cases) {
    const auto r = RunCommand(
        IntmanRun("--duration 30 --warmup 5 --out " + (dir / "o").string() + " -- " + c.args));
    EXPECT_EQ(r.exit_code, 2) << c.args << ": " << r.output;
    EXPECT_EQ(Lines(r.output), 1u) << c.args << ": " << r.output;
    EXPECT_EQ(
        r.output.rfind("intman: error: SUMO option " + c.option + ": intman sets it itself; ", 0),
        0u)
        << c.args << ": " << r.output;
    EXPECT_NE(r.output.find(c.hint), std::string::npos) << c.args << ": " << r.output;
    EXPECT_FALSE(fs::exists(dir / "o")) << c.args;
  }
}

TEST(SumoMessages, ALibsumoErrorDuringARunIsOneLineNamingTheRobotAndTheTime) {
  // Another vehicle called r1 already drives in SUMO when robot 1 is added:
  // libsumo's Vehicle.add throws.
  const fs::path dir = FreshTempDir("sumo_messages_libsumo_error");
  std::ofstream(dir / "clash.rou.xml") << "<routes>\n  <route id=\"other\" edges=\"n_in s_out\"/>\n"
                                          "  <vehicle id=\"r1\" route=\"other\" depart=\"0\"/>\n"
                                          "</routes>\n";
  const auto r = RunCommand(IntmanRun("--duration 30 --warmup 5 --out " + (dir / "o").string() +
                                      " -- --route-files " + (dir / "clash.rou.xml").string()));
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_TRUE(std::regex_match(r.output, std::regex("intman: error: SUMO: t = [0-9]+\\.[0-9] s, "
                                                    "robot 1: The vehicle 'r1' to add already "
                                                    "exists\\.\n")))
      << r.output;
  EXPECT_FALSE(fs::exists(dir / "o"));
}

TEST(SumoMessages, ADefaultRunPrintsNoneOfSumosWarnings) {
  // SUMO 1.15 warned "Suspicious right_before_left junction 'c'." 15-40
  // times in a default run (robots waiting on every approach); the backend
  // leaves that one message out.
  const fs::path dir = FreshTempDir("sumo_messages_no_warning");
  for (const std::string scenario : {"default", "long-approach", "lab"}) {
    const auto r = RunCommand(
        IntmanRun("--scenario " + scenario + " --duration 120 --out " + (dir / scenario).string()));
    EXPECT_EQ(r.exit_code, 0) << scenario << ": " << r.output;
    // ("Warning:", since the test's own name is in the run directory's path)
    EXPECT_EQ(r.output.find("Warning:"), std::string::npos) << scenario << ": " << r.output;
    EXPECT_EQ(Lines(r.output), 2u) << scenario << ": " << r.output;  // the summary and "-> DIR"
  }
}

}  // namespace
}  // namespace intman
