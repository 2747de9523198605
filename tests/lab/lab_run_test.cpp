// `intman run --backend lab` end to end on the fleet emulator in lock step:
// eight robots loop for ten minutes, and the independent checker verifies the
// run on the mocap poses of every robot (world_poses.csv), in the RoI or not.
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "run_helpers.hpp"

namespace intman {
namespace {

using testing::CheckerExe;
using testing::FreshTempDir;
using testing::IntmanExe;
using testing::RunCommand;
using testing::Slurp;
using testing::SourceDir;

// Crossings of each lab robot (lab_robots.csv).
std::vector<int> Crossings(const std::filesystem::path& run) {
  std::ifstream in(run / "lab_robots.csv");
  std::string line;
  std::getline(in, line);
  std::vector<int> out;
  while (std::getline(in, line)) {
    std::stringstream ss(line);
    std::string id, body, crossings;
    std::getline(ss, id, ',');
    std::getline(ss, body, ',');
    std::getline(ss, crossings, ',');
    out.push_back(std::stoi(crossings));
  }
  return out;
}

void TenMinutesOf(const std::string& config, const std::string& name) {
  const auto dir = FreshTempDir(name);
  const auto run = dir / "run";
  const auto r = RunCommand(IntmanExe() + " run --scenario lab --backend lab --lab-config " +
                            (SourceDir() / "lab" / config).string() +
                            " --duration 600 --warmup 0 --quiet --out " + run.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("safety violations 0"), std::string::npos) << r.output;
  // Judged with L (b = 0.075 m inside the zones padded for L + 2b), the
  // tracking error within b, every pair of mocap footprints apart (5 mm:
  // the mocap's noise on a pose).
  const auto check =
      RunCommand(CheckerExe() + " " + run.string() +
                 " --no-dynamics --zone-margin 0.075 --max-tracking-error 0.075 --pose-tol 0.005");
  EXPECT_EQ(check.exit_code, 0) << check.output;
  EXPECT_NE(check.output.find("world poses:"), std::string::npos) << check.output;
  const std::vector<int> crossings = Crossings(run);
  ASSERT_EQ(crossings.size(), 8u);
  for (size_t i = 0; i < crossings.size(); ++i)
    EXPECT_GE(crossings[i], 10) << "robot " << i + 1 << " crossed only " << crossings[i];
}

TEST(LabRun, EightRobotsLoopTenMinutesWithoutACollision) {
  TenMinutesOf("emulator.toml", "lossless");
}

TEST(LabRun, EightRobotsLoopTenMinutesBehindLossyLinks) {
  // 5 % of the datagrams lost each way, 20-50 ms of delay.
  TenMinutesOf("emulator-lossy.toml", "lossy");
}

TEST(LabRun, TheEStopFileStopsTheRunAndEveryRobot) {
  const auto dir = FreshTempDir("estop");
  const auto stop = dir / "STOP";
  std::ofstream(stop) << "";
  std::ifstream in(SourceDir() / "lab" / "emulator.toml");
  std::stringstream config;
  config << in.rdbuf() << "\n[safety]\nestop_file = \"" << stop.string() << "\"\n";
  std::ofstream(dir / "lab.toml") << config.str();
  const auto r = RunCommand(IntmanExe() + " run --scenario lab --backend lab --lab-config " +
                            (dir / "lab.toml").string() +
                            " --duration 60 --warmup 0 --quiet --out " + (dir / "run").string());
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("lab: e-stop at t = "), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("every robot stood still"), std::string::npos) << r.output;
  // The run up to the e-stop is written, its session included, and the
  // replay meets the e-stop where the run did (the file is there meanwhile).
  const auto run = dir / "run";
  ASSERT_TRUE(std::filesystem::exists(run / "summary.json"));
  EXPECT_NE(Slurp(run / "summary.json").find("\"ended_by_world\": \"lab: e-stop at t = "),
            std::string::npos);
  EXPECT_NE(Slurp(run / "lab_log.jsonl").find("\"event\":\"estop\""), std::string::npos);
  const auto replay = RunCommand(
      IntmanExe() + " run --scenario lab --backend lab --lab-config " +
      (dir / "lab.toml").string() + " --duration 60 --warmup 0 --quiet --out " +
      (dir / "replay").string() + " --replay-session " + (run / "lab_session.jsonl.gz").string());
  EXPECT_EQ(replay.exit_code, 1) << replay.output;
  EXPECT_NE(replay.output.find("lab: e-stop at t = "), std::string::npos) << replay.output;
  for (const char* file : {"lab_log.jsonl", "world_poses.csv", "trajectories.csv"})
    EXPECT_TRUE(Slurp(run / file) == Slurp(dir / "replay" / file)) << file;
}

TEST(LabRun, ABadLabConfigurationIsOneLineNamingTheFileAndField) {
  const auto dir = FreshTempDir("bad");
  struct Case {
    std::string text, expect;
  };
  const std::vector<Case> cases = {
      {"[emulator]\n", "robot: expected one [[robot]] table"},
      {"colour = 3\n[[robot]]\nid = 1\nnext_lane = 1\nbefore_entry_m = 1\n[emulator]\n",
       "unknown key 'colour'"},
      {"[[robot]]\nid = 1\nnext_lane = 1\nbefore_entry_m = 1\naddress = \"nowhere\"\n",
       "robot 1: address: expected IPV4:PORT"},
      {"[[robot]]\nid = 1\nnext_lane = 1\nbefore_entry_m = 1\n", "robot 1: address: missing"},
      {"[[robot]]\nid = 1\nnext_lane = 9\nbefore_entry_m = 1\n[emulator]\n",
       "robot 1: next_lane: the network has no lane 9"},
      {"[[robot]]\nid = 1\nnext_lane = 1\nbefore_entry_m = 90\n[emulator]\n",
       "robot 1: before_entry_m: 90 m before the entry of lane 1 is not on the ring"},
      {"[[robot]]\nid = 1\nnext_lane = 1\nbefore_entry_m = 1\n[[robot]]\nid = 1\nnext_lane = 2\n"
       "before_entry_m = 1\n[emulator]\n",
       "robot 1 is listed twice"},
      {"vmax_mps = -1\n[[robot]]\nid = 1\nnext_lane = 1\nbefore_entry_m = 1\n[emulator]\n",
       "vmax_mps: -1 is out of range"},
      {"[[robot]]\nid = 1\nnext_lane = 1\nbefore_entry_m = 1\n[emulator]\ncut_robot = 4\n",
       "emulator.cut_robot: no robot 4"},
      {"[[robot]\n", "lab.toml:1"},
  };
  for (const Case& c : cases) {
    const auto file = dir / "lab.toml";
    std::ofstream(file) << c.text;
    const auto out = dir / "run";
    const auto r =
        RunCommand(IntmanExe() + " run --scenario lab --backend lab --lab-config " + file.string() +
                   " --duration 10 --warmup 0 --quiet --out " + out.string());
    EXPECT_EQ(r.exit_code, 2) << c.text << r.output;
    EXPECT_NE(r.output.find(c.expect), std::string::npos) << c.text << "\n" << r.output;
    EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;
    EXPECT_FALSE(std::filesystem::exists(out)) << c.text;
  }
  const auto r = RunCommand(IntmanExe() + " run --scenario lab --backend lab --quiet --out " +
                            (dir / "run").string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("--backend lab: needs --lab-config FILE"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace intman
