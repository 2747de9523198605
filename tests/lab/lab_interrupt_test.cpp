// A lab run never loses its record (docs/design.md §9.6), against intman-fleet
// in real time over UDP, as the real lab: SIGINT during the run stops every
// robot first, then writes the run directory and the session, marked as
// ended early, and the replay of that session ends where the run did with
// the same outputs; SIGINT while the lab connects stops every robot and
// writes nothing (no run has begun). Each test waits for a point of the run
// that it can see on disk, never for a time.
#include <arpa/inet.h>
#include <fcntl.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <nlohmann/json.hpp>
#include <optional>
#include <regex>
#include <sstream>
#include <thread>

#include "run_helpers.hpp"

namespace intman {
namespace {

namespace fs = std::filesystem;
using testing::FreshTempDir;
using testing::IntmanExe;
using testing::RunCommand;
using testing::Slurp;
using testing::SourceDir;

// `n` UDP ports of 127.0.0.1 that are free now (held together while chosen).
std::vector<int> FreePorts(int n) {
  std::vector<int> fds, ports;
  for (int i = 0; i < n; ++i) {
    const int fd = socket(AF_INET, SOCK_DGRAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    socklen_t len = sizeof(a);
    if (fd < 0 || bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof(a)) != 0 ||
        getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len) != 0)
      throw std::runtime_error("no free UDP port");
    fds.push_back(fd);
    ports.push_back(ntohs(a.sin_port));
  }
  for (int fd : fds) close(fd);
  return ports;
}

// lab/realtime.toml with its mocap at ports[0] and robot i at ports[i]; the
// robots from `robots` on (robot ids 1 .. 8).
std::string RealtimeConfig(const std::vector<int>& ports, int robots) {
  std::string text = Slurp(SourceDir() / "lab" / "realtime.toml");
  for (int i = 0; i <= 8; ++i)
    text = std::regex_replace(text, std::regex("1980" + std::to_string(i) + "\\b"),
                              std::to_string(ports[static_cast<size_t>(i)]));
  // Cut the robots after the first `robots` (each block starts "[[robot]]").
  size_t at = 0;
  for (int i = 0; i <= robots && at != std::string::npos; ++i)
    at = text.find("[[robot]]", at == 0 ? 0 : at + 1);
  return at == std::string::npos ? text : text.substr(0, at);
}

// A program started with sh, its stdout and stderr into files.
struct Child {
  pid_t pid = -1;
  fs::path out, err;
};

Child Start(const std::string& command, const fs::path& dir, const std::string& name) {
  Child c{-1, dir / (name + ".out"), dir / (name + ".err")};
  const std::string cmd = "cd '" + dir.string() + "' && exec " + command + " > '" + c.out.string() +
                          "' 2> '" + c.err.string() + "' < /dev/null";
  c.pid = fork();
  if (c.pid == 0) {
    execl("/bin/sh", "sh", "-c", cmd.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  return c;
}

// Its exit status (-1: killed by a signal).
int Wait(const Child& c) {
  int status = 0;
  waitpid(c.pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// Waits until `seen` holds or the child has ended (a generous bound, not a
// measurement: a test that waits longer has failed anyway).
bool WaitFor(const Child& c, const std::function<bool()>& seen) {
  for (int i = 0; i < 6000; ++i) {
    if (seen()) return true;
    int status = 0;
    if (waitpid(c.pid, &status, WNOHANG) == c.pid) return seen();
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return false;
}

// The staging directory of `dir/run` that holds `file`, if any.
std::optional<fs::path> StagedFile(const fs::path& dir, const std::string& file) {
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().filename().string().rfind(".run.partial-", 0) == 0 && fs::exists(e.path() / file))
      return e.path() / file;
  return std::nullopt;
}

// intman-fleet on `config`, once it listens.
Child StartFleet(const fs::path& dir, const fs::path& config) {
  Child fleet = Start(std::string(INTMAN_FLEET_EXE) + " --lab-config " + config.string() +
                          " --duration 120 --mocap-noise 0.001",
                      dir, "fleet");
  EXPECT_TRUE(WaitFor(fleet, [&] { return Slurp(fleet.out).find('\n') != std::string::npos; }))
      << Slurp(fleet.err);
  return fleet;
}

// intman-fleet's last line, once SIGINT has ended it: every robot as the PC left it.
nlohmann::json StopFleet(const Child& fleet) {
  kill(fleet.pid, SIGINT);
  EXPECT_EQ(Wait(fleet), 0) << Slurp(fleet.err);
  std::istringstream lines(Slurp(fleet.out));
  std::string line, last;
  while (std::getline(lines, line))
    if (!line.empty()) last = line;
  return nlohmann::json::parse(last);
}

std::string LabRun(const fs::path& config, const std::string& extra) {
  return IntmanExe() + " run --scenario lab --backend lab --lab-config " + config.string() +
         " --duration 60 --warmup 0 --quiet " + extra;
}

// `j` without what the wall clock measured, at any depth.
void DropMeasured(nlohmann::json& j) {
  if (!j.is_object()) return;
  for (const char* key : {"backend_detail", "backend_time_s", "backend_us_per_robot_step",
                          "max_step_lateness_s", "solve_time_s", "step_lateness_s", "wall_time_s"})
    j.erase(key);
  for (auto& [key, value] : j.items()) DropMeasured(value);
}

// summary.json without what the wall clock measured.
nlohmann::json Decisions(const fs::path& file) {
  nlohmann::json j = nlohmann::json::parse(Slurp(file));
  DropMeasured(j);
  return j;
}

TEST(LabInterrupt, ARunInterruptedStopsEveryRobotThenWritesItsRecordAndItsReplayEndsThere) {
  const fs::path dir = FreshTempDir("run");
  const fs::path config = dir / "lab.toml";
  std::ofstream(config) << RealtimeConfig(FreePorts(9), 8);
  const Child fleet = StartFleet(dir, config);
  const Child run = Start(LabRun(config, "--out run"), dir, "intman");
  // Under way: the first entry granted.
  ASSERT_TRUE(WaitFor(run, [&] {
    const auto log = StagedFile(dir, "lab_log.jsonl");
    return log && Slurp(*log).find("\"event\":\"grant\"") != std::string::npos;
  })) << Slurp(run.err);
  kill(run.pid, SIGINT);
  EXPECT_EQ(Wait(run), 130) << Slurp(run.err);
  const nlohmann::json robots = StopFleet(fleet)["robots"];

  // Every robot was told to hold by the run (not stopped by its own watchdog alone).
  ASSERT_EQ(robots.size(), 8u) << robots;
  for (const auto& r : robots) EXPECT_TRUE(r["holding"].get<bool>()) << r;
  const std::string err = Slurp(run.err);
  EXPECT_NE(err.find("intman: interrupted (signal 2) at t = "), std::string::npos) << err;
  EXPECT_NE(err.find("every robot was stopped; the run up to there is written to " +
                     (dir / "run").string()),
            std::string::npos)
      << err;
  // The record: outputs, logs and session, the summary saying why it ended early.
  const fs::path out = dir / "run";
  for (const char* file : {"summary.json", "robots.csv", "trajectories.csv", "lab_log.jsonl",
                           "world_poses.csv", "lab_session.jsonl.gz"})
    EXPECT_TRUE(fs::exists(out / file)) << file;
  EXPECT_EQ(Decisions(out / "summary.json")["ended_early"], "interrupted (signal 2)");
  // lab_log.jsonl: the start-up's datagrams, the early end, then the stop of every robot.
  const std::string log = Slurp(out / "lab_log.jsonl");
  const size_t ended = log.find("\"event\":\"ended_early\"");
  ASSERT_NE(ended, std::string::npos);
  for (int id = 1; id <= 8; ++id) {
    SCOPED_TRACE(id);
    const std::string to = "\"to\":" + std::to_string(id) + ",";
    EXPECT_NE(log.find(to), std::string::npos);
    std::regex connect(to + "\"hex\":\"[0-9a-f]+\",\"stage\":\"connect\"");
    std::regex shutdown(to + "\"hex\":\"[0-9a-f]+\",\"stage\":\"shutdown\"");
    EXPECT_TRUE(std::regex_search(log.substr(0, ended), connect));
    const std::string after = log.substr(ended);
    EXPECT_EQ(std::distance(std::sregex_iterator(after.begin(), after.end(), shutdown),
                            std::sregex_iterator()),
              3);
  }

  // The replay of the session ends at the same step, with the same outputs.
  const auto replay =
      RunCommand(LabRun(config, "--out " + (dir / "replay").string() + " --replay-session " +
                                    (out / "lab_session.jsonl.gz").string()));
  EXPECT_EQ(replay.exit_code, 0) << replay.output;
  EXPECT_NE(replay.output.find("the session ended early at t = "), std::string::npos)
      << replay.output;
  for (const char* file : {"robots.csv", "trajectories.csv", "collisions.csv", "world_poses.csv",
                           "lab_log.jsonl", "lab_visits.csv", "lab_robots.csv"})
    EXPECT_TRUE(Slurp(out / file) == Slurp(dir / "replay" / file)) << file;
  EXPECT_EQ(Decisions(out / "summary.json"), Decisions(dir / "replay" / "summary.json"));
}

// The outputs of an interrupted run that cannot be written (here its
// summary.json, where a directory stands): the robots stopped, the record
// (session and logs) kept beside the target, the error line naming where.
TEST(LabInterrupt, ARunWhoseOutputsCannotBeWrittenKeepsItsRecordAndSaysWhere) {
  const fs::path dir = FreshTempDir("unwritable");
  const fs::path config = dir / "lab.toml";
  std::ofstream(config) << RealtimeConfig(FreePorts(9), 8);
  const Child fleet = StartFleet(dir, config);
  const Child run = Start(LabRun(config, "--out run"), dir, "intman");
  std::optional<fs::path> log;
  ASSERT_TRUE(WaitFor(run, [&] {
    log = StagedFile(dir, "lab_log.jsonl");
    return log && Slurp(*log).find("\"event\":\"grant\"") != std::string::npos;
  })) << Slurp(run.err);
  fs::create_directory(log->parent_path() / "summary.json");
  kill(run.pid, SIGINT);
  EXPECT_EQ(Wait(run), 1) << Slurp(run.err);
  const nlohmann::json robots = StopFleet(fleet)["robots"];
  ASSERT_EQ(robots.size(), 8u) << robots;
  for (const auto& r : robots) EXPECT_TRUE(r["holding"].get<bool>()) << r;
  EXPECT_FALSE(fs::exists(dir / "run"));
  std::optional<fs::path> kept;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string name = e.path().filename().string();
    EXPECT_EQ(name.find(".partial-"), std::string::npos) << name << " is left";
    if (name.starts_with("run.failed-")) kept = e.path();
  }
  ASSERT_TRUE(kept) << Slurp(run.err);
  for (const char* file : {"lab_session.jsonl.gz", "lab_log.jsonl", "world_poses.csv"})
    EXPECT_TRUE(fs::exists(*kept / file)) << file;
  EXPECT_NE(Slurp(*kept / "lab_log.jsonl").find("\"stage\":\"shutdown\""), std::string::npos);
  const std::string err = Slurp(run.err);
  EXPECT_NE(err.find("summary.json: cannot write; what the run recorded is kept in " +
                     kept->string() + "\n"),
            std::string::npos)
      << err;
}

TEST(LabInterrupt, AnInterruptWhileTheLabConnectsStopsEveryRobotAndWritesNothing) {
  const fs::path dir = FreshTempDir("connect");
  const std::vector<int> ports = FreePorts(9);
  // intman-fleet emulates seven robots; the run waits for an eighth that never answers.
  std::ofstream(dir / "fleet.toml") << RealtimeConfig(ports, 7);
  std::ofstream(dir / "lab.toml") << RealtimeConfig(ports, 8);
  const Child fleet = StartFleet(dir, dir / "fleet.toml");
  const Child run = Start(LabRun(dir / "lab.toml", "--out run"), dir, "intman");
  // Connecting: the session is opened just before the first ping.
  ASSERT_TRUE(WaitFor(run, [&] { return StagedFile(dir, "lab_session.jsonl.gz").has_value(); }))
      << Slurp(run.err);
  kill(run.pid, SIGINT);
  EXPECT_EQ(Wait(run), 130) << Slurp(run.err);
  const nlohmann::json robots = StopFleet(fleet)["robots"];
  ASSERT_EQ(robots.size(), 7u) << robots;
  for (const auto& r : robots) EXPECT_TRUE(r["holding"].get<bool>()) << r;
  const std::string err = Slurp(run.err);
  EXPECT_EQ(err, "intman: interrupted (signal 2): " + (dir / "run").string() +
                     " is not written (an earlier run there is kept)\n");
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string name = e.path().filename().string();
    EXPECT_TRUE(name.ends_with(".toml") || name.ends_with(".out") || name.ends_with(".err"))
        << name << " is left";
  }
}

// The operator's e-stop (SIGUSR1) while the lab connects: its handler is
// there before the world starts, so it neither kills intman (leaving the
// staging directory and the robots unstopped) nor ends the start-up; this
// one ends as a start-up whose robot does not answer does, every robot
// stopped and nothing written.
TEST(LabInterrupt, AnEStopWhileTheLabConnectsNeitherKillsTheRunNorLeavesItsStagingDirectory) {
  const fs::path dir = FreshTempDir("estop");
  const std::vector<int> ports = FreePorts(9);
  std::ofstream(dir / "fleet.toml") << RealtimeConfig(ports, 7);
  std::ofstream(dir / "lab.toml") << RealtimeConfig(ports, 8);
  const Child fleet = StartFleet(dir, dir / "fleet.toml");
  const Child run = Start(LabRun(dir / "lab.toml", "--out run"), dir, "intman");
  ASSERT_TRUE(WaitFor(run, [&] { return StagedFile(dir, "lab_session.jsonl.gz").has_value(); }))
      << Slurp(run.err);
  kill(run.pid, SIGUSR1);
  EXPECT_EQ(Wait(run), 1) << "killed by the e-stop's signal, or " << Slurp(run.err);
  StopFleet(fleet);
  EXPECT_NE(Slurp(run.err).find("lab: robot 8 does not answer on its link"), std::string::npos)
      << Slurp(run.err);
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string name = e.path().filename().string();
    EXPECT_TRUE(name.ends_with(".toml") || name.ends_with(".out") || name.ends_with(".err"))
        << name << " is left";
  }
}

}  // namespace
}  // namespace intman
