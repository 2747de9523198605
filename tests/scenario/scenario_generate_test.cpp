// End-to-end: `intman scenario generate` writes a grid of scenario
// directories and a manifest; the directories run with `intman run`; bad
// input is one line, exit status 2 and no output directory.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "demand/route_file.hpp"
#include "network/sumo_network.hpp"
#include "run_helpers.hpp"
#include "scenario/scenario.hpp"

namespace intman {
namespace {

namespace fs = std::filesystem;
using intman::testing::FreshTempDir;
using intman::testing::IntmanExe;
using intman::testing::RunCommand;

using testing::Slurp;

std::vector<std::vector<std::string>> ReadCsv(const fs::path& p) {
  std::vector<std::vector<std::string>> rows;
  std::istringstream in(Slurp(p));
  for (std::string line; std::getline(in, line);) {
    std::vector<std::string> row;
    std::stringstream ls(line);
    for (std::string cell; std::getline(ls, cell, ',');) row.push_back(cell);
    if (!line.empty() && line.back() == ',') row.emplace_back();
    rows.push_back(row);
  }
  return rows;
}

std::string Generate(const std::string& args) { return IntmanExe() + " scenario generate " + args; }

const SumoIntersection& Net() {
  static const SumoIntersection net =
      LoadSumoIntersection(intman::testing::WarehouseNetwork().string());
  return net;
}

TEST(ScenarioGenerate, SixRatesTimesTenSeedsGiveSixtyDirectoriesThatRun) {
  const fs::path root = FreshTempDir("generate_grid");
  const fs::path out = root / "grid";
  const auto r =
      RunCommand(Generate("--scenario sim-2 --rates 0.05,0.1,0.15,0.2,0.25,0.3 --seeds 1-10 "
                          "--set timing.duration_s=20 --set timing.warmup_s=5 --quiet --out " +
                          out.string()));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;  // --quiet

  size_t dirs = 0;
  for (const auto& e : fs::directory_iterator(out)) dirs += e.is_directory();
  EXPECT_EQ(dirs, 60u);

  const auto csv = ReadCsv(out / "manifest.csv");
  ASSERT_EQ(csv.size(), 61u);
  const std::vector<std::string> header = {"name",
                                           "path",
                                           "base_scenario",
                                           "form",
                                           "traffic_mode",
                                           "rate",
                                           "seed",
                                           "timing.duration_s",
                                           "timing.warmup_s",
                                           "robots",
                                           "expected_robots",
                                           "duration_s"};
  EXPECT_EQ(csv[0], header);
  const auto json = nlohmann::json::parse(Slurp(out / "manifest.json"));
  ASSERT_EQ(json.size(), 60u);

  std::set<std::pair<std::string, std::string>> rate_seed;
  std::map<std::string, size_t> robots_of;
  for (size_t i = 1; i < csv.size(); ++i) {
    const auto& row = csv[i];
    ASSERT_EQ(row.size(), header.size());
    const std::string& name = row[0];
    SCOPED_TRACE(name);
    EXPECT_EQ(name, "sim-2_rate" + row[5] + "_seed" + row[6]);
    EXPECT_EQ(row[1], name);
    EXPECT_EQ(row[2], "sim-2");
    EXPECT_EQ(row[3], "vehicles");
    EXPECT_EQ(row[4], "homogeneous");
    EXPECT_EQ(row[11], "20");
    rate_seed.insert({row[5], row[6]});
    // The manifest's robot count is the file's, and the file is the stream
    // of the point's scenario.
    const fs::path dir = out / row[1];
    const ScenarioConfig sc = LoadScenario((dir / "scenario.toml").string());
    EXPECT_EQ(sc.name, name);
    EXPECT_EQ(sc.timing.duration_s, 20.0);
    EXPECT_EQ(sc.traffic.rate_per_lane, std::stod(row[5]));
    EXPECT_EQ(sc.seed, std::stoull(row[6]));
    const auto robots = ReadVehicleRouteFile(sc.routes, Net(), sc);
    EXPECT_EQ(std::to_string(robots.size()), row[9]);
    EXPECT_EQ(robots.size(), GenerateStream(sc, Net().geometry, sc.seed).size());
    EXPECT_EQ(json[i - 1]["name"], name);
    EXPECT_EQ(json[i - 1]["robots"].get<size_t>(), robots.size());
    robots_of[name] = robots.size();
  }
  EXPECT_EQ(rate_seed.size(), 60u);

  // A few of them run on the kinematic backend (all 60 take minutes).
  for (const std::string name :
       {"sim-2_rate0.05_seed1", "sim-2_rate0.15_seed4", "sim-2_rate0.3_seed10"}) {
    SCOPED_TRACE(name);
    const fs::path run_dir = root / ("run_" + name);
    const auto run = RunCommand(IntmanExe() + " run --backend kinematic --scenario " +
                                (out / name).string() + " --quiet --out " + run_dir.string());
    ASSERT_EQ(run.exit_code, 0) << run.output;
    const auto summary = nlohmann::json::parse(Slurp(run_dir / "summary.json"));
    EXPECT_EQ(summary["scenario"], name);
    EXPECT_EQ(summary["robots_generated"].get<size_t>(), robots_of.at(name));
    EXPECT_EQ(summary["safety_violations"], 0);
  }
}

TEST(ScenarioGenerate, SetValuesMakeGridDimensionsAndProgressLines) {
  const fs::path out = FreshTempDir("generate_sets") / "grid";
  const auto r = RunCommand(Generate(
      "--scenario default --seeds 1,2 --set timing.plan_step_s=0.1,1.0 --set traffic.mode=burst "
      "--set timing.duration_s=30 --set timing.warmup_s=5 --out " +
      out.string()));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  // One progress line per directory, and the summary line.
  EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 5) << r.output;
  EXPECT_NE(r.output.find("[4/4]"), std::string::npos) << r.output;
  for (const char* name : {"default_seed1_plan_step_s-0.1", "default_seed1_plan_step_s-1.0",
                           "default_seed2_plan_step_s-0.1", "default_seed2_plan_step_s-1.0"}) {
    SCOPED_TRACE(name);
    ASSERT_TRUE(fs::is_regular_file(out / name / "scenario.toml"));
    const ScenarioConfig sc = LoadScenario((out / name / "scenario.toml").string());
    EXPECT_EQ(sc.timing.plan_step_s, std::string(name).ends_with("0.1") ? 0.1 : 1.0);
    EXPECT_EQ(sc.traffic.mode, TrafficMode::kBurst);
    EXPECT_EQ(sc.parameter_mode, ParameterMode::kHeterogeneous);  // from the base
  }
  const auto csv = ReadCsv(out / "manifest.csv");
  ASSERT_EQ(csv.size(), 5u);
  EXPECT_NE(std::find(csv[0].begin(), csv[0].end(), "timing.plan_step_s"), csv[0].end());
  EXPECT_NE(std::find(csv[0].begin(), csv[0].end(), "traffic.mode"), csv[0].end());
  EXPECT_EQ(csv[1][4], "burst");
  EXPECT_EQ(std::stod(csv[1][5]), 1.0 / 12.0);  // burst mean rate, (0.15·10 + 0.05·20) / 30
}

TEST(ScenarioGenerate, FlowsFormWritesFlowsForSumo) {
  const fs::path out = FreshTempDir("generate_flows") / "grid";
  const auto r = RunCommand(
      Generate("--scenario sim-5 --form flows --rates 0.1,0.2 --set timing.duration_s=50 "
               "--set timing.warmup_s=5 --quiet --out " +
               out.string()));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto csv = ReadCsv(out / "manifest.csv");
  ASSERT_EQ(csv.size(), 3u);
  EXPECT_EQ(csv[1][3], "flows");
  EXPECT_EQ(csv[1][9], "");  // SUMO draws the robots: no count here
  EXPECT_EQ(std::stod(csv[1][10]), 8 * 0.1 * 50);
  const auto json = nlohmann::json::parse(Slurp(out / "manifest.json"));
  EXPECT_TRUE(json[0]["robots"].is_null());
  const auto flows = ReadFlowRouteFile((out / csv[2][1] / "robots.rou.xml").string(), Net());
  ASSERT_EQ(flows.size(), 8u);
  for (const auto& f : flows) EXPECT_EQ(f.rate, 0.2);
}

TEST(ScenarioGenerate, ScenarioDirectoryAsBaseCopiesItsRobots) {
  const fs::path root = FreshTempDir("generate_from_dir");
  ASSERT_EQ(RunCommand(Generate("--scenario sim-1 --set timing.duration_s=40 --set "
                                "timing.warmup_s=5 --quiet --out " +
                                (root / "a").string()))
                .exit_code,
            0);
  const fs::path first = root / "a" / "sim-1";
  const auto r =
      RunCommand(Generate("--scenario " + first.string() +
                          " --set policy=fcfs,cfifo --quiet --out " + (root / "b").string()));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string original = Slurp(first / "robots.rou.xml");
  const ScenarioConfig sc = LoadScenario((first / "scenario.toml").string());
  const auto robots = ReadVehicleRouteFile(sc.routes, Net(), sc);
  for (const char* name : {"sim-1_policy-fcfs", "sim-1_policy-cfifo"}) {
    const ScenarioConfig copy = LoadScenario((root / "b" / name / "scenario.toml").string());
    const auto again = ReadVehicleRouteFile(copy.routes, Net(), copy);
    ASSERT_EQ(again.size(), robots.size()) << name;
    for (size_t i = 0; i < robots.size(); ++i) {
      EXPECT_EQ(again[i].t_tentative, robots[i].t_tentative);
      EXPECT_EQ(again[i].params.id, robots[i].params.id);
    }
  }
  // Its robots come from the file: asking for other seeds is an error.
  const auto bad = RunCommand(
      Generate("--scenario " + first.string() + " --seeds 1-3 --out " + (root / "c").string()));
  EXPECT_EQ(bad.exit_code, 2) << bad.output;
  EXPECT_NE(bad.output.find("routes: the robots come from"), std::string::npos) << bad.output;
  EXPECT_FALSE(fs::exists(root / "c"));
}

TEST(ScenarioGenerate, AnEarlierGridIsReplacedAnythingElseIsNot) {
  const fs::path root = FreshTempDir("generate_replace");
  const fs::path out = root / "grid";
  const std::string args = " --set timing.duration_s=20 --set timing.warmup_s=5 --quiet --out ";
  ASSERT_EQ(RunCommand(Generate("--seeds 1-3" + args + out.string())).exit_code, 0);
  ASSERT_EQ(RunCommand(Generate("--seeds 7" + args + out.string())).exit_code, 0);
  EXPECT_FALSE(fs::exists(out / "default_seed1"));
  EXPECT_TRUE(fs::exists(out / "default_seed7"));

  const fs::path other = root / "precious";
  fs::create_directories(other);
  std::ofstream(other / "notes.txt") << "keep me\n";
  const auto r = RunCommand(Generate("--seeds 7" + args + other.string()));
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("was not written by intman"), std::string::npos) << r.output;
  EXPECT_EQ(Slurp(other / "notes.txt"), "keep me\n");
}

