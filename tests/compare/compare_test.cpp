// intman compare: every stream's row is what `intman run` gives for it and
// passes the independent checker; an interrupted comparison (SIGINT, SIGKILL)
// resumes to byte-identical rows without running finished streams again; the
// tables pair policies stream by stream; bad input loses nothing.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "compare/compare_jobs.hpp"
#include "compare/compare_tables.hpp"
#include "run_helpers.hpp"

namespace intman {
namespace {

namespace fs = std::filesystem;
using testing::FreshTempDir;
using testing::IntmanExe;
using testing::RunCommand;
using testing::Slurp;

// Sim-2 with 100 s streams (30 s warm-up), so that the suite stays quick
// under the sanitizers; written into `dir`.
std::string ShortSim2(const fs::path& dir) {
  std::string toml = Slurp(testing::SourceDir() / "scenarios" / "sim-2.toml");
  for (const auto& [from, to] :
       {std::pair<std::string, std::string>{"duration_s = 300.0", "duration_s = 100.0"},
        {"warmup_s = 90.0", "warmup_s = 30.0"}}) {
    const size_t at = toml.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    if (at != std::string::npos) toml.replace(at, from.size(), to);
  }
  const fs::path file = dir / "short.toml";
  std::ofstream(file) << toml;
  return file.string();
}

// Three policies, two rates, three streams (18 jobs) of ShortSim2(dir).
std::string Args(const fs::path& dir) {
  return " --scenario " + ShortSim2(dir) +
         " --policies ttr,cdt,ocp --rates 0.08,0.15 --streams 3 --first-seed 40 "
         "--backend kinematic -j 2 --quiet";
}

std::vector<StreamRow> Rows(const fs::path& dir) {
  std::ifstream in(dir / "streams.csv");
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, StreamRow::CsvHeader());
  std::vector<StreamRow> rows;
  while (std::getline(in, line)) rows.push_back(StreamRow::FromCsv(line));
  return rows;
}

TEST(Compare, EveryRowIsWhatIntmanRunGivesAndPassesTheChecker) {
  const fs::path dir = FreshTempDir("compare_rows");
  const auto r =
      RunCommand(IntmanExe() + " compare" + Args(dir) + " --out " + (dir / "c").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::vector<StreamRow> rows = Rows(dir / "c");
  ASSERT_EQ(rows.size(), 3u * 2u * 3u);
  for (size_t i = 0; i < rows.size(); ++i) {
    EXPECT_EQ(rows[i].index, static_cast<long>(i));  // sorted by job
    EXPECT_EQ(rows[i].status, "ok");
    EXPECT_EQ(rows[i].check_violations, 0) << i;
    EXPECT_EQ(rows[i].monitor_violations, 0) << i;
    EXPECT_GT(rows[i].counted_robots, 0) << i;
  }
  // Stream i has seed first_seed + i for every policy and rate.
  for (const StreamRow& row : rows) EXPECT_EQ(row.seed, 40u + static_cast<uint64_t>(row.stream));
  // Two rows, run again by `intman run` with the same job.
  for (const size_t i : {size_t{4}, size_t{17}}) {
    const StreamRow& row = rows[i];
    const fs::path out = dir / fmt::format("run{}", i);
    const auto run = RunCommand(fmt::format(
        "{} run --quiet --scenario {} --policy {} --rate {} --seed {} --backend kinematic "
        "--out {}",
        IntmanExe(), (dir / "short.toml").string(), row.policy, row.rate, row.seed, out.string()));
    ASSERT_EQ(run.exit_code, 0) << run.output;
    const auto summary = nlohmann::json::parse(Slurp(out / "summary.json"));
    EXPECT_EQ(summary["objective"].get<double>(), row.objective) << i;
    EXPECT_EQ(summary["ttc_weighted"].get<double>(), row.ttc_weighted) << i;
    EXPECT_EQ(summary["counted_robots"].get<int>(), row.counted_robots) << i;
  }
  // The plots: PNG files that gnuplot drew.
  for (const char* png :
       {"short_E_vs_rate.png", "short_ttc_vs_rate.png", "precedence_time.png", "solve_time.png"}) {
    const std::string bytes = Slurp(dir / "c" / png);
    EXPECT_GT(bytes.size(), 5000u) << png;
    EXPECT_EQ(bytes.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8)) << png;
  }
  EXPECT_FALSE(fs::exists(dir / "c" / ".plot"));
  // No run directory is left behind.
  EXPECT_FALSE(fs::exists(dir / "c" / ".runs"));
  // The tables: one row per policy and rate; the base policy's E(p) is 0.
  const std::string tables = Slurp(dir / "c" / "tables.csv");
  EXPECT_EQ(std::count(tables.begin(), tables.end(), '\n'), 1 + 3 * 2);
  EXPECT_NE(tables.find((dir / "short.toml").string() + ",ttr,0.08,3,0,"), std::string::npos)
      << tables;
  // The capacity columns (docs/design.md §11.4): the scenario's bound, on every row.
  EXPECT_EQ(tables.substr(0, tables.find('\n')), TablesCsvHeader());
  EXPECT_EQ(tables.find(",,\n"), std::string::npos) << tables;
  for (const TableRow& t : Tabulate(rows, "ttr")) {
    EXPECT_EQ(t.streams, 3);
    EXPECT_EQ(t.paired, 3);
    if (t.policy == "ttr") EXPECT_EQ(t.e_mean, 0.0);
  }
}

// Starts a comparison, stops it with `signal` once some rows are in, and
// returns how many rows it had written.
long Interrupt(const std::string& args, const fs::path& out, int signal) {
  const pid_t pid = fork();
  if (pid == 0) {
    const std::string command = IntmanExe() + " compare" + args + " --out " + out.string();
    execl("/bin/sh", "sh", "-c", ("exec " + command).c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  for (int i = 0; i < 600; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    const std::string rows = Slurp(out / "streams.csv");
    if (std::count(rows.begin(), rows.end(), '\n') >= 4) break;
  }
  kill(pid, signal);
  int status = 0;
  waitpid(pid, &status, 0);
  if (signal == SIGINT) {
    EXPECT_TRUE(WIFEXITED(status));
    EXPECT_EQ(WEXITSTATUS(status), 130);
  }
  const std::string rows = Slurp(out / "streams.csv");
  return static_cast<long>(std::count(rows.begin(), rows.end(), '\n')) - 1;
}

TEST(Compare, AnInterruptedComparisonResumesToTheSameRowsWithoutRunningThemAgain) {
  const fs::path dir = FreshTempDir("compare_resume");
  ASSERT_EQ(RunCommand(IntmanExe() + " compare" + Args(dir) + " --out " + (dir / "whole").string())
                .exit_code,
            0);
  for (const int signal : {SIGINT, SIGKILL}) {
    const fs::path out = dir / (signal == SIGINT ? "sigint" : "sigkill");
    const long done = Interrupt(Args(dir), out, signal);
    ASSERT_GE(done, 3) << "signal " << signal;
    ASSERT_LT(done, 18) << "signal " << signal << ": it finished before the signal";
    const auto r = RunCommand(IntmanExe() + " compare" + Args(dir) + " --out " + out.string());
    ASSERT_EQ(r.exit_code, 0) << r.output;
    // Finished streams are not run again.
    EXPECT_NE(r.output.find(fmt::format("({} found done, {} run now", done, 18 - done)),
              std::string::npos)
        << r.output;
    EXPECT_EQ(Slurp(out / "streams.csv"), Slurp(dir / "whole" / "streams.csv"))
        << "signal " << signal;
    EXPECT_EQ(Slurp(out / "tables.csv"), Slurp(dir / "whole" / "tables.csv"))
        << "signal " << signal;
  }
}

TEST(Compare, ShardsMergeIntoTheRowsAndTablesOfOneRun) {
  const fs::path dir = FreshTempDir("compare_shards");
  const std::string args = " --scenario " + ShortSim2(dir) +
                           " --policies ttr,cdt,ocp --rates 0.1 --streams 3 "
                           "--backend kinematic -j 1 --quiet --out ";
  ASSERT_EQ(RunCommand(IntmanExe() + " compare" + args + (dir / "whole").string()).exit_code, 0);
  for (const char* k : {"1", "2", "3"})
    ASSERT_EQ(RunCommand(IntmanExe() + " compare --shard " + k + "/3" + args +
                         (dir / fmt::format("s{}", k)).string())
                  .exit_code,
              0);
  // Shard 2/3 holds jobs 1, 4, 7 only.
  std::vector<long> indices;
  for (const StreamRow& r : Rows(dir / "s2")) indices.push_back(r.index);
  EXPECT_EQ(indices, (std::vector<long>{1, 4, 7}));
  const std::string shards =
      (dir / "s3").string() + " " + (dir / "s1").string() + " " + (dir / "s2").string();
  const auto m =
      RunCommand(IntmanExe() + " compare --merge " + shards + " --out " + (dir / "m").string());
  ASSERT_EQ(m.exit_code, 0) << m.output;
  for (const char* f : {"streams.csv", "tables.csv", "compare.json"})
    EXPECT_EQ(Slurp(dir / "m" / f), Slurp(dir / "whole" / f)) << f;
  // A shard missing, or given twice: refused, nothing written.
  for (const std::string& bad :
       {(dir / "s1").string() + " " + (dir / "s2").string(),
        (dir / "s1").string() + " " + (dir / "s1").string() + " " + (dir / "s3").string()}) {
    const auto r =
        RunCommand(IntmanExe() + " compare --merge " + bad + " --out " + (dir / "x").string());
    EXPECT_EQ(r.exit_code, 2) << r.output;
    EXPECT_FALSE(fs::exists(dir / "x"));
  }
}

// mpirun as root, on one host whatever its cores, with shared memory only.
// Under the ASan preset, without LeakSanitizer for the ranks: Open MPI 4.1
// leaves one-time allocations of its components (PMIx, the op framework) at
// MPI_Finalize and unloads those components first, so their frames have no
// module name that tests/lsan.supp could match. The comparison code they run
// is the one the other Compare tests run, with LeakSanitizer.
std::string Mpirun(int ranks) {
  return fmt::format(
      "ASAN_OPTIONS=detect_leaks=0 "
      "OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 "
      "OMPI_MCA_btl=self,vader OMPI_MCA_btl_vader_single_copy_mechanism=none "
      "mpirun --oversubscribe -np {} ",
      ranks);
}

TEST(Compare, MpiRanksGiveTheRowsAndTablesOfOneRun) {
  const fs::path dir = FreshTempDir("compare_mpi");
  const std::string args = " --scenario " + ShortSim2(dir) +
                           " --policies ttr,cdt,ocp --rates 0.1 --streams 3 "
                           "--backend kinematic --quiet --out ";
  ASSERT_EQ(RunCommand(IntmanExe() + " compare -j 1" + args + (dir / "whole").string()).exit_code,
            0);
  const auto r = RunCommand(Mpirun(2) + IntmanExe() + " compare" + args + (dir / "mpi").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (const char* f : {"streams.csv", "tables.csv", "compare.json"})
    EXPECT_EQ(Slurp(dir / "mpi" / f), Slurp(dir / "whole" / f)) << f;
  // Each rank ran its shard: rank 2 of 2 the odd jobs.
  std::vector<long> indices;
  for (const StreamRow& row : Rows(dir / "mpi" / "ranks" / "2-of-2")) indices.push_back(row.index);
  EXPECT_EQ(indices, (std::vector<long>{1, 3, 5, 7}));
  // Rank 1 speaks for the job: one summary line, with every rank's streams.
  EXPECT_NE(r.output.find("9 streams (0 found done, 9 run now"), std::string::npos) << r.output;
  // Again: nothing is run, the same files.
  const auto again =
      RunCommand(Mpirun(2) + IntmanExe() + " compare" + args + (dir / "mpi").string());
  ASSERT_EQ(again.exit_code, 0) << again.output;
  EXPECT_NE(again.output.find("9 streams (9 found done, 0 run now"), std::string::npos)
      << again.output;
  EXPECT_EQ(Slurp(dir / "mpi" / "streams.csv"), Slurp(dir / "whole" / "streams.csv"));
  // Another number of ranks cannot resume it: one line, exit 2, nothing changed.
  const auto three =
      RunCommand(Mpirun(3) + IntmanExe() + " compare" + args + (dir / "mpi").string());
  EXPECT_NE(three.exit_code, 0) << three.output;
  EXPECT_NE(three.output.find("holds a comparison run over 2 MPI ranks; resume it with mpirun "
                              "-np 2"),
            std::string::npos)
      << three.output;
  EXPECT_FALSE(fs::exists(dir / "mpi" / "ranks" / "1-of-3"));
  EXPECT_EQ(Slurp(dir / "mpi" / "streams.csv"), Slurp(dir / "whole" / "streams.csv"));
}

TEST(Compare, AManifestOfScenarioGenerateComparesEachOfItsScenarios) {
  const fs::path dir = FreshTempDir("compare_manifest");
  const auto gen = RunCommand(IntmanExe() + " scenario generate --scenario " + ShortSim2(dir) +
                              " --rates 0.08,0.15 --seeds 1 --out " + (dir / "grid").string());
  ASSERT_EQ(gen.exit_code, 0) << gen.output;
  const std::string args = " --policies ttr --streams 1 --backend kinematic -j 2 --quiet --out ";
  // The grid directory and its manifest.json are the same two scenarios.
  for (const std::string& given :
       {(dir / "grid").string(), (dir / "grid" / "manifest.json").string()}) {
    SCOPED_TRACE(given);
    const fs::path out = dir / (given.size() > (dir / "grid").string().size() ? "m" : "g");
    const auto r = RunCommand(IntmanExe() + " compare --scenario " + given + args + out.string());
    ASSERT_EQ(r.exit_code, 0) << r.output;
    const std::vector<StreamRow> rows = Rows(out);
    ASSERT_EQ(rows.size(), 2u);
    // In the manifest's order: rate 0.08 first.
    EXPECT_EQ(rows[0].scenario.rfind((dir / "grid").string() + "/", 0), 0u) << rows[0].scenario;
    EXPECT_NE(rows[0].scenario.find("_rate0.08_seed1"), std::string::npos) << rows[0].scenario;
    EXPECT_NE(rows[1].scenario.find("_rate0.15_seed1"), std::string::npos) << rows[1].scenario;
    for (const StreamRow& row : rows) {
      EXPECT_EQ(row.status, "ok");
      EXPECT_EQ(row.check_violations, 0);
      EXPECT_GT(row.counted_robots, 0);
    }
  }
  EXPECT_EQ(Slurp(dir / "g" / "streams.csv"), Slurp(dir / "m" / "streams.csv"));
  // A manifest that is not one: one line naming it, exit 2, nothing written.
  fs::create_directories(dir / "broken");
  std::ofstream(dir / "broken" / "manifest.json") << "[{\"name\": \"x\"}]";
  const auto bad = RunCommand(IntmanExe() + " compare --scenario " + (dir / "broken").string() +
                              args + (dir / "b").string());
  EXPECT_EQ(bad.exit_code, 2) << bad.output;
  EXPECT_EQ(std::count(bad.output.begin(), bad.output.end(), '\n'), 1) << bad.output;
  EXPECT_NE(bad.output.find("manifest.json: entry 1 has no \"path\""), std::string::npos)
      << bad.output;
  EXPECT_FALSE(fs::exists(dir / "b"));
}

TEST(Compare, BadInputIsOneLineAndLosesNothing) {
  const fs::path dir = FreshTempDir("compare_bad");
  const fs::path earlier = dir / "earlier";
  ASSERT_EQ(
      RunCommand(IntmanExe() + " compare" + Args(dir) + " --out " + earlier.string()).exit_code, 0);
  const std::string rows = Slurp(earlier / "streams.csv");
  const std::string foreign_file = (dir / "foreign" / "notes.txt").string();
  fs::create_directories(dir / "foreign");
  std::ofstream(foreign_file) << "mine";
  struct Case {
    std::string args, message;
  };
  const std::vector<Case> cases = {
      {" --scenario sim-2 --policies ttr,nosuch --streams 2 --out " + (dir / "a").string(),
       "unknown policy 'nosuch'"},
      {" --scenario " + (dir / "no_manifest").string() + " --policies ttr --out " +
           (dir / "b").string(),
       "no_manifest"},
      {" --scenario sim-2 --policies ttr,cdt --rates 0.1 --streams 3 --backend kinematic "
       "--out " +
           earlier.string(),
       "holds a comparison with other settings"},
      {" --scenario sim-2 --policies ttr --streams 2 --backend kinematic --out " +
           (dir / "foreign").string(),
       "holds no comparison"},
      {" --scenario sim-2 --policies cdt --base ttr --out " + (dir / "c").string(),
       "--base ttr: not among --policies"},
      {" --scenario sim-2 --policies ttr --rates 0.1,-1 --out " + (dir / "d").string(), "--rates"},
  };
  for (const Case& c : cases) {
    const auto r = RunCommand(IntmanExe() + " compare --quiet" + c.args);
    EXPECT_EQ(r.exit_code, 2) << c.args << ": " << r.output;
    EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;
    EXPECT_NE(r.output.find(c.message), std::string::npos) << r.output;
  }
  EXPECT_EQ(Slurp(earlier / "streams.csv"), rows);
  EXPECT_EQ(Slurp(foreign_file), "mine");
  for (const char* d : {"a", "b", "c", "d"}) EXPECT_FALSE(fs::exists(dir / d)) << d;
}

TEST(Compare, AFailedStreamIsReportedWithItsCommandAndDoesNotStopTheOthers) {
  const fs::path dir = FreshTempDir("compare_failed");
  // A scenario whose network is not XML: each of its streams fails in the worker.
  std::ofstream(dir / "bad.net.xml") << "<net>garbage";
  std::ofstream(dir / "bad.toml") << "name = \"bad\"\nnetwork = \"bad.net.xml\"\n";
  const auto r = RunCommand(IntmanExe() + " compare --quiet --scenario " + ShortSim2(dir) + "," +
                            (dir / "bad.toml").string() +
                            " --policies ttr --rates 0.1 --streams 2 --backend kinematic -j 2 "
                            "--out " +
                            (dir / "c").string());
  EXPECT_EQ(r.exit_code, 3) << r.output;
  EXPECT_NE(r.output.find("stream 2 failed: "), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("(reproduce: intman run --scenario " + (dir / "bad.toml").string()),
            std::string::npos)
      << r.output;
  const std::vector<StreamRow> rows = Rows(dir / "c");
  ASSERT_EQ(rows.size(), 4u);
  EXPECT_EQ(rows[0].status, "ok");
  EXPECT_EQ(rows[1].status, "ok");
  EXPECT_EQ(rows[2].status, "failed");
  EXPECT_EQ(rows[3].status, "failed");
  const std::string failures = Slurp(dir / "c" / "failures.csv");
  EXPECT_NE(failures.find("malformed XML"), std::string::npos) << failures;
}

TEST(CompareTables, ConfidenceIntervalsAndPairedRatios) {
  // mean 3, s = 1.5811, t(0.975, 4) = 2.776: 2.776 * 1.5811 / sqrt(5).
  EXPECT_NEAR(ConfidenceHalfWidth95({1, 2, 3, 4, 5}), 1.9629, 1e-3);
  EXPECT_EQ(ConfidenceHalfWidth95({7}), 0.0);
  // 100 values: t(99) = 1.984.
  std::vector<double> hundred;
  for (int i = 0; i < 100; ++i) hundred.push_back(i % 2);
  EXPECT_NEAR(ConfidenceHalfWidth95(hundred), 1.984 * 0.50252 / 10.0, 2e-4);
  auto row = [](const char* policy, int stream, double j, double ttc) {
    StreamRow r;
    r.scenario = "s";
    r.policy = policy;
    r.rate = 0.1;
    r.stream = stream;
    r.objective = j;
    r.ttc_weighted = ttc;
    return r;
  };
  // E(p) pairs stream by stream: base 110 and 90 against 100 and 100 give
  // +10 % and -10 %, mean 0, not (100 - 100) / 100 by chance.
  const auto t = Tabulate(
      {row("base", 0, 110, 50), row("p", 0, 100, 40), row("base", 1, 90, 30), row("p", 1, 100, 60)},
      "base");
  ASSERT_EQ(t.size(), 2u);
  EXPECT_EQ(t[1].policy, "p");
  EXPECT_NEAR(t[1].e_mean, 0.0, 1e-12);
  EXPECT_NEAR(t[1].b_mean, (25.0 - 50.0) / 2, 1e-12);
  EXPECT_NEAR(t[1].e_ci95, 12.706 * std::sqrt(200.0) / std::sqrt(2.0), 1e-2);
}

TEST(CompareTables, ThroughputAsAFractionOfTheScenariosCapacity) {
  auto row = [](const char* scenario, int stream, double throughput) {
    StreamRow r;
    r.scenario = scenario;
    r.policy = "ttr";
    r.rate = 0.2;
    r.stream = stream;
    r.throughput = throughput;
    return r;
  };
  CapacityBound bound;
  bound.capacity = 4.0;
  bound.equal_flow_capacity = 2.5;
  const std::vector<StreamRow> rows{row("s", 0, 0.8), row("s", 1, 1.2), row("u", 0, 1.0)};
  const auto t = Tabulate(rows, "ttr", {{"s", bound}});
  ASSERT_EQ(t.size(), 2u);
  EXPECT_DOUBLE_EQ(t[0].capacity, 4.0);
  EXPECT_DOUBLE_EQ(t[0].throughput_fraction_of_capacity, 1.0 / 4.0);
  EXPECT_DOUBLE_EQ(t[0].throughput_fraction_of_equal_flow_capacity, 1.0 / 2.5);
  EXPECT_TRUE(ToCsv(t[0]).ends_with(",4,0.25,2.5,0.4")) << ToCsv(t[0]);
  // A scenario without a known bound leaves the four columns empty.
  EXPECT_LT(t[1].capacity, 0.0);
  EXPECT_TRUE(ToCsv(t[1]).ends_with(",,,,")) << ToCsv(t[1]);
}

}  // namespace
}  // namespace intman
