// intman compare on a network of junctions (issue 32, item 6;
// docs/design.md §11.2 and §18.4): the 3 x 3 grid's streams are checked by
// intman-check from memory like any other, and besides the network's tables
// each junction has its rows (junction_streams.csv), its tables
// (junction_tables.csv, E(p) and B(p) paired stream by stream at the
// junction) and a plot per rate. A resumed comparison and the merge of its
// shards give the same files, and a junction's line of a stream killed
// before its row counts once.
#include <gtest/gtest.h>

#include <fmt/format.h>

#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "compare/compare_jobs.hpp"
#include "run_helpers.hpp"

namespace intman {
namespace {

namespace fs = std::filesystem;
using testing::FreshTempDir;
using testing::IntmanExe;
using testing::RunCommand;
using testing::Slurp;

// The 3 x 3 grid with 60 s streams (10 s warm-up), written into `dir`.
std::string ShortGrid(const fs::path& dir) {
  std::string toml = Slurp(testing::SourceDir() / "scenarios" / "grid3x3.toml");
  for (const auto& [from, to] :
       {std::pair<std::string, std::string>{"duration_s = 300.0", "duration_s = 60.0"},
        {"warmup_s = 90.0", "warmup_s = 10.0"},
        {"policy_file = \"policies/sim-2.policy.json\"", ""}}) {
    const size_t at = toml.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    if (at != std::string::npos) toml.replace(at, from.size(), to);
  }
  const fs::path file = dir / "grid.toml";
  std::ofstream(file) << toml;
  return file.string();
}

std::vector<std::string> DataLines(const fs::path& file) {
  std::vector<std::string> lines;
  std::istringstream in(Slurp(file));
  std::string line;
  std::getline(in, line);
  while (std::getline(in, line))
    if (!line.empty()) lines.push_back(line);
  return lines;
}

TEST(CompareNetwork, GivesTheNetworksTablesAndEachJunctionsAndResumesAndMerges) {
  const fs::path dir = FreshTempDir("compare_network");
  const std::string args = " --scenario " + ShortGrid(dir) +
                           " --policies fcfs,ttr --rates 0.05,0.1 --streams 2 --first-seed 3 "
                           "--backend kinematic --quiet --out ";
  const auto whole = RunCommand(IntmanExe() + " compare -j 2" + args + (dir / "whole").string());
  ASSERT_EQ(whole.exit_code, 0) << whole.output;
  EXPECT_EQ(whole.output.find("warning"), std::string::npos) << whole.output;

  std::map<long, StreamRow> streams;
  for (const std::string& line : DataLines(dir / "whole" / "streams.csv")) {
    const StreamRow r = StreamRow::FromCsv(line);
    streams[r.index] = r;
    EXPECT_EQ(r.status, "ok") << line;
    EXPECT_EQ(r.check_violations, 0) << line;
    EXPECT_EQ(r.monitor_violations, 0) << line;
  }
  ASSERT_EQ(streams.size(), 8u);
  EXPECT_EQ(Slurp(dir / "whole" / "failures.csv"), "index,command,error\n");

  // Nine junctions per stream; a robot crosses one to three of them.
  const std::vector<std::string> lines = DataLines(dir / "whole" / "junction_streams.csv");
  ASSERT_EQ(lines.size(), 9u * 8u);
  std::map<long, std::set<std::string>> junctions;
  std::map<long, int> crossings;
  for (const std::string& line : lines) {
    const JunctionStreamRow j = JunctionStreamRow::FromCsv(line);
    junctions[j.index].insert(j.junction);
    crossings[j.index] += j.counted_robots;
    const StreamRow& s = streams.at(j.index);
    EXPECT_EQ(j.policy, s.policy);
    EXPECT_EQ(j.rate, s.rate);
    EXPECT_EQ(j.seed, s.seed);
    EXPECT_GT(j.counted_robots, 0) << line;
    EXPECT_GT(j.ttc_weighted, 0.0) << line;
  }
  for (const auto& [index, s] : streams) {
    EXPECT_EQ(junctions[index].size(), 9u) << index;
    EXPECT_GE(crossings[index], s.counted_robots) << index;
    EXPECT_LE(crossings[index], 3 * s.counted_robots) << index;
  }
  // A row per junction, policy and rate; ttr's own E(p) is 0 at every junction.
  const std::vector<std::string> tables = DataLines(dir / "whole" / "junction_tables.csv");
  EXPECT_EQ(tables.size(), 9u * 2u * 2u);
  for (const std::string& t : tables)
    if (t.find(",ttr,") != std::string::npos) EXPECT_TRUE(t.ends_with(",2,0,0,0,0")) << t;
  for (const char* plot : {"junctions_ttc_0_05.png", "junctions_ttc_0_1.png"})
    EXPECT_TRUE(fs::exists(dir / "whole" / ("grid_" + std::string(plot)))) << plot;

  // Killed after a junction's line of a stream but before its row: the line
  // is dropped and the stream runs again; a cut last line is dropped too.
  const fs::path resumed = dir / "resumed";
  fs::copy(dir / "whole", resumed);
  {
    std::vector<std::string> kept;
    for (const std::string& line : DataLines(dir / "whole" / "streams.csv"))
      if (StreamRow::FromCsv(line).index != 5) kept.push_back(line);
    std::ofstream out(resumed / "streams.csv");
    out << StreamRow::CsvHeader() << "\n";
    for (const std::string& line : kept) out << line << "\n";
    std::ofstream(resumed / "junction_streams.csv", std::ios::app) << lines.front() << "\n5,gr";
  }
  const auto again = RunCommand(IntmanExe() + " compare -j 1" + args + resumed.string());
  ASSERT_EQ(again.exit_code, 0) << again.output;
  for (const char* f : {"streams.csv", "tables.csv", "junction_streams.csv", "junction_tables.csv"})
    EXPECT_EQ(Slurp(resumed / f), Slurp(dir / "whole" / f)) << f;

  // Shards merge into the same files.
  for (const char* k : {"1", "2"})
    ASSERT_EQ(RunCommand(IntmanExe() + " compare -j 1 --shard " + k + "/2" + args +
                         (dir / fmt::format("s{}", k)).string())
                  .exit_code,
              0);
  const auto merged = RunCommand(IntmanExe() + " compare --merge " + (dir / "s2").string() + " " +
                                 (dir / "s1").string() + " --out " + (dir / "m").string());
  ASSERT_EQ(merged.exit_code, 0) << merged.output;
  for (const char* f : {"streams.csv", "tables.csv", "junction_streams.csv", "junction_tables.csv"})
    EXPECT_EQ(Slurp(dir / "m" / f), Slurp(dir / "whole" / f)) << f;
  EXPECT_TRUE(fs::exists(dir / "m" / "grid_junctions_ttc_0_1.png"));
}

}  // namespace
}  // namespace intman