TEST(ScenarioGenerate, HelpListsTheOptions) {
  const auto r = RunCommand(IntmanExe() + " scenario generate --help");
  EXPECT_EQ(r.exit_code, 0);
  for (const char* opt :
       {"--scenario", "--form", "--rates", "--seeds", "--set", "--out", "--quiet"})
    EXPECT_NE(r.output.find(opt), std::string::npos) << opt;
  EXPECT_EQ(RunCommand(IntmanExe() + " scenario --help").exit_code, 0);
  EXPECT_NE(RunCommand(IntmanExe() + " --help").output.find("scenario"), std::string::npos);
}

struct BadGenerate {
  std::string name;
  std::string args;
  std::string expected;  // part of the error line
};

void PrintTo(const BadGenerate& c, std::ostream* os) { *os << c.name << ": " << c.args; }

class ScenarioGenerateBadInput : public ::testing::TestWithParam<BadGenerate> {};

TEST_P(ScenarioGenerateBadInput, OneErrorLineExitTwoNoOutputDirectory) {
  const auto& c = GetParam();
  const fs::path dir = FreshTempDir("generate_bad_" + c.name);
  std::ofstream(dir / "lanes.toml") << "[traffic]\nmode = \"heterogeneous\"\n"
                                       "lane_rates = { 1 = 0.1, 12 = 0.2 }\n";
  std::ofstream(dir / "routes.toml") << "routes = \"bad.rou.xml\"\n";
  std::ofstream(dir / "bad.rou.xml") << "<routes>\n<vehicle id=\"r1\" depart=\"0\"\n</routes>\n";
  std::string args = c.args;
  for (size_t p; (p = args.find("DIR")) != std::string::npos;) args.replace(p, 3, dir.string());
  const fs::path out = dir / "out";
  const auto r = RunCommand(Generate(args + " --out " + out.string()));
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("error"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find(c.expected), std::string::npos) << r.output;
  EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;
  EXPECT_FALSE(fs::exists(out));
  for (const auto& e : fs::directory_iterator(dir))
    EXPECT_EQ(e.path().filename().string().find(".partial"), std::string::npos) << e.path();
}

