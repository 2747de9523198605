// A fault through the lab world on the fleet emulator in lock step
// (docs/design.md §17): the first robot to pass x = -0.3 m on lane 1 stalls
// there for 3 s, and the lab robot brakes at the braking bound to a
// standstill, v^2 / (2 |u_min|) on, where the mocap sees it stay, as a
// stalled robot of the kinematic world and SUMO does; the controller finds it
// off its plan and holds it there (docs/design.md §17.4), and after the stall
// releases it: it moves again, at its plan's speed.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "run_helpers.hpp"

namespace intman {
namespace {

using testing::FreshTempDir;
using testing::IntmanExe;
using testing::RunCommand;
using testing::SourceDir;

std::vector<std::vector<std::string>> Rows(const std::filesystem::path& csv) {
  std::ifstream in(csv);
  std::string line;
  std::getline(in, line);  // the header
  std::vector<std::vector<std::string>> rows;
  while (std::getline(in, line)) {
    std::vector<std::string> row;
    std::stringstream ss(line);
    for (std::string field; std::getline(ss, field, ',');) row.push_back(field);
    rows.push_back(row);
  }
  return rows;
}

// `intman run` of the lab scenario on the fleet emulator in lock step
// (lab/emulator.toml), from t = 0, quiet, with `options`.
testing::CommandResult RunOnEmulator(const std::string& options) {
  return RunCommand(IntmanExe() + " run --scenario lab --backend lab --lab-config " +
                    (SourceDir() / "lab" / "emulator.toml").string() + " --warmup 0 --quiet " +
                    options);
}

// intman-check with the lab's options: measured states, zones judged b
// inside their padding, tracking within b, poses to 5 mm.
testing::CommandResult CheckLabRun(const std::filesystem::path& run) {
  return RunCommand(testing::CheckerExe() +
                    " --no-dynamics --zone-margin 0.075 --max-tracking-error 0.075"
                    " --pose-tol 0.005 " +
                    run.string());
}

TEST(LabFault, AStalledLabRobotBrakesAtItsBoundIsHeldThereAndMovesOnAfter) {
  const auto dir = FreshTempDir("stall");
  std::ofstream(dir / "faults.toml")
      << "[[faults]]\nkind = \"stall\"\nlane = 1\nnth = 1\nat_m = -0.3\nduration_s = 3\n";
  const auto run = dir / "run";
  const auto r = RunOnEmulator("--duration 30 --faults " + (dir / "faults.toml").string() +
                               " --out " + run.string());
  ASSERT_TRUE(r.exit_code == 0 || r.exit_code == 3) << r.output;
  const auto faults = Rows(run / "faults.csv");
  ASSERT_EQ(faults.size(), 1u);
  ASSERT_GE(faults[0].size(), 7u);
  const int robot = std::stoi(faults[0][2]);
  const double begin = std::stod(faults[0][5]), end = std::stod(faults[0][6]);
  EXPECT_NEAR(end - begin, 3.0, 1e-9);
  // The lab's robots: u_min = -0.5 m/s^2, 0.25 m/s on the approach.
  double x_begin = NAN, v_begin = NAN;
  int held = 0, recovered = 0;
  for (const auto& row : Rows(run / "trajectories.csv")) {
    if (std::stoi(row[1]) != robot) continue;
    const double t = std::stod(row[0]), x = std::stod(row[3]), v = std::stod(row[4]);
    const double x_plan = std::stod(row[7]);
    if (std::abs(t - begin) < 1e-6) {
      x_begin = x;
      v_begin = v;
      EXPECT_GE(x, -0.3 - 1e-9);
    }
    if (t > begin + v_begin / 0.5 + 0.1 && t < end - 1e-6) {
      ++held;
      // The mocap's noise on a standstill is a few millimetres.
      EXPECT_NEAR(x, x_begin + v_begin * v_begin / (2 * 0.5), 0.01) << "t = " << t;
      EXPECT_NEAR(v, 0.0, 1e-9) << "t = " << t;
      EXPECT_NEAR(x_plan, x, 0.02) << "t = " << t << ": the controller did not hold it";
    }
    if (t > end + 1e-6) {
      // After the stall it moves again, never faster than 0.25 m/s, at its plan's speed.
      EXPECT_LE(v, 0.25 + 1e-6) << "t = " << t;
      if (v > 0.2 && std::abs(v - std::stod(row[8])) < 1e-3) ++recovered;
    }
  }
  // Found off its plan once its position or stopping point is b = 7.5 cm
  // from its plan's: braking at 0.5 m/s^2 from 0.25 m/s, in about 0.3 s.
  double detected = NAN;
  for (const auto& row : Rows(run / "supervision.csv"))
    if (std::stoi(row[1]) == robot && row[2] == "off_plan" && std::isnan(detected))
      detected = std::stod(row[0]);
  EXPECT_GE(detected, begin - 1e-9);
  EXPECT_LE(detected, begin + 0.4);
  EXPECT_GT(v_begin, 0.2);
  EXPECT_GT(held, 40);       // 2.4 s of 50 ms steps
  EXPECT_GT(recovered, 40);  // at its plan's speed for 2 s after
}

// Lab robot 2 stalls on the ring at t = 1 s, cruising to its place behind
// robot 1 before lane 1's entry (docs/design.md §17.2): the lab world brakes
// it at its bound to a standstill and holds it there, a robot that comes
// round behind it waits behind it, and after the stall it goes on. No plan of
// the controller is involved (the ring is the lab's own), and intman-check
// passes the run (every pair of bodies of world_poses.csv included).
TEST(LabFault, ALabRobotStalledOnTheRingStandsThereTheRobotsBehindItWaitAndItMovesOnAfter) {
  const auto dir = FreshTempDir("ring");
  std::ofstream(dir / "faults.toml")
      << "[[faults]]\nkind = \"stall\"\nlab_robot = 2\nat_s = 1\nduration_s = 40\n"
      // A second stall of a robot stalled already begins when the first ends.
      << "[[faults]]\nkind = \"stall\"\nlab_robot = 2\nat_s = 10\nduration_s = 0.5\n";
  const auto run = dir / "run";
  const auto r = RunOnEmulator("--duration 80 --faults " + (dir / "faults.toml").string() +
                               " --out " + run.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto faults = Rows(run / "faults.csv");
  ASSERT_EQ(faults.size(), 2u);
  ASSERT_EQ(faults[0].size(), 19u);
  EXPECT_EQ(faults[0][2], "") << "a stall on the ring is of no robot of the controller";
  EXPECT_EQ(faults[0][18], "2");
  EXPECT_EQ(std::stod(faults[0][5]), 1.0);
  EXPECT_EQ(std::stod(faults[0][6]), 41.0);
  EXPECT_EQ(std::stod(faults[1][5]), 41.0);
  EXPECT_EQ(std::stod(faults[1][6]), 41.5);
  // world_poses.csv: t, robot (the lab robot), pos_x, pos_y, angle, length,
  // width, lane, x (on its leg), held.
  std::map<std::string, std::map<int, std::vector<double>>> at;  // t -> robot -> row
  for (const auto& row : Rows(run / "world_poses.csv")) {
    std::vector<double> v;
    for (const auto& f : row) v.push_back(std::stod(f));
    at[row[0]][std::stoi(row[1])] = v;
  }
  double x_stood = NAN, after = NAN, closest = 1e9;
  int stood = 0;
  for (const auto& [t_text, robots] : at) {
    const double t = std::stod(t_text);
    const auto me = robots.find(2);
    ASSERT_NE(me, robots.end()) << t_text;
    const double x = me->second[8];
    if (t >= 2.0 - 1e-9 && t < 41.0 - 1e-9) {
      if (std::isnan(x_stood)) x_stood = x;
      EXPECT_NEAR(x, x_stood, 0.01) << "t = " << t << ": it moved during its stall";
      ++stood;
      for (const auto& [other, v] : robots)
        if (other != 2)
          closest = std::min(closest, std::hypot(v[2] - me->second[2], v[3] - me->second[3]));
    }
    if (std::abs(t - 44.0) < 1e-6) after = x;
  }
  EXPECT_GT(stood, 700);  // 39 s of 50 ms steps
  EXPECT_LT(closest, 0.4) << "no robot came round behind it";
  EXPECT_GT(after, x_stood + 0.3) << "it did not go on after its stall";
  const auto check = CheckLabRun(run);
  EXPECT_EQ(check.exit_code, 0) << check.output;
}

// A lab robot named where there are none, or one the configuration lacks:
// one line naming the field, exit status 2, nothing written.
TEST(LabFault, ALabRobotThatIsNotThereIsRefusedInOneLine) {
  const auto dir = FreshTempDir("refused");
  std::ofstream(dir / "nine.toml")
      << "[[faults]]\nkind = \"stall\"\nlab_robot = 9\nat_s = 1\nduration_s = 4\n";
  const auto nine = RunOnEmulator("--duration 10 --faults " + (dir / "nine.toml").string() +
                                  " --out " + (dir / "a").string());
  EXPECT_EQ(nine.exit_code, 2) << nine.output;
  EXPECT_NE(nine.output.find("faults[0].lab_robot: no robot 9 in the lab configuration"),
            std::string::npos)
      << nine.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "a"));
  std::ofstream(dir / "two.toml")
      << "[[faults]]\nkind = \"stall\"\nlab_robot = 2\nat_s = 1\nduration_s = 4\n";
  const auto kinematic =
      RunCommand(IntmanExe() + " run --scenario sim-2 --duration 10 --warmup 0 --quiet --faults " +
                 (dir / "two.toml").string() + " --out " + (dir / "b").string());
  EXPECT_EQ(kinematic.exit_code, 2) << kinematic.output;
  EXPECT_NE(kinematic.output.find("faults[0].lab_robot: only the lab world"), std::string::npos)
      << kinematic.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "b"));
}

