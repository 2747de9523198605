// End-to-end: `intman run` on the kinematic backend, verified by the
// independent checker; reproducibility; bad input.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <vector>

#include "intman_check/checker.hpp"
#include "run_helpers.hpp"
#include "test_worlds.hpp"

namespace intman {
namespace {

using testing::FreshTempDir;
using testing::IntmanExe;
using testing::RunCommand;
using testing::SourceDir;

using testing::Slurp;

nlohmann::json Summary(const std::filesystem::path& dir) {
  return nlohmann::json::parse(Slurp(dir / "summary.json"));
}

std::string IntmanRun(const std::string& args) { return IntmanExe() + " run --quiet " + args; }

TEST(RunCommand, WritesTheFiveOutputsAndPassesTheIndependentChecker) {
  const auto dir = FreshTempDir("run_ttr");
  const auto out = dir / "out";
  const auto r =
      RunCommand(IntmanRun("--scenario sim-2 --policy ttr --rate 0.1 --seed 3 --duration 120 "
                           "--out " +
                           out.string()));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (const char* f :
       {"geometry.json", "robots.csv", "trajectories.csv", "phases.csv", "summary.json"})
    EXPECT_TRUE(std::filesystem::is_regular_file(out / f)) << f;
  const auto report = intman_check::CheckRunDirectory(out);
  EXPECT_EQ(report.total_violations(), 0u) << intman_check::FormatReport(report);
  EXPECT_GT(report.robots, 20u);
  // geometry.json: the conflict matrix of docs/design.md §2.4, d = 7.00 m, straight w = 2.80 m.
  const auto g = nlohmann::json::parse(Slurp(out / "geometry.json"));
  const std::map<int, std::vector<int>> table = {
      {1, {3, 6, 7, 8}}, {2, {3, 4, 5, 8}}, {3, {1, 2, 5, 8}}, {4, {2, 5, 6, 7}},
      {5, {2, 3, 4, 7}}, {6, {1, 4, 7, 8}}, {7, {1, 4, 5, 6}}, {8, {1, 2, 3, 6}}};
  ASSERT_EQ(g["lanes"].size(), 8u);
  for (const auto& lane : g["lanes"]) {
    const int id = lane["id"];
    EXPECT_EQ(lane["conflicts"].get<std::vector<int>>(), table.at(id)) << "lane " << id;
    // The network's d = 7 m; on the turning lanes x = 0 sits before the
    // junction by the footprint clearance (padded conflict zone).
    const double a = lane["zone_entry_offset"].get<double>();
    EXPECT_NEAR(lane["approach_length"].get<double>() + a, 7.0, 0.01);
    if (id % 2 == 1) {
      EXPECT_EQ(a, 0.0);
      EXPECT_NEAR(lane["intersection_length"].get<double>(), 2.8, 0.01);
    } else {
      EXPECT_GT(a, 0.1);
      EXPECT_GT(lane["rear_end_clearance"].get<double>(), 0.1);
    }
  }
  const auto s = Summary(out);
  EXPECT_EQ(s["safety_violations"], 0);
  EXPECT_EQ(s["solver_failures"], 0);
  EXPECT_EQ(s["seed"], 3);
  EXPECT_EQ(s["policy"], "ttr");
  EXPECT_TRUE(s["completed"].get<bool>());
  EXPECT_GT(s["objective"].get<double>(), 0.0);
  EXPECT_GT(s["counted_robots"].get<int>(), 0);
  EXPECT_EQ(s["counted_exited"], s["counted_robots"]);
}

TEST(RunCommand, SameCommandGivesByteIdenticalRobotsAndTrajectories) {
  const auto dir = FreshTempDir("run_repro");
  const std::string args =
      "--scenario sim-5 --policy random --seed 11 --duration 60 --warmup 20 --out ";
  ASSERT_EQ(RunCommand(IntmanRun(args + (dir / "a").string())).exit_code, 0);
  ASSERT_EQ(RunCommand(IntmanRun(args + (dir / "b").string())).exit_code, 0);
  ASSERT_EQ(RunCommand(IntmanRun(args + (dir / "a").string())).exit_code, 0);  // rerun in place
  for (const char* f : {"robots.csv", "trajectories.csv", "geometry.json", "collisions.csv"})
    EXPECT_EQ(Slurp(dir / "a" / f), Slurp(dir / "b" / f)) << f;
  EXPECT_FALSE(Slurp(dir / "a" / "trajectories.csv").empty());
  // phases.csv: identical but for its two timing columns (precedence_s, solve_s).
  auto without_timings = [](const std::string& text) {  // precedence_s, solve_s: columns 6, 7
    std::string out;
    std::istringstream in(text);
    for (std::string line; std::getline(in, line);) {
      std::vector<std::string> cells;
      std::istringstream row(line);
      for (std::string cell; std::getline(row, cell, ',');) cells.push_back(cell);
      for (size_t c = 0; c < cells.size(); ++c)
        if (c != 5 && c != 6) out += cells[c] + ',';
      out += '\n';
    }
    return out;
  };
  const std::string phases_a = without_timings(Slurp(dir / "a" / "phases.csv"));
  EXPECT_EQ(phases_a, without_timings(Slurp(dir / "b" / "phases.csv")));
  EXPECT_GT(phases_a.size(), 100u);
}

TEST(RunCommand, EveryPolicyRunsSafelyAtPlanStepOne) {
  // Every policy of the registry, as `intman policies --names` lists it.
  const auto names = RunCommand(IntmanExe() + " policies --names");
  ASSERT_EQ(names.exit_code, 0) << names.output;
  std::vector<std::string> policies;
  std::istringstream lines(names.output);
  for (std::string line; std::getline(lines, line);)
    if (!line.empty()) policies.push_back(line);
  EXPECT_GE(policies.size(), 6u) << names.output;
  for (const std::string& name : policies) {
    // python runs a Python callable it is named with: python/tests/test_policy.py.
    if (name == "python") continue;
    // bestseq's and combined's searches capped, so that the test stays quick under the
    // sanitizers (combined solves one joint NLP per order).
    // cml runs the scenario's policy_file (the shipped Sim-2 policy), cmlcen
    // the shipped central one.
    const std::string policy =
        name == "bestseq"    ? "bestseq:max_orders=60"
        : name == "combined" ? "combined:max_orders=1"
        : name == "cmlcen"
            ? "cmlcen:file=" +
                  (SourceDir() / "scenarios/policies/sim-2-central.policy.json").string()
            : name;
    const auto out = FreshTempDir("run_" + name) / "out";
    const auto r = RunCommand(IntmanRun("--scenario sim-2 --policy " + policy +
                                        " --rate 0.15 --seed 5 --duration 60 --warmup 20 --out " +
                                        out.string()));
    ASSERT_EQ(r.exit_code, 0) << policy << ": " << r.output;
    const auto report = intman_check::CheckRunDirectory(out);
    EXPECT_EQ(report.total_violations(), 0u) << policy << "\n"
                                             << intman_check::FormatReport(report);
    EXPECT_EQ(Summary(out)["solver_failures"], 0) << policy;
  }
}

// combined:bound=1: phases.csv gives each phase's Σ J and the certified
// bound on it, which lies above it.
TEST(RunCommand, CombinedWithBoundWritesTheBoundOfEachPhase) {
  const auto out = FreshTempDir("run_combined_bound") / "out";
  const auto r = RunCommand(IntmanRun(
      "--backend kinematic --scenario sim-1 --policy combined:bound=1,max_orders=20 --rate 0.05 "
      "--seed 2 --duration 40 --warmup 10 --out " +
      out.string()));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::istringstream lines(Slurp(out / "phases.csv"));
  std::string line;
  std::getline(lines, line);
  ASSERT_EQ(line,
            "k,t,n_provisional,n_scheduled,n_deferred,precedence_s,solve_s,objective_m,"
            "upper_bound_m");
  int bounded = 0;
  while (std::getline(lines, line)) {
    std::vector<std::string> cells;
    std::istringstream row(line);
    for (std::string cell; std::getline(row, cell, ',');) cells.push_back(cell);
    if (line.back() == ',') cells.emplace_back();
    ASSERT_EQ(cells.size(), 9u) << line;
    if (std::stoi(cells[2]) == 0) continue;  // no V_p: nothing to bound
    ASSERT_FALSE(cells[8].empty()) << line;
    EXPECT_GE(std::stod(cells[8]), std::stod(cells[7]) - 1e-6) << line;
    ++bounded;
  }
  EXPECT_GT(bounded, 3);
}

TEST(RunCommand, FinePlanStepRunsSafely) {
  const auto out = FreshTempDir("run_fine") / "out";
  const auto r = RunCommand(
      IntmanRun("--scenario sim-2 --policy ttr --rate 0.05 --seed 2 --duration 24 --warmup 6 "
                "--plan-step 0.1 --horizon 20 --out " +
                out.string()));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto report = intman_check::CheckRunDirectory(out);
  EXPECT_EQ(report.total_violations(), 0u) << intman_check::FormatReport(report);
}

struct BadInput {
  std::string name;
  std::string args;
  std::string expected;  // part of the error line
};

void PrintTo(const BadInput& c, std::ostream* os) { *os << c.name << ": " << c.args; }

class RunCommandBadInput : public ::testing::TestWithParam<BadInput> {};

TEST_P(RunCommandBadInput, OneErrorLineNonZeroExitNoOutputDirectory) {
  const auto& c = GetParam();
  const auto dir = FreshTempDir("bad_" + c.name);
  {
    std::ofstream(dir / "malformed.toml") << "[timing\nplan_step_s = 1.0\n";
    std::ofstream(dir / "bad_network.toml") << "network = \"broken.net.xml\"\n";
    std::ofstream(dir / "broken.net.xml") << "<net><junction id=\"a\"\n";
    std::ofstream(dir / "missing_network.toml") << "network = \"nowhere.net.xml\"\n";
    std::ofstream(dir / "fastest.toml") << "# no such policy\npolicy = \"fastest\"\n";
    // cml without one runs the general policy; a central policy has none.
    std::ofstream(dir / "cmlcen.toml")
        << "# a central learned policy, but no policy file\npolicy = \"cmlcen\"\n";
  }
  std::string args = c.args;
  for (size_t p; (p = args.find("DIR")) != std::string::npos;) args.replace(p, 3, dir.string());
  const auto out = dir / "out";
  const auto r = RunCommand(IntmanRun(args + " --out " + out.string()));
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("error"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find(c.expected), std::string::npos) << r.output;
  EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;
  EXPECT_FALSE(std::filesystem::exists(out));
  for (const auto& e : std::filesystem::directory_iterator(dir))
    EXPECT_EQ(e.path().filename().string().find(".out.partial"), std::string::npos);
}

INSTANTIATE_TEST_SUITE_P(
    Cases, RunCommandBadInput,
    ::testing::Values(
        BadInput{"missing_scenario", "--scenario DIR/none.toml", "none.toml"},
        BadInput{"malformed_scenario", "--scenario DIR/malformed.toml", "malformed.toml"},
        BadInput{"malformed_network", "--scenario DIR/bad_network.toml", "broken.net.xml"},
        BadInput{"missing_network", "--scenario DIR/missing_network.toml", "nowhere.net.xml"},
        BadInput{"unknown_policy", "--policy fastest", "fastest"},
        BadInput{"negative_rate", "--rate -0.1", "rate"},
        BadInput{"plan_step_not_dividing", "--plan-step 0.7", "plan_step"},
        BadInput{"unknown_backend", "--backend warp", "warp"},
        BadInput{"unknown_option", "--frobnicate 3", "frobnicate"},
        // CLI11 reads these as 2^64 - 1 and 2^64 - 2; the scenario files refuse them.
        BadInput{"seed_minus_one", "--seed -1", "--seed: '-1' is not a seed"},
        BadInput{"seed_minus_two", "--seed -2", "--seed: '-2' is not a seed"},
        BadInput{"seed_too_large", "--seed 18446744073709551616",
                 "--seed: '18446744073709551616' is not a seed"},
        BadInput{"seed_not_integer", "--seed 1.5", "--seed: '1.5' is not a seed"},
        BadInput{"toml_unknown_policy", "--scenario DIR/fastest.toml",
                 "fastest.toml:2: policy: unknown policy 'fastest'"},
        BadInput{"toml_cmlcen_without_policy_file", "--scenario DIR/cmlcen.toml",
                 "policy 'cmlcen' needs a policy file"},
        BadInput{"cml_missing_file", "--policy cml:file=DIR/none.policy.json",
                 "none.policy.json: (file): cannot be read"}),
    [](const auto& info) { return info.param.name; });

// A scenario that names no policy_file runs the shipped general policy under
// --policy cml (docs/design.md §8.6): the same files as naming it with file=,
// on a junction its training never saw; the checker passes the run.
TEST(RunCommand, CmlWithoutAPolicyFileRunsTheGeneralPolicy) {
  const auto dir = FreshTempDir("intman_cml_general");
  const std::string scenario = " --scenario " +
                               (SourceDir() / "scenarios/junctions/unseen-tee-left.toml").string() +
                               " --backend kinematic --duration 100 --warmup 10 --rate 0.2";
  const std::string general = (SourceDir() / "scenarios/policies/general.policy.json").string();
  const auto implicit = RunCommand(
      IntmanRun(scenario + " --policy cml --out " + (dir / "implicit").string() + " 2>&1"));
  ASSERT_EQ(implicit.exit_code, 0) << implicit.output;
  const auto named = RunCommand(IntmanRun(scenario + " --policy cml:file=" + general + " --out " +
                                          (dir / "named").string() + " 2>&1"));
  ASSERT_EQ(named.exit_code, 0) << named.output;
  EXPECT_EQ(Slurp(dir / "implicit/trajectories.csv"), Slurp(dir / "named/trajectories.csv"));
  EXPECT_EQ(Slurp(dir / "implicit/robots.csv"), Slurp(dir / "named/robots.csv"));
  // Not the order of some heuristic by accident: ttr orders this stream otherwise.
  const auto ttr =
      RunCommand(IntmanRun(scenario + " --policy ttr --out " + (dir / "ttr").string() + " 2>&1"));
  ASSERT_EQ(ttr.exit_code, 0) << ttr.output;
  EXPECT_NE(Slurp(dir / "implicit/robots.csv"), Slurp(dir / "ttr/robots.csv"));
  const auto report = intman_check::CheckRunDirectory(dir / "implicit");
  EXPECT_EQ(report.total_violations(), 0u) << intman_check::FormatReport(report);
}

TEST(RunCommand, AnUnknownCommandIsNamed) {
  const auto r = RunCommand(IntmanExe() + " frobnicate");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_EQ(
      r.output,
      "intman: error: unknown command 'frobnicate' (commands of intman: run, policies, worlds, "
      "replay, scenario, render, compare, optgap, capacity, mocap, network; see intman --help)\n");
  const auto nested = RunCommand(IntmanExe() + " scenario frobnicate");
  EXPECT_EQ(nested.exit_code, 2) << nested.output;
  EXPECT_NE(nested.output.find("unknown command 'frobnicate' (commands of intman scenario: "
                               "generate; see intman scenario --help)"),
            std::string::npos)
      << nested.output;
}

std::vector<std::vector<std::string>> CsvRows(const std::filesystem::path& file) {
  std::vector<std::vector<std::string>> rows;
  std::ifstream in(file);
  for (std::string line; std::getline(in, line);) {
    std::vector<std::string> fields;
    std::stringstream ss(line);
    for (std::string f; std::getline(ss, f, ',');) fields.push_back(f);
    if (!line.empty() && line.back() == ',') fields.emplace_back();
    rows.push_back(fields);
  }
  return rows;
}

// At 5 robots/lane/s the drain limit ends the run with robots still inside:
// robots.csv gives only the times the run observed, and the checker flags an
// exit after the end.
TEST(RunCommand, RobotsStillInsideAtTheEndHaveNoExitTime) {
  const auto dir = FreshTempDir("drain");
  std::ofstream(dir / "dense.toml") << "[traffic]\nrate_per_lane = 5.0\n"
                                       "[timing]\nduration_s = 20.0\nwarmup_s = 0.0\n"
                                       "drain_limit_s = 5.0\n";
  const auto out = dir / "out";
  const auto r = RunCommand(IntmanRun("--backend kinematic --scenario " +
                                      (dir / "dense.toml").string() + " --out " + out.string()));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const double end = Summary(out)["end_time_s"].get<double>();
  const auto rows = CsvRows(out / "robots.csv");
  ASSERT_GT(rows.size(), 2u);
  const auto& header = rows.front();
  const auto col = [&](const std::string& name) {
    return static_cast<size_t>(std::find(header.begin(), header.end(), name) - header.begin());
  };
  const size_t t_exit = col("t_exit"), t_enter = col("t_enter");
  ASSERT_LT(t_exit, header.size());
  int blank = 0;
  for (size_t i = 1; i < rows.size(); ++i) {
    for (size_t c : {t_enter, t_exit}) {
      if (rows[i][c].empty()) continue;
      EXPECT_LE(std::stod(rows[i][c]), end) << "robot " << rows[i][0] << " " << header[c];
    }
    blank += rows[i][t_exit].empty() ? 1 : 0;
  }
  EXPECT_GT(blank, 0) << "the drain limit left no robot inside: the test shows nothing";
  const auto check = RunCommand(testing::CheckerExe() + " " + out.string());
  EXPECT_EQ(check.exit_code, 0) << check.output;

  // A t_exit after the end is a plan, not an observation: the checker says so.
  std::ifstream in(out / "robots.csv");
  std::stringstream edited;
  bool done = false;
  for (std::string line; std::getline(in, line);) {
    if (!done && line.rfind("robot,", 0) != 0) {
      auto fields = CsvRows(out / "robots.csv")[1];
      fields[t_exit] = std::to_string(end + 50.0);
      std::string joined;
      for (size_t c = 0; c < fields.size(); ++c) joined += (c ? "," : "") + fields[c];
      line = joined;
      done = true;
    }
    edited << line << '\n';
  }
  in.close();
  std::ofstream(out / "robots.csv") << edited.str();
  const auto flagged = RunCommand(testing::CheckerExe() + " " + out.string());
  EXPECT_NE(flagged.exit_code, 0) << flagged.output;
  EXPECT_NE(flagged.output.find("is after the end of the run"), std::string::npos)
      << flagged.output;
}

// SIGINT during a run: nothing of the new run is left, the earlier run stays,
// one line says so, and the exit status is 128 + 2.
void InterruptARun(const std::string& backend) {
  const auto dir = FreshTempDir("sigint_" + backend);
  const auto out = dir / "r";
  ASSERT_EQ(
      RunCommand(IntmanRun("--backend kinematic --duration 5 --warmup 0 --out " + out.string()))
          .exit_code,
      0);
  const std::string before = Slurp(out / "robots.csv");
  const std::string cmd = "exec " + IntmanExe() + " run --backend " + backend +
                          " --duration 3000 --out " + out.string() + " 2> " +
                          (dir / "stderr.txt").string() + " > /dev/null";
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    execl("/bin/sh", "sh", "-c", cmd.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  // Wait until the run is under way (its staging directory exists and holds files).
  bool running = false;
  for (int i = 0; i < 600 && !running; ++i) {
    usleep(50000);
    for (const auto& e : std::filesystem::directory_iterator(dir))
      if (e.path().filename().string().rfind(".r.partial-", 0) == 0 &&
          std::filesystem::exists(e.path() / "trajectories.csv"))
        running = true;
  }
  usleep(300000);
  kill(pid, SIGINT);
  int status = 0;
  ASSERT_EQ(waitpid(pid, &status, 0), pid);
  EXPECT_TRUE(running) << "the run never started";
  ASSERT_TRUE(WIFEXITED(status)) << "killed by signal " << WTERMSIG(status);
  EXPECT_EQ(WEXITSTATUS(status), 130);
  const std::string err = Slurp(dir / "stderr.txt");
  EXPECT_NE(err.find("intman: interrupted (signal 2): " + out.string() + " is not written"),
            std::string::npos)
      << err;
  EXPECT_EQ(Slurp(out / "robots.csv"), before);
  for (const auto& e : std::filesystem::directory_iterator(dir))
    EXPECT_EQ(e.path().filename().string().find(".partial"), std::string::npos) << e.path();
}

TEST(RunCommand, AnInterruptedKinematicRunLeavesNothingBehind) { InterruptARun("kinematic"); }
TEST(RunCommand, AnInterruptedSumoRunLeavesNothingBehind) { InterruptARun("sumo"); }

// intman worlds lists every world of the registry with its description, and
// run --help every world and each option a world declares.
TEST(RunCommand, WorldsAndRunHelpListEveryWorldOfTheRegistry) {
  const auto worlds = RunCommand(IntmanExe() + " worlds");
  const auto help = RunCommand(IntmanExe() + " run --help");
  EXPECT_EQ(worlds.exit_code, 0) << worlds.output;
  EXPECT_EQ(help.exit_code, 0) << help.output;
  ASSERT_GE(TestWorlds().entries().size(), 4u);
  for (const WorldEntry& e : TestWorlds().entries()) {
    EXPECT_NE(worlds.output.find((e.world_driven() ? e.policy : e.name) + " "), std::string::npos)
        << e.name;
    EXPECT_NE(worlds.output.find(e.description), std::string::npos) << e.name;
    if (!e.world_driven())
      EXPECT_NE(help.output.find(e.name + " (" + e.description + ")"), std::string::npos) << e.name;
    for (const WorldOption& o : e.options)
      EXPECT_NE(help.output.find("--" + o.name + " "), std::string::npos) << o.name;
  }
}

TEST(RunCommand, HelpListsTheOptions) {
  const auto r = RunCommand(IntmanExe() + " run --help");
  EXPECT_EQ(r.exit_code, 0);
  for (const char* opt : {"--backend", "--scenario", "--policy", "--rate", "--seed", "--duration",
                          "--plan-step", "--out"})
    EXPECT_NE(r.output.find(opt), std::string::npos) << opt;
}

}  // namespace
}  // namespace intman
