// Issue 31's rules on intman compare and intman optgap, one test per rule,
// each running the options the rule applies to through the bad-input
// contract (tests/support/bad_input.hpp): one line, exit 2, nothing written,
// every user file byte for byte the same, before any work starts. And: a
// resumed comparison is the same comparison (rule 6), an interrupt cleans up
// within a second (rule 5), a user's file in a comparison's work directories
// is kept (rule 4).
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <fstream>
#include <functional>
#include <map>
#include <string>
#include <thread>
#include <vector>

#include "bad_input.hpp"
#include "run_helpers.hpp"

namespace intman {
namespace {

namespace fs = std::filesystem;
using testing::BadInputCase;
using testing::ExpectCleanRefusals;
using testing::FreshTempDir;
using testing::IntmanExe;
using testing::RunCommand;
using testing::Slurp;
using testing::Tree;

// 12 s of arrivals at 0.1 robots/lane/s: a stream takes a fraction of a second.
const std::string kTinyScenario =
    "name = \"tiny\"\nnetwork = \"@warehouse\"\n[traffic]\nmode = \"homogeneous\"\n"
    "rate_per_lane = 0.1\n[timing]\nduration_s = 12.0\nwarmup_s = 0.0\ndrain_limit_s = 60.0\n";

std::string Compare(const std::string& policies = "ttr,cdt") {
  return IntmanExe() + " compare --quiet --backend kinematic --scenario s.toml --policies " +
         policies;
}
std::string OptGap() { return IntmanExe() + " optgap --quiet"; }

// The files of a finished comparison `args` of s.toml (kTinyScenario) run in
// a directory of its own, as the user's files of a case (path -> bytes).
std::map<std::string, std::string> Finished(const std::string& name, const std::string& args) {
  const fs::path dir = FreshTempDir(name);
  std::ofstream(dir / "s.toml") << kTinyScenario;
  const auto r = RunCommand("cd '" + dir.string() + "' && " + Compare() + args);
  EXPECT_EQ(r.exit_code, 0) << r.output;
  return Tree(dir);
}

TEST(CompareBadInput, Rule1_ANumberTooLargeForTheWorkIsRefusedBeforeAnyWork) {
  const std::map<std::string, std::string> scenario = {{"s.toml", kTinyScenario}};
  const std::string c = Compare() + " --out c";
  const std::string g = OptGap() + " --duration 10 --out g";
  std::vector<BadInputCase> table;
  for (const auto& [args, expect] : std::vector<std::pair<std::string, std::string>>{
           {" --rates 1e9", "--rates"},
           {" --rates 1e308", "--rates"},
           {" --rates inf", "--rates"},
           {" --rates nan", "--rates"},
           {" --streams 2000000000", "--streams 2000000000"},
           {" --streams 100001", "--streams 100001"},
           // 6 rates x 2 policies x 100000 streams: more streams than one comparison holds.
           {" --rates 0.1,0.2,0.3,0.4,0.5,0.6 --streams 100000", "--streams 100000"},
           {" -j 100000", "-j 100000"},
       })
    table.push_back({c + args, expect, scenario, 2, 10});
  // A scenario file whose values ask too much for the streams compare makes of it.
  table.push_back({IntmanExe() + " compare --quiet --backend kinematic --scenario big.toml "
                                 "--policies ttr --out c",
                   "timing.duration_s",
                   {{"big.toml", kTinyScenario.substr(0, kTinyScenario.find("duration_s")) +
                                     "duration_s = 1e12\nwarmup_s = 0.0\ndrain_limit_s = 60.0\n"}},
                   2,
                   10});
  for (const auto& [args, expect] : std::vector<std::pair<std::string, std::string>>{
           {" --rate 1e9", "rate_per_lane"},
           {" --rate inf", "--rate inf"},
           {" --rate nan", "--rate nan"},
           {" --streams 2000000000", "--streams 2000000000"},
           {" --streams 100001", "--streams 100001"},
           {" -j 100000", "-j 100000"},
           {" --max-vp 2000000000", "--max-vp 2000000000"},
           {" --max-vp 101", "--max-vp 101"},
           {" --bound-time-limit 1e308", "--bound-time-limit"},
           {" --bound-time-limit inf", "--bound-time-limit inf"},
           {" --bound-time-limit nan", "--bound-time-limit nan"},
           {" --horizon 1e308", "timing.horizon_s"},
           {" --horizon 7.5", "timing.horizon_s"},
       })
    table.push_back({g + args, expect, {}, 2, 10});
  for (const auto& [args, expect] : std::vector<std::pair<std::string, std::string>>{
           {" --duration 1e12", "timing.duration_s"},
           {" --duration 1e308", "timing.duration_s"},
           {" --duration inf", "--duration inf"},
           {" --duration nan", "--duration nan"},
       })
    table.push_back({OptGap() + " --out g" + args, expect, {}, 2, 10});
  ExpectCleanRefusals("intman", table);
}

TEST(CompareBadInput, Rule2_NoInternalErrorForAComparisonDirectoryThatIsNotOne) {
  const auto earlier = Finished("earlier", " --streams 1 --out c");
  auto with = [&](std::map<std::string, std::string> files, const std::string& file,
                  const std::string& bytes) {
    files.erase(file);
    files[file == "c/.runs" ? file : file + "/"] = bytes;  // a directory where a file was
    return files;
  };
  std::vector<BadInputCase> table;
  for (const char* name : {"streams.csv", "timings.csv", "failures.csv", "tables.csv"})
    table.push_back({Compare() + " --streams 1 --out c", std::string("c/") + name,
                     with(earlier, std::string("c/") + name, ""), 2, 10});
  table.push_back({Compare() + " --streams 1 --out c", "c/compare.json",
                   with(earlier, "c/compare.json", ""), 2, 10});
  table.push_back({Compare() + " --streams 1 --out c", "c/.runs",
                   with(earlier, "c/.runs", "a file of the user's"), 2, 10});
  // compare.json that is JSON but not settings.
  auto not_settings = earlier;
  not_settings["c/compare.json"] = "[]";
  table.push_back({Compare() + " --streams 1 --out c", "c/compare.json", not_settings, 2, 10});
  // --merge of shards whose files are not theirs.
  auto shard = earlier;
  shard.erase("c/streams.csv");
  shard["c/streams.csv/"] = "";
  table.push_back({IntmanExe() + " compare --merge c --out m", "c/streams.csv", shard, 2, 10});
  auto huge = earlier;
  const std::string settings = huge["c/compare.json"];
  huge["c/compare.json"].replace(settings.find("\"streams\": 1"), 12, "\"streams\": 2000000000");
  table.push_back({IntmanExe() + " compare --merge c --out m", "c/compare.json", huge, 2, 10});
  ExpectCleanRefusals("intman", table);
}

// The command line `command` in `dir`, in a process group of its own, sent
// SIGINT once `ready()` holds; returns its exit status and how long it took
// to end after the signal, having checked that no process of it is left.
std::pair<int, double> Interrupt(const fs::path& dir, const std::string& command,
                                 const fs::path& log, const std::function<bool()>& ready,
                                 double settle_s = 0.0) {
  const pid_t pid = fork();
  if (pid == 0) {
    setpgid(0, 0);
    const std::string line = "cd '" + dir.string() + "' && exec " + command + " 2>" + log.string();
    execl("/bin/sh", "sh", "-c", line.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  setpgid(pid, pid);
  for (int i = 0; i < 3000 && !ready(); ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  EXPECT_TRUE(ready()) << "not ready after 30 s: " << Slurp(log);
  std::this_thread::sleep_for(std::chrono::duration<double>(settle_s));
  const auto sent = std::chrono::steady_clock::now();
  kill(pid, SIGINT);
  int status = 0;
  waitpid(pid, &status, 0);
  const double took =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - sent).count();
  EXPECT_TRUE(kill(-pid, 0) != 0 && errno == ESRCH) << "processes of it are left";
  kill(-pid, SIGKILL);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status), took};
}

TEST(CompareBadInput, Rule5_AnInterruptCleansUpWithinASecond) {
  // optgap a second into its first stream, in the combined search of its
  // first coordinated phase (6 s long here): nothing of --out is left, and
  // no worker.
  {
    const fs::path dir = FreshTempDir("optgap");
    const fs::path log = FreshTempDir("optgap_log") / "stderr.txt";
    const auto staged = [&] {
      for (const auto& [rel, bytes] : Tree(dir))
        if (rel.rfind(".g.partial-", 0) == 0) return true;
      return false;
    };
    const auto [status, took] = Interrupt(
        dir, IntmanExe() + " optgap --streams 1 -j 1 --duration 200 --out g", log, staged, 1.0);
    EXPECT_EQ(status, 130) << Slurp(log);
    EXPECT_LT(took, 1.0);
    EXPECT_NE(Slurp(log).find("intman: interrupted (signal 2): g is not written"),
              std::string::npos)
        << Slurp(log);
    EXPECT_TRUE(Tree(dir).empty()) << "left: " << Tree(dir).begin()->first;
  }
  // compare with streams running: the rows so far are kept, its run
  // directories are removed.
  {
    const fs::path dir = FreshTempDir("compare");
    const fs::path log = FreshTempDir("compare_log") / "stderr.txt";
    std::string longer = kTinyScenario;
    longer.replace(longer.find("duration_s = 12.0"), 17, "duration_s = 200.0");
    std::ofstream(dir / "s.toml") << longer;
    const auto [status, took] =
        Interrupt(dir,
                  IntmanExe() +
                      " compare --quiet --backend kinematic --scenario s.toml --policies "
                      "ttr,bestseq --streams 20 -j 2 --out c",
                  log, [&] {
                    const std::string rows = Slurp(dir / "c" / "streams.csv");
                    return std::count(rows.begin(), rows.end(), '\n') >= 2;
                  });
    EXPECT_EQ(status, 130) << Slurp(log);
    EXPECT_LT(took, 1.0);
    EXPECT_NE(Slurp(log).find("intman: interrupted: "), std::string::npos) << Slurp(log);
    EXPECT_FALSE(fs::exists(dir / "c" / ".runs"));
    EXPECT_TRUE(fs::exists(dir / "c" / "streams.csv"));
  }
}

TEST(CompareBadInput, Rule4_AResumedComparisonKeepsAUsersFilesInItsWorkDirectories) {
  const fs::path dir = FreshTempDir("c");
  std::ofstream(dir / "s.toml") << kTinyScenario;
  const std::string command = "cd '" + dir.string() + "' && " + Compare() + " --streams 2 --out c";
  ASSERT_EQ(RunCommand(command).exit_code, 0);
  // One stream to run again (its row removed), the user's files where the
  // comparison works, and what a killed comparison leaves there.
  const std::string rows = Slurp(dir / "c" / "streams.csv");
  std::ofstream(dir / "c" / "streams.csv") << rows.substr(0, rows.rfind('\n', rows.size() - 2) + 1);
  const std::map<std::string, std::string> mine = {
      {"c/.runs/notes.txt", "mine"}, {"c/.runs/w0/notes.txt", "mine too"}, {"c/.plot/x", "x"}};
  for (const auto& [rel, bytes] : mine) {
    fs::create_directories((dir / rel).parent_path());
    std::ofstream(dir / rel) << bytes;
  }
  fs::create_directories(dir / "c" / ".runs" / "w1" / ".stream3.partial-AbC123");
  std::ofstream(dir / "c" / ".runs" / "w1" / ".stream3.partial-AbC123" / "robots.csv") << "id\n";
  const auto r = RunCommand(command);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("(3 found done, 1 run now"), std::string::npos) << r.output;
  EXPECT_EQ(Slurp(dir / "c" / "streams.csv"), rows);
  for (const auto& [rel, bytes] : mine) EXPECT_EQ(Slurp(dir / rel), bytes) << rel;
  EXPECT_FALSE(fs::exists(dir / "c" / ".runs" / "w1"));  // ours alone: removed
}

TEST(CompareBadInput, Rule6_AResumedComparisonIsTheSameComparison) {
  const std::string args = " --streams 1 --out c";
  std::vector<BadInputCase> table;
  // The scenario's duration, then its network file, changed between two runs.
  auto earlier = Finished("earlier", args);
  auto changed = earlier;
  changed["s.toml"].replace(changed["s.toml"].find("duration_s = 12.0"), 17, "duration_s = 30.0");
  table.push_back(
      {Compare() + args, "scenario s.toml: timing.duration_s was 12.0, is 30.0", changed, 2, 10});
  {
    const fs::path dir = FreshTempDir("network");
    fs::copy_file(testing::WarehouseNetwork(), dir / "n.net.xml");
    std::string toml = kTinyScenario;
    toml.replace(toml.find("@warehouse"), 10, "n.net.xml");
    std::ofstream(dir / "s.toml") << toml;
    ASSERT_EQ(RunCommand("cd '" + dir.string() + "' && " + Compare() + args).exit_code, 0);
    auto files = Tree(dir);
    files["n.net.xml"] += "<!-- edited -->\n";
    table.push_back(
        {Compare() + args, "scenario s.toml: its network file has changed", files, 2, 10});
  }
  // A policy's file= changed.
  {
    const fs::path dir = FreshTempDir("policy");
    fs::copy_file(testing::SourceDir() / "scenarios" / "policies" / "sim-2.policy.json",
                  dir / "p.json");
    std::ofstream(dir / "s.toml") << kTinyScenario;
    const std::string cml = Compare("'ttr,cml:file=p.json'");
    ASSERT_EQ(RunCommand("cd '" + dir.string() + "' && " + cml + args).exit_code, 0);
    auto files = Tree(dir);
    files["p.json"] += "\n";
    table.push_back({cml + args, "the file of policy cml:file=p.json has changed", files, 2, 10});
  }
  // The general policy that cml without a file runs (docs/design.md §8.6) changed.
  {
    const fs::path dir = FreshTempDir("general");
    fs::create_directories(dir / "data" / "policies");
    fs::copy_file(testing::SourceDir() / "scenarios" / "policies" / "general.policy.json",
                  dir / "data" / "policies" / "general.policy.json");
    std::ofstream(dir / "s.toml") << kTinyScenario;
    const std::string cml = "env INTMAN_SCENARIO_DIR=\"$PWD/data\" " + Compare("'ttr,cml'");
    ASSERT_EQ(RunCommand("cd '" + dir.string() + "' && " + cml + args).exit_code, 0);
    auto files = Tree(dir);
    files["data/policies/general.policy.json"] += "\n";
    table.push_back(
        {cml + args, "scenario s.toml: its general_policy_file file has changed", files, 2, 10});
  }
  // Another build of intman (a copy of its executable, one byte longer).
  {
    const fs::path dir = FreshTempDir("build");
    const fs::path exe = FreshTempDir("build_exe") / "intman";
    fs::copy_file(IntmanExe(), exe);
    std::ofstream(dir / "s.toml") << kTinyScenario;
    const std::string copy = exe.string() +
                             " compare --quiet --backend kinematic --scenario s.toml --policies "
                             "ttr,cdt";
    ASSERT_EQ(RunCommand("cd '" + dir.string() + "' && " + copy + args).exit_code, 0);
    std::ofstream(exe, std::ios::app | std::ios::binary) << '\0';
    table.push_back({copy + args, "another build of intman", Tree(dir), 2, 10});
  }
  ExpectCleanRefusals("intman", table);
}

TEST(CompareBadInput, Rule9_SeedsAreRefusedWhenTheyAreNotSeedsOrTheirRangeWraps) {
  const std::map<std::string, std::string> scenario = {{"s.toml", kTinyScenario}};
  std::vector<BadInputCase> table;
  for (const std::string& command : {Compare() + " --out c", OptGap() + " --duration 10 --out g"}) {
    for (const auto& [args, expect] : std::vector<std::pair<std::string, std::string>>{
             {" --first-seed -1", "--first-seed: '-1' is not a seed"},
             {" --first-seed 18446744073709551616", "is not a seed"},
             {" --first-seed ' 7'", "is not a seed"},
             {" --first-seed 0x10", "is not a seed"},
             {" --first-seed 18446744073709551615 --streams 2", "passes the largest seed"},
             {" --first-seed 18446744073709551606 --streams 11", "passes the largest seed"},
         })
      table.push_back({command + args, expect, scenario, 2, 10});
  }
  ExpectCleanRefusals("intman", table);
  // The largest seed, alone, is a seed.
  const auto last = Finished("last", " --streams 1 --first-seed 18446744073709551615 --out c");
  EXPECT_NE(last.at("c/streams.csv").find(",0,18446744073709551615,ok,"), std::string::npos)
      << last.at("c/streams.csv");
}

}  // namespace
}  // namespace intman