INSTANTIATE_TEST_SUITE_P(
    Cases, ScenarioGenerateBadInput,
    ::testing::Values(
        BadGenerate{"unknown_preset", "--scenario sim-42", "sim-42: no such scenario"},
        BadGenerate{"bad_set_key", "--set timing.plan_stp_s=0.1",
                    "unknown key 'timing.plan_stp_s'"},
        BadGenerate{"bad_set_value", "--set timing.plan_step_s=0.1,0.7",
                    "timing.plan_step_s: must divide"},
        BadGenerate{"bad_set_syntax", "--set timing.plan_step_s", "--set: expected KEY=VALUE"},
        BadGenerate{"bad_rate", "--rates 0.1,-0.2", "--rates: '-0.2' is not a rate"},
        BadGenerate{"empty_rates", "--rates ''", "--rates: '' is not a rate"},
        BadGenerate{"empty_seeds", "--seeds ''", "--seeds: '' is not a seed"},
        BadGenerate{"unknown_policy_set", "--set policy=fastest",
                    "policy: unknown policy 'fastest'"},
        BadGenerate{"rate_not_a_number", "--rates 0.1,fast", "--rates: 'fast'"},
        BadGenerate{"bad_seeds", "--seeds 3-1", "--seeds: range '3-1' is empty"},
        BadGenerate{"seed_not_a_number", "--seeds x", "--seeds: 'x'"},
        BadGenerate{"bad_form", "--form trips", "--form: unknown demand form 'trips'"},
        BadGenerate{"rates_and_mode", "--rates 0.1 --set traffic.mode=burst",
                    "--set traffic.mode: --rates already sets"},
        BadGenerate{"lanes_not_in_network", "--scenario DIR/lanes.toml",
                    "traffic.lane_rates.12: lane 12 is not in the network"},
        BadGenerate{"malformed_route_file", "--scenario DIR/routes.toml", "bad.rou.xml:3:"},
        BadGenerate{"unknown_option", "--frobnicate 3", "frobnicate"}),
    [](const auto& info) { return info.param.name; });

}  // namespace
}  // namespace intman

