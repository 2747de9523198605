// The junction id in a run's files (issue 30, item 4; docs/design.md §10.2):
// legs.csv names the network's junction for every robot and agrees with
// robots.csv row by row, and summary.json's junctions gives, for the one
// junction, the run's own figures. Each world writes them as `intman run`
// does; the run is cut at the end of its window (drain_limit_s = 0), so that
// some robots have not entered or left, and their times are blank in both files.
#include <gtest/gtest.h>

#include <fstream>
#include <ostream>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "network/network.hpp"
#include "run_helpers.hpp"
#include "util/data_paths.hpp"

namespace intman {
namespace {

using testing::FreshTempDir;
using testing::IntmanExe;
using testing::RunCommand;
using testing::Slurp;
using testing::SourceDir;

using Rows = std::vector<std::vector<std::string>>;

// Every line of a CSV file split at its commas (these files quote nothing),
// the header first; an empty last field kept.
Rows ReadCsv(const std::filesystem::path& path) {
  Rows rows;
  std::istringstream lines(Slurp(path));
  for (std::string line; std::getline(lines, line);) {
    std::vector<std::string>& row = rows.emplace_back();
    std::istringstream fields(line);
    for (std::string field; std::getline(fields, field, ',');) row.push_back(field);
    if (!line.empty() && line.back() == ',') row.emplace_back();
  }
  return rows;
}

struct World {
  std::string name;  // of the test
  std::string backend, policy;
  int exit_code = 0;  // 3 where the world's own logic breaks (6) (sumo-native)
};
void PrintTo(const World& w, std::ostream* os) { *os << w.name; }

class LegsOutput : public ::testing::TestWithParam<World> {};

// Sim-2 at 0.1 robots/lane/s for a 40 s window, and no drain.
std::filesystem::path CutRun(const World& world, const std::filesystem::path& dir) {
  std::string scenario = Slurp(SourceDir() / "scenarios" / "sim-2.toml");
  const std::string drain = "drain_limit_s = 600.0";
  const size_t at = scenario.find(drain);
  EXPECT_NE(at, std::string::npos) << "sim-2.toml has no " << drain;
  if (at != std::string::npos) scenario.replace(at, drain.size(), "drain_limit_s = 0.0");
  std::ofstream(dir / "cut.toml") << scenario;
  const auto out = dir / "run";
  const auto r = RunCommand(IntmanExe() + " run --quiet --backend " + world.backend + " --policy " +
                            world.policy + " --scenario " + (dir / "cut.toml").string() +
                            " --rate 0.1 --seed 3 --duration 40 --warmup 10 --out " + out.string());
  EXPECT_EQ(r.exit_code, world.exit_code) << r.output;
  return out;
}

TEST_P(LegsOutput, NameTheNetworksJunctionAndAgreeWithRobotsCsvAndTheSummary) {
  const std::string junction =
      LoadNetwork(ResolveNetworkPath("@warehouse")).junctions.at(0).junction_id;
  ASSERT_FALSE(junction.empty());
  const auto out = CutRun(GetParam(), FreshTempDir(GetParam().name));
  const Rows legs = ReadCsv(out / "legs.csv");
  const Rows robots = ReadCsv(out / "robots.csv");
  ASSERT_FALSE(legs.empty());
  EXPECT_EQ(legs[0], (std::vector<std::string>{"robot", "junction", "lane", "t_arrival", "t_enter",
                                               "t_exit", "t_coord"}));
  ASSERT_EQ(legs.size(), robots.size());  // one leg per robot: one junction
  ASSERT_GT(legs.size(), 20u);
  int blank_exits = 0;
  for (size_t i = 1; i < legs.size(); ++i) {
    ASSERT_EQ(legs[i].size(), 7u) << "legs.csv line " << i + 1;
    ASSERT_EQ(robots[i].size(), 13u) << "robots.csv line " << i + 1;
    // robot, lane; robots.csv's t_arrival, t_enter, t_exit, t_coord: columns 6, 9, 10, 8.
    EXPECT_EQ(legs[i][0], robots[i][0]) << "line " << i + 1;
    EXPECT_EQ(legs[i][1], junction) << "line " << i + 1;
    EXPECT_EQ(legs[i][2], robots[i][1]) << "line " << i + 1;
    EXPECT_EQ(legs[i][3], robots[i][6]) << "line " << i + 1;
    EXPECT_EQ(legs[i][4], robots[i][9]) << "line " << i + 1;
    EXPECT_EQ(legs[i][5], robots[i][10]) << "line " << i + 1;
    EXPECT_EQ(legs[i][6], robots[i][8]) << "line " << i + 1;
    blank_exits += legs[i][5].empty();
  }
  EXPECT_GT(blank_exits, 0) << "the cut run left every robot out: nothing blank to compare";

  const auto s = nlohmann::json::parse(Slurp(out / "summary.json"));
  ASSERT_TRUE(s.contains("junctions")) << s.dump(2);
  ASSERT_EQ(s["junctions"].size(), 1u) << s["junctions"];
  const auto& j = s["junctions"][0];
  EXPECT_EQ(j["id"], junction);
  EXPECT_EQ(j["robots_admitted"], legs.size() - 1);
  for (const char* key : {"robots_admitted", "robots_exited", "counted_robots", "counted_exited",
                          "objective", "ttc_weighted", "throughput"})
    EXPECT_EQ(j[key], s[key]) << key;
}

INSTANTIATE_TEST_SUITE_P(Worlds, LegsOutput,
                         ::testing::Values(World{"kinematic", "kinematic", "ttr"},
                                           World{"sumo", "sumo", "ttr"},
                                           World{"sumo_native", "sumo", "sumo-native", 3}),
                         [](const ::testing::TestParamInfo<World>& w) { return w.param.name; });

}  // namespace
}  // namespace intman
