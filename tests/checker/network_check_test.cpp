// The independent checker on a network's run (junctions.json; see
// docs/design.md §18.4): a run of the 3 x 3 grid passes, with its hand-overs and the pairs
// across links counted; each way of breaking what lies between junctions is
// found (a jump at a hand-over, a hand-over no link explains, a follower too
// close behind a leader past the split, a leg that does not follow the
// links), and a junction's own checks name the junction.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "intman_check/checker.hpp"
#include "run_helpers.hpp"

namespace intman {
namespace {

namespace fs = std::filesystem;
using intman_check::Kind;
using testing::FreshTempDir;
using testing::IntmanExe;
using testing::RunCommand;
using testing::Slurp;

using Csv = std::vector<std::vector<std::string>>;

Csv ReadCsv(const fs::path& path) {
  Csv rows;
  std::istringstream lines(Slurp(path));
  for (std::string line; std::getline(lines, line);) {
    std::vector<std::string>& row = rows.emplace_back();
    std::istringstream fields(line);
    for (std::string f; std::getline(fields, f, ',');) row.push_back(f);
    if (!line.empty() && line.back() == ',') row.emplace_back();
  }
  return rows;
}

void WriteCsv(const fs::path& path, const Csv& rows) {
  std::ofstream out(path);
  for (const auto& row : rows) {
    for (size_t i = 0; i < row.size(); ++i) out << (i ? "," : "") << row[i];
    out << '\n';
  }
}

int Column(const Csv& csv, const std::string& name) {
  for (size_t i = 0; i < csv.front().size(); ++i)
    if (csv.front()[i] == name) return static_cast<int>(i);
  ADD_FAILURE() << "no column " << name;
  return 0;
}

// A run of the grid in the test's own directory (each test changes its own).
fs::path GridRun(const std::string& name) {
  const fs::path d = FreshTempDir("network_check_" + name) / "run";
  const auto r = RunCommand(IntmanExe() +
                            " run --quiet --backend kinematic --scenario grid3x3 --rate 0.08 "
                            "--duration 60 --warmup 10 --seed 2 --out " +
                            d.string());
  EXPECT_EQ(r.exit_code, 0) << r.output;
  return d;
}

// The rows of trajectories.csv where a robot is first seen at a junction
// after another one: (index of the row before, index of the row).
std::vector<std::pair<size_t, size_t>> HandOvers(const Csv& rows) {
  const int robot = Column(rows, "robot"), junction = Column(rows, "junction");
  std::map<std::string, size_t> last;
  std::vector<std::pair<size_t, size_t>> out;
  for (size_t n = 1; n < rows.size(); ++n) {
    const auto it = last.find(rows[n][robot]);
    if (it != last.end() && rows[it->second][junction] != rows[n][junction])
      out.emplace_back(it->second, n);
    last[rows[n][robot]] = n;
  }
  return out;
}

TEST(NetworkCheck, AGridRunPassesWithItsHandOversAndLinkPairsCounted) {
  const auto report = intman_check::CheckRunDirectory(GridRun("clean"));
  EXPECT_TRUE(report.ok()) << intman_check::FormatReport(report);
  EXPECT_GT(report.hand_overs, 20u);
  EXPECT_GT(report.link_pairs_tested, 100u);
  EXPECT_EQ(report.lanes, 72u);  // 9 junctions of 8 lanes
}

TEST(NetworkCheck, AJumpAtAHandOverBreaksTheDynamicsAcrossIt) {
  const fs::path dir = GridRun("jump");
  Csv rows = ReadCsv(dir / "trajectories.csv");
  const auto hand = HandOvers(rows);
  ASSERT_FALSE(hand.empty());
  const int x = Column(rows, "x");
  rows[hand.front().second][x] = std::to_string(std::stod(rows[hand.front().second][x]) + 0.3);
  WriteCsv(dir / "trajectories.csv", rows);
  const auto report = intman_check::CheckRunDirectory(dir);
  ASSERT_GT(report.count(Kind::kDynamics), 0u);
  bool across = false;
  for (const auto& v : report[Kind::kDynamics].examples)
    across |= v.detail.find("handed from junction") != std::string::npos;
  EXPECT_TRUE(across) << intman_check::FormatReport(report);
}

TEST(NetworkCheck, AHandOverThatNoLinkExplainsIsFound) {
  const fs::path dir = GridRun("no_link");
  const Csv rows = ReadCsv(dir / "trajectories.csv");
  const auto hand = HandOvers(rows);
  ASSERT_FALSE(hand.empty());
  const std::string from = rows[hand.front().first][Column(rows, "junction")];
  const std::string lane = rows[hand.front().first][Column(rows, "lane")];
  nlohmann::json j = nlohmann::json::parse(Slurp(dir / "junctions.json"));
  auto& links = j["links"];
  const size_t before = links.size();
  for (auto it = links.begin(); it != links.end();)
    if ((*it)["from_junction"] == from && std::to_string((*it)["from_lane"].get<int>()) == lane)
      it = links.erase(it);
    else
      ++it;
  ASSERT_EQ(links.size(), before - 1);
  std::ofstream(dir / "junctions.json") << j.dump(2);
  const auto report = intman_check::CheckRunDirectory(dir);
  EXPECT_GT(report.count(Kind::kConsistency), 0u) << intman_check::FormatReport(report);
  const std::string text = intman_check::FormatReport(report);
  EXPECT_NE(text.find("which no link of junctions.json joins"), std::string::npos) << text;
}

TEST(NetworkCheck, AFollowerTooCloseBehindALeaderPastTheSplitIsFound) {
  const fs::path dir = GridRun("too_close");
  Csv rows = ReadCsv(dir / "trajectories.csv");
  const nlohmann::json j = nlohmann::json::parse(Slurp(dir / "junctions.json"));
  const int t = Column(rows, "t"), x = Column(rows, "x"), lane = Column(rows, "lane"),
            junction = Column(rows, "junction");
  // A step where a link has a robot on both sides: put the follower right
  // behind the leader's rear.
  bool done = false;
  for (const auto& l : j["links"]) {
    const std::string from = l["from_junction"], to = l["to_junction"];
    const std::string from_lane = std::to_string(l["from_lane"].get<int>());
    const std::string to_lane = std::to_string(l["to_lane"].get<int>());
    std::map<std::string, std::pair<size_t, size_t>> at;  // t -> (a row ahead, a row behind)
    for (size_t n = 1; n < rows.size(); ++n) {
      if (rows[n][junction] == to && rows[n][lane] == to_lane) at[rows[n][t]].first = n;
      if (rows[n][junction] == from && rows[n][lane] == from_lane) at[rows[n][t]].second = n;
    }
    for (const auto& [time, pair] : at) {
      if (pair.first == 0 || pair.second == 0) continue;
      const double leader = std::stod(rows[pair.first][x]) + l["offset"].get<double>();
      rows[pair.second][x] = std::to_string(leader - 0.5);  // robots are 0.75 m long
      done = true;
      break;
    }
    if (done) break;
  }
  ASSERT_TRUE(done) << "no step with robots on both sides of a link";
  WriteCsv(dir / "trajectories.csv", rows);
  const auto report = intman_check::CheckRunDirectory(dir);
  const std::string text = intman_check::FormatReport(report);
  EXPECT_GT(report.count(Kind::kOverlap), 0u) << text;
  EXPECT_NE(text.find("across the link from junction"), std::string::npos) << text;
}

TEST(NetworkCheck, ALegThatDoesNotFollowTheLinksAndAJunctionsOwnChecksNameIt) {
  const fs::path dir = GridRun("legs");
  Csv legs = ReadCsv(dir / "legs.csv");
  const int junction = Column(legs, "junction"), t_enter = Column(legs, "t_enter");
  // The second leg of a robot that has one, moved to the middle junction's
  // neighbour it does not lead to, and the first leg's entry 2 s late.
  size_t second = 0;
  for (size_t n = 2; n < legs.size() && !second; ++n)
    if (legs[n][0] == legs[n - 1][0]) second = n;
  ASSERT_NE(second, 0u);
  legs[second - 1][t_enter] = std::to_string(std::stod(legs[second - 1][t_enter]) + 2.0);
  const std::string was = legs[second][junction];
  legs[second][junction] = was == "B1" ? "A0" : "B1";
  WriteCsv(dir / "legs.csv", legs);
  const auto report = intman_check::CheckRunDirectory(dir);
  const std::string text = intman_check::FormatReport(report);
  EXPECT_NE(text.find("which no link of junctions.json joins"), std::string::npos) << text;
  EXPECT_GT(report.count(Kind::kEventTimes), 0u) << text;
  EXPECT_NE(text.find("junction " + legs[second - 1][junction] + ": "), std::string::npos) << text;
}

TEST(NetworkCheck, ARobotWhoseRowsEndAtASplitIsMissingData) {
  const fs::path dir = GridRun("cut_at_split");
  Csv rows = ReadCsv(dir / "trajectories.csv");
  const auto hand = HandOvers(rows);
  ASSERT_FALSE(hand.empty());
  const int robot = Column(rows, "robot"), junction = Column(rows, "junction");
  const std::string id = rows[hand.front().first][robot];
  const std::string first = rows[hand.front().first][junction];
  // Its rows and legs after the first junction are gone.
  Csv kept{rows.front()};
  for (size_t n = 1; n < rows.size(); ++n)
    if (rows[n][robot] != id || rows[n][junction] == first) kept.push_back(rows[n]);
  WriteCsv(dir / "trajectories.csv", kept);
  Csv legs = ReadCsv(dir / "legs.csv");
  Csv kept_legs{legs.front()};
  for (size_t n = 1; n < legs.size(); ++n)
    if (legs[n][0] != id || legs[n][1] == first) kept_legs.push_back(legs[n]);
  WriteCsv(dir / "legs.csv", kept_legs);
  const auto report = intman_check::CheckRunDirectory(dir);
  const std::string text = intman_check::FormatReport(report);
  EXPECT_GT(report.count(Kind::kMissingData), 0u) << text;
  EXPECT_NE(text.find("the rest of its way is not in the files"), std::string::npos) << text;
}

TEST(NetworkCheck, ANetworksRowsWithoutTheirJunctionAreBadInput) {
  const fs::path dir = GridRun("no_junction_column");
  Csv rows = ReadCsv(dir / "trajectories.csv");
  for (auto& row : rows) row.pop_back();  // junction is the last column
  WriteCsv(dir / "trajectories.csv", rows);
  EXPECT_THROW(intman_check::CheckRunDirectory(dir), intman_check::InputError);
  const auto cli = RunCommand(testing::CheckerExe() + " " + dir.string() + " 2>&1");
  EXPECT_EQ(cli.exit_code, 2) << cli.output;
  EXPECT_NE(cli.output.find("junction"), std::string::npos) << cli.output;
}

}  // namespace
}  // namespace intman