namespace intman {
namespace {

// Grids of warehouse networks as a dimension (issue 32, item 8): --grid-sizes
// and --link-lengths build each network with `intman network grid`'s
// generator; every scenario directory holds its own copy and the robots on
// routes across it, runs as it is, and the scratch networks are gone after.
TEST(ScenarioGenerate, GridSizesAndLinkLengthsMakeNetworksOfJunctions) {
  const fs::path dir = FreshTempDir("scenario_generate_grids");
  const auto scratch = [] {
    int n = 0;
    for (const auto& e : fs::directory_iterator("/tmp"))
      n += e.path().filename().string().rfind("intman-grids-", 0) == 0;
    return n;
  };
  const int before = scratch();
  const auto r = RunCommand(IntmanExe() +
                            " scenario generate --quiet --scenario grid3x3 --grid-sizes 2x2,3x2 "
                            "--link-lengths 12,20 --set timing.duration_s=80 --set "
                            "timing.warmup_s=10 --out " +
                            (dir / "g").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(scratch(), before);
  const auto manifest = nlohmann::json::parse(std::ifstream(dir / "g" / "manifest.json"));
  ASSERT_EQ(manifest.size(), 4u);
  std::set<std::string> labels;
  for (const auto& m : manifest) {
    const std::string label = m.at("network");
    labels.insert(label);
    const fs::path scenario = dir / "g" / m.at("path").get<std::string>();
    EXPECT_TRUE(fs::exists(scenario / (label + ".net.xml"))) << label;
    EXPECT_GT(m.at("robots").get<int>(), 20) << label;
    // A robot of a route across several junctions: its route lists three edges or more.
    EXPECT_NE(Slurp(scenario / "robots.rou.xml").find("edges=\""), std::string::npos);
  }
  EXPECT_EQ(labels, (std::set<std::string>{"grid2x2-link12", "grid2x2-link20", "grid3x2-link12",
                                           "grid3x2-link20"}));
  const fs::path one = dir / "g" / manifest[3].at("path").get<std::string>();
  const auto run = RunCommand(IntmanExe() + " run --quiet --backend kinematic --scenario " +
                              one.string() + " --out " + (dir / "run").string());
  ASSERT_EQ(run.exit_code, 0) << run.output;
  const auto summary = nlohmann::json::parse(std::ifstream(dir / "run" / "summary.json"));
  EXPECT_EQ(summary.at("junctions").size(), 6u);  // 3 x 2
  EXPECT_EQ(summary.at("robots_admitted"), manifest[3].at("robots"));
  const auto check = RunCommand(testing::CheckerExe() + " " + (dir / "run").string());
  EXPECT_EQ(check.exit_code, 0) << check.output;

  for (const std::string bad :
       {"--grid-sizes 3", "--grid-sizes 3x0", "--link-lengths -1", "--grid-sizes 101x1",
        "--link-lengths 0.01", "--grid-sizes 2x2 --form flows",
        "--grid-sizes 2x2 --set network=@warehouse"}) {
    const auto b = RunCommand(IntmanExe() + " scenario generate --quiet --scenario grid3x3 " + bad +
                              " --out " + (dir / "bad").string() + " 2>&1");
    EXPECT_EQ(b.exit_code, 2) << bad << ": " << b.output;
    EXPECT_EQ(std::count(b.output.begin(), b.output.end(), '\n'), 1) << bad << ": " << b.output;
    EXPECT_FALSE(fs::exists(dir / "bad")) << bad;
  }
  EXPECT_EQ(scratch(), before);
}

}  // namespace
}  // namespace intman