// A stall in the intersection and a lag on the fleet emulator, with and
// without fault tolerance: intman-check passes the run with the lab's
// options (tracking within b, zones judged b inside their padding). The
// controller plans a lead ahead of each coordination instant (paper §VI): a
// robot it keeps clear of the stalled one between phase k's computation and
// kT_c must keep (9) until (k+1)T_c, not only until kT_c, or it drives into
// the intersection on the end of its provisional plan (docs/design.md §17.4).
TEST(LabFault, ALabRunWithAStallInTheIntersectionAndALagPassesTheChecker) {
  const auto dir = FreshTempDir("checked");
  std::ofstream(dir / "faults.toml")
      << "[[faults]]\nkind = \"stall\"\nlane = 1\nnth = 1\nat_m = 0.3\nduration_s = 4\n"
      << "[[faults]]\nkind = \"lag\"\nlane = 3\nnth = 1\nat_s = 10\nduration_s = 5\n"
      << "fraction = 0.5\n";
  for (const std::string tolerant : {"", " --fault-tolerant"}) {
    const auto run = dir / ("run" + std::to_string(tolerant.size()));
    const auto r = RunOnEmulator("--duration 40 --faults " + (dir / "faults.toml").string() +
                                 tolerant + " --out " + run.string());
    ASSERT_EQ(r.exit_code, 0) << tolerant << "\n" << r.output;
    const auto faults = Rows(run / "faults.csv");
    ASSERT_EQ(faults.size(), 2u);
    for (const auto& f : faults) EXPECT_FALSE(f[11].empty()) << "fault " << f[0] << " not detected";
    const auto check = CheckLabRun(run);
    EXPECT_EQ(check.exit_code, 0) << tolerant << "\n" << check.output;
  }
}

