// intman optgap (compare/optgap.hpp): the instances of a short bestseq stream,
// each decided by ttr, bestseq and combined, in files pandas reads, with the
// order combined >= bestseq >= ttr on every instance.
#include "compare/optgap.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "run_helpers.hpp"
#include "test_worlds.hpp"

namespace intman {
namespace {

using testing::FreshTempDir;
using testing::IntmanExe;
using testing::RunCommand;
using testing::Slurp;

TEST(OptGap, EveryInstanceOrdersBoundOverCombinedOverBestseqOverTtr) {
  OptGapSettings s;
  s.worlds = &TestWorlds();
  s.streams = 1;
  s.duration_s = 40.0;
  s.max_vp = 3;
  const std::vector<OptGapInstance> instances = RunOptGap(s);
  ASSERT_GE(instances.size(), 3u);
  int several = 0;
  for (const OptGapInstance& in : instances) {
    EXPECT_LE(in.n_vp, 3);
    const double tol = 1e-9 * std::max(1.0, in.c_bs);
    ASSERT_TRUE(in.has_ub);
    EXPECT_TRUE(in.ub_proven) << "t = " << in.t;
    EXPECT_GE(in.c_ub, in.c_co - 1e-6 * std::max(1.0, in.c_co)) << "t = " << in.t;
    EXPECT_GE(in.c_co, in.c_bs - tol) << "t = " << in.t;
    EXPECT_GE(in.c_bs, in.c_ttr - tol) << "t = " << in.t;
    EXPECT_GE(in.gap(), -1e-9);
    EXPECT_GT(in.time_co_s, 0.0);
    several += in.n_vp >= 2;
  }
  EXPECT_GT(several, 1);
  int counted = 0;
  for (const OptGapRow& r : TabulateOptGap(instances, 3)) {
    counted += r.count;
    ASSERT_TRUE(r.paper_count.has_value());
  }
  EXPECT_EQ(counted, static_cast<int>(instances.size()));
}

TEST(OptGap, WorkerProcessesGiveTheInstancesOfOneProcess) {
  OptGapSettings s;
  s.worlds = &TestWorlds();
  s.streams = 3;
  s.duration_s = 20.0;
  s.max_vp = 3;
  s.bound = false;
  const std::vector<OptGapInstance> one = RunOptGap(s);
  s.jobs = 2;
  const std::vector<OptGapInstance> two = RunOptGap(s);
  ASSERT_EQ(one.size(), two.size());
  int streams_seen = 0;
  for (size_t i = 0; i < one.size(); ++i) {
    SCOPED_TRACE(i);
    EXPECT_EQ(one[i].stream, two[i].stream);  // in stream order, whichever worker ended first
    EXPECT_EQ(one[i].seed, two[i].seed);
    EXPECT_EQ(one[i].k, two[i].k);
    EXPECT_EQ(one[i].n_vp, two[i].n_vp);
    EXPECT_EQ(one[i].c_ttr, two[i].c_ttr);
    EXPECT_EQ(one[i].c_bs, two[i].c_bs);
    EXPECT_EQ(one[i].c_co, two[i].c_co);
    EXPECT_GT(two[i].time_bs_s, 0.0);
    streams_seen += i == 0 || one[i].stream != one[i - 1].stream;
  }
  EXPECT_EQ(streams_seen, 3);
}

TEST(OptGap, TheCommandWritesItsTableInstancesAndPlot) {
  const auto dir = FreshTempDir("optgap");
  const auto r =
      RunCommand(IntmanExe() + " optgap --quiet --streams 1 --duration 40 --max-vp 3 --out " +
                 (dir / "out").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("bound < combined on 0, combined < bestseq on 0, bestseq < ttr on 0"),
            std::string::npos)
      << r.output;
  for (const char* f : {"instances.csv", "table.csv", "optgap.json", "computation_time.png"})
    EXPECT_TRUE(std::filesystem::exists(dir / "out" / f)) << f;
  const std::string table = Slurp(dir / "out" / "table.csv");
  EXPECT_EQ(table.substr(0, table.find('\n')),
            "n_vp,instances,gap_mean_percent,gap_p90_percent,paper_instances,"
            "paper_gap_mean_percent,paper_gap_p90_percent,bound_instances,bound_gap_mean_percent,"
            "bound_gap_p90_percent");
  EXPECT_EQ(std::count(table.begin(), table.end(), '\n'), 4);  // header, |V_p| = 1 ... 3
  // The same command again replaces its own output; bad input is one line, exit 2.
  const auto again =
      RunCommand(IntmanExe() + " optgap --quiet --streams 1 --duration 40 --max-vp 3 --out " +
                 (dir / "out").string());
  EXPECT_EQ(again.exit_code, 0) << again.output;
  std::ofstream(dir / "mine.txt") << "not intman's";
  const auto refused =
      RunCommand(IntmanExe() + " optgap --quiet --streams 1 --duration 40 --out " + dir.string());
  EXPECT_EQ(refused.exit_code, 2) << refused.output;
  EXPECT_TRUE(std::filesystem::exists(dir / "mine.txt"));
  const auto bad = RunCommand(IntmanExe() + " optgap --streams 0 --out " + (dir / "x").string());
  EXPECT_EQ(bad.exit_code, 2) << bad.output;
  EXPECT_NE(bad.output.find("--streams 0"), std::string::npos) << bad.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "x"));
  const auto bad_scenario =
      RunCommand(IntmanExe() + " optgap -j 2 --scenario no-such --out " + (dir / "x").string());
  EXPECT_EQ(bad_scenario.exit_code, 2) << bad_scenario.output;
  EXPECT_EQ(std::count(bad_scenario.output.begin(), bad_scenario.output.end(), '\n'), 1)
      << bad_scenario.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "x"));
  const auto bad_limit =
      RunCommand(IntmanExe() + " optgap --bound-time-limit 0 --out " + (dir / "x").string());
  EXPECT_EQ(bad_limit.exit_code, 2) << bad_limit.output;
  EXPECT_NE(bad_limit.output.find("--bound-time-limit 0"), std::string::npos) << bad_limit.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "x"));
}

}  // namespace
}  // namespace intman