// scenarios/faults/lab-campaign.toml on the fleet emulator over twelve
// streams, with and without fault tolerance: every run passes intman-check
// with the lab's options. Some of these runs failed before the fixes of
// docs/design.md §17.4 (the provisional horizon under a lead, re-planning
// on-plan robots from their plans, closed stretches padded by b) and of
// docs/design.md §12 (closed zones judged b inside, event times under a
// robot's own fault).
TEST(LabFault, TheLabCampaignPassesTheCheckerOnEveryStream) {
  const auto dir = FreshTempDir("campaign");
  const std::string faults = (SourceDir() / "scenarios" / "faults" / "lab-campaign.toml").string();
  int runs = 0;
  for (int seed = 1; seed <= 12; ++seed)
    for (const std::string tolerant : {"", " --fault-tolerant"}) {
      const auto run = dir / ("s" + std::to_string(seed) + (tolerant.empty() ? "" : "ft"));
      const auto r = RunOnEmulator("--duration 120 --seed " + std::to_string(seed) + " --faults " +
                                   faults + tolerant + " --out " + run.string());
      ASSERT_EQ(r.exit_code, 0) << run << "\n" << r.output;
      const auto check = CheckLabRun(run);
      EXPECT_EQ(check.exit_code, 0) << run << "\n" << check.output;
      EXPECT_GE(Rows(run / "faults.csv").size(), 7u) << run;
      ++runs;
    }
  EXPECT_EQ(runs, 24);
}

}  // namespace
}  // namespace intman
