// A lab session, recorded by `intman run --backend lab`, played back through
// the backend and the controller (`--replay-session`): the replay takes every
// decision the session took, and stops with the file's line where it does not.
#include <gtest/gtest.h>
#include <zlib.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "lab/lab_session.hpp"
#include "run_helpers.hpp"

namespace intman {
namespace {

using testing::FreshTempDir;
using testing::IntmanExe;
using testing::RunCommand;
using testing::Slurp;
using testing::SourceDir;

std::string LabRun(const std::string& config, const std::string& extra) {
  return IntmanExe() + " run --scenario lab --backend lab --lab-config " +
         (SourceDir() / "lab" / config).string() + " --duration 120 --warmup 0 --quiet " + extra;
}

std::vector<std::string> GzLines(const std::filesystem::path& file) {
  gzFile in = gzopen(file.c_str(), "rb");
  EXPECT_NE(in, nullptr) << file;
  std::vector<std::string> lines;
  std::string line;
  char buffer[1 << 16];
  while (in && gzgets(in, buffer, sizeof(buffer))) {
    line += buffer;
    if (line.back() == '\n') {
      line.pop_back();
      lines.push_back(line);
      line.clear();
    }
  }
  if (in) gzclose(in);
  return lines;
}

void WriteLines(const std::filesystem::path& file, const std::vector<std::string>& lines) {
  std::ofstream out(file);
  for (const std::string& l : lines) out << l << '\n';
}

// What the wall clock measured: the one thing a replay does not give back.
const std::set<std::string> kMeasured = {
    "backend_detail",      "backend_time_s", "backend_us_per_robot_step",
    "max_step_lateness_s", "solve_time_s",   "step_lateness_s",
    "wall_time_s"};

void ExpectSameDecisions(const nlohmann::json& a, const nlohmann::json& b, const std::string& at) {
  if (a.is_object() && b.is_object()) {
    for (const auto& [key, value] : a.items()) {
      if (kMeasured.count(key)) continue;
      ASSERT_TRUE(b.contains(key)) << at << "." << key;
      ExpectSameDecisions(value, b[key], at + "." + key);
    }
    return;
  }
  EXPECT_EQ(a, b) << at;
}

// phases.csv without its two timing columns (precedence_s, solve_s).
std::string PhasesWithoutTimes(const std::filesystem::path& file) {
  std::istringstream in(Slurp(file));
  std::string line, out;
  while (std::getline(in, line)) {
    std::vector<std::string> cells;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) cells.push_back(cell);
    for (size_t i = 0; i < cells.size(); ++i)
      if (i != 5 && i != 6) out += cells[i] + ",";
    out += "\n";
  }
  return out;
}

// Each test records its own session, in its own scratch directory (ctest
// runs the tests in parallel processes).
class LabSession : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = FreshTempDir("lab_session");
    // The lossy links: datagrams lost and delayed at random, the emulator's
    // seed in the configuration; the learnt lab policy orders the crossings.
    const auto r = RunCommand(
        LabRun("emulator-lossy.toml", "--policy cml --out " + (dir_ / "session").string()));
    ASSERT_EQ(r.exit_code, 0) << r.output;
    session_ = dir_ / "session" / "lab_session.jsonl.gz";
    ASSERT_TRUE(std::filesystem::exists(session_));
  }
  std::filesystem::path dir_, session_;
};

TEST_F(LabSession, AReplayTakesEveryDecisionOfTheSessionAgain) {
  const auto replay = dir_ / "replay";
  const auto r =
      RunCommand(LabRun("emulator-lossy.toml", "--policy cml --out " + replay.string() +
                                                   " --replay-session " + session_.string()));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto session = dir_ / "session";
  // Every datagram to and from the robots and every decision (grants,
  // refusals, routes, faults), every mocap pose, every plan followed.
  for (const char* file : {"lab_log.jsonl", "world_poses.csv", "trajectories.csv", "robots.csv",
                           "lab_visits.csv", "lab_robots.csv", "collisions.csv"}) {
    const std::string recorded = Slurp(session / file);
    EXPECT_FALSE(recorded.empty()) << file;
    EXPECT_TRUE(recorded == Slurp(replay / file)) << file << " differs in the replay";
  }
  EXPECT_EQ(PhasesWithoutTimes(session / "phases.csv"), PhasesWithoutTimes(replay / "phases.csv"));
  ExpectSameDecisions(nlohmann::json::parse(Slurp(session / "summary.json")),
                      nlohmann::json::parse(Slurp(replay / "summary.json")), "summary");
  EXPECT_NE(Slurp(replay / "summary.json").find("replay of fleet emulator"), std::string::npos);
  EXPECT_FALSE(std::filesystem::exists(replay / "lab_session.jsonl.gz"));
  // The session holds the robots' traffic both ways and the mocap's frames.
  const std::vector<std::string> lines = GzLines(session_);
  ASSERT_GT(lines.size(), 1000u);
  int sends = 0, frames = 0;
  for (const std::string& l : lines) {
    sends += l.starts_with("{\"send\":") ? 1 : 0;
    frames += l.starts_with("{\"frames\":[\"") ? 1 : 0;
  }
  EXPECT_GT(sends, 1000);
  EXPECT_GT(frames, 1000);
  // Every datagram of lab_log.jsonl is in the session, in order (the session
  // also has those of connecting, before the log opens, and of shutting down).
  std::vector<std::string> logged, recorded;
  std::istringstream log(Slurp(session / "lab_log.jsonl"));
  for (std::string l; std::getline(log, l);) {
    const auto j = nlohmann::json::parse(l);
    if (j.contains("to"))
      logged.push_back("to " + j["to"].dump() + " " + j["hex"].get<std::string>());
    if (j.contains("from"))
      logged.push_back("from " + j["from"].dump() + " " + j["hex"].get<std::string>());
  }
  for (const std::string& l : lines) {
    if (!l.starts_with("{\"send\":") && !l.starts_with("{\"recv\":")) continue;
    const auto j = nlohmann::json::parse(l);
    if (j.contains("send"))
      recorded.push_back("to " + j["send"].dump() + " " + j["hex"].get<std::string>());
    else
      for (const auto& d : j["recv"])
        recorded.push_back("from " + d[0].dump() + " " + d[1].get<std::string>());
  }
  size_t found = 0;
  for (const std::string& r : recorded)
    if (found < logged.size() && r == logged[found]) ++found;
  EXPECT_EQ(found, logged.size()) << "a datagram of lab_log.jsonl is not in the session";
  const lab::SessionStats stats = lab::ScanSession(session_);
  EXPECT_EQ(stats.datagrams_to_robots + stats.datagrams_from_robots,
            static_cast<long>(recorded.size()));
  EXPECT_EQ(stats.events + 1, static_cast<long>(lines.size()));
  EXPECT_EQ(stats.transport, "fleet emulator, lock step");
  EXPECT_GT(stats.mocap_frames, 5 * 2400);  // 120 s at 0.05 s steps, 100+ Hz
  EXPECT_FALSE(stats.estop);
}

TEST(LabSessionFile, TheFuzzersSeedIsASessionExcerptThatReadsToItsEnd) {
  const lab::SessionStats s =
      lab::ScanSession(SourceDir() / "tests" / "data" / "lab" / "session-excerpt.jsonl");
  EXPECT_EQ(s.events, 41);
  EXPECT_GT(s.mocap_frames, 0);
  EXPECT_GT(s.datagrams_to_robots, 0);
  EXPECT_GT(s.datagrams_from_robots, 0);
}

TEST_F(LabSession, TheMocapFramesOfASessionReplayAsJsonLines) {
  const auto r = RunCommand(IntmanExe() + " mocap dump --session " + session_.string());
  ASSERT_EQ(r.exit_code, 0) << r.output.substr(0, 500);
  std::istringstream in(r.output);
  long n = 0;
  double last_t = -1.0;
  std::string summary;
  for (std::string line; std::getline(in, line);) {
    if (!line.starts_with("{")) {  // stderr: the count
      summary = line;
      continue;
    }
    ++n;
    const auto j = nlohmann::json::parse(line);
    ASSERT_EQ(j["type"], "frame") << line.substr(0, 200);
    ASSERT_EQ(j["rigid_bodies"].size(), 8u);  // the eight robots
    EXPECT_GE(j["session_time_s"].get<double>(), last_t);
    last_t = j["session_time_s"];
  }
  EXPECT_EQ(n, lab::ScanSession(session_).mocap_frames);
  EXPECT_EQ(summary, session_.string() + ": " + std::to_string(n) + " frames of data");
  EXPECT_GT(last_t, 119.0);
}

TEST_F(LabSession, AReplayStopsAtTheLineWhereTheRunSendsOtherwise) {
  std::vector<std::string> lines = GzLines(session_);
  // One datagram to a robot, half-way through, changed by one bit: the run
  // sends the one it computed, which the replay finds different there.
  size_t changed = lines.size() / 2;
  while (!lines[changed].starts_with("{\"send\":")) ++changed;
  nlohmann::json event = nlohmann::json::parse(lines[changed]);
  std::string hex = event["hex"];
  hex[hex.size() / 2] = hex[hex.size() / 2] == '0' ? '1' : '0';
  event["hex"] = hex;
  lines[changed] = event.dump();
  const auto tampered = dir_ / "tampered.jsonl";  // a plain file is read as well
  WriteLines(tampered, lines);
  const auto out = dir_ / "tampered-replay";
  const auto r =
      RunCommand(LabRun("emulator-lossy.toml", "--policy cml --out " + out.string() +
                                                   " --replay-session " + tampered.string()));
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("replay " + tampered.string() + ":" + std::to_string(changed + 1) +
                          ": the run left the session: the run sends robot"),
            std::string::npos)
      << r.output;
  EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;
  EXPECT_FALSE(std::filesystem::exists(out));

  // A session cut short: the run goes on where the session has ended.
  lines.resize(changed);
  WriteLines(tampered, lines);
  const auto cut =
      RunCommand(LabRun("emulator-lossy.toml", "--policy cml --out " + out.string() +
                                                   " --replay-session " + tampered.string()));
  EXPECT_EQ(cut.exit_code, 1) << cut.output;
  EXPECT_NE(cut.output.find("the session has ended, the run goes on"), std::string::npos)
      << cut.output;
  EXPECT_FALSE(std::filesystem::exists(out));
}

TEST_F(LabSession, ASessionOfOtherSettingsOrABadFileIsRefusedInOneLine) {
  struct Case {
    std::string config, options, expect;
    int exit_code = 2;
  };
  const std::string s = session_.string();
  const auto bad = dir_ / "bad.jsonl";
  const auto cut_gz = dir_ / "cut.jsonl.gz";
  {
    const std::string gz = Slurp(session_);
    std::ofstream(cut_gz, std::ios::binary) << gz.substr(0, gz.size() / 2);
  }
  const std::vector<std::string> lines = GzLines(session_);
  auto with_header = [&](const std::string& header) {
    std::vector<std::string> l = lines;
    l[0] = header;
    WriteLines(bad, l);
  };
  const std::vector<std::pair<std::function<void()>, Case>> cases = {
      {[] {},
       {"emulator-lossy.toml", "--policy fcfs --replay-session " + s,
        s + ": a session of policy \"cml\", this run has \"fcfs\""}},
      {[] {},
       {"emulator-lossy.toml", "--policy cml --seed 2 --replay-session " + s,
        s + ": a session of seed 1, this run has 2"}},
      {[] {},
       {"emulator.toml", "--policy cml --replay-session " + s,
        s + ": a session of another lab configuration"}},
      {[] {},
       {"emulator-lossy.toml", "--policy cml --replay-session " + (dir_ / "none").string(),
        (dir_ / "none").string() + ": cannot open"}},
      {[&] { WriteLines(bad, {}); },
       {"emulator-lossy.toml", "--policy cml --replay-session " + bad.string(),
        bad.string() + ": empty (not a lab session)"}},
      {[&] { with_header("{\"format\":\"something\"}"); },
       {"emulator-lossy.toml", "--policy cml --replay-session " + bad.string(),
        bad.string() + ": not a lab session (format is not 'intman-lab-session')"}},
      {[&] { with_header(R"({"format":"intman-lab-session","version":2})"); },
       {"emulator-lossy.toml", "--policy cml --replay-session " + bad.string(),
        bad.string() + ": session format version 2, this program reads 1"}},
      {[] {},
       {"emulator-lossy.toml", "--policy cml --replay-session " + cut_gz.string(),
        cut_gz.string() + ": truncated or corrupted"}},
      {[&] {
         std::vector<std::string> l = lines;
         l[l.size() / 3] = R"({"frames":["07000100"]})";
         WriteLines(bad, l);
       },
       {"emulator-lossy.toml", "--policy cml --replay-session " + bad.string(),
        bad.string() + ":" + std::to_string(lines.size() / 3 + 1) + ": frames: "}},
      {[&] {
         std::vector<std::string> l = lines;
         l[l.size() / 4] = R"({"jump":1})";
         WriteLines(bad, l);
       },
       {"emulator-lossy.toml", "--policy cml --replay-session " + bad.string(),
        bad.string() + ":" + std::to_string(lines.size() / 4 + 1) + ": an event of no known kind"}},
      {[&] {  // found by tools/fuzz.sh: a float id once reached an int cast
         std::vector<std::string> l = lines;
         l[l.size() / 5] = R"({"send":1.1e22,"hex":"00"})";
         WriteLines(bad, l);
       },
       {"emulator-lossy.toml", "--policy cml --replay-session " + bad.string(),
        bad.string() + ":" + std::to_string(lines.size() / 5 + 1) +
            ": expected a robot id (an integer from 0 to 255)"}},
  };
  const auto out = dir_ / "refused";
  for (const auto& [prepare, c] : cases) {
    prepare();
    const auto r = RunCommand(LabRun(c.config, c.options + " --out " + out.string()));
    EXPECT_EQ(r.exit_code, c.exit_code) << c.options << "\n" << r.output;
    EXPECT_NE(r.output.find(c.expect), std::string::npos) << c.options << "\n" << r.output;
    EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;
    EXPECT_FALSE(std::filesystem::exists(out)) << c.options;
  }
  // The replay would replace the run it replays, and its session with it.
  const auto onto_itself =
      RunCommand(LabRun("emulator-lossy.toml", "--policy cml --replay-session " + s + " --out " +
                                                   (dir_ / "session").string()));
  EXPECT_EQ(onto_itself.exit_code, 2) << onto_itself.output;
  EXPECT_NE(onto_itself.output.find("holds the session to replay"), std::string::npos)
      << onto_itself.output;
  EXPECT_TRUE(std::filesystem::exists(session_));
  const auto kinematic = RunCommand(IntmanExe() +
                                    " run --scenario lab --backend kinematic --quiet "
                                    "--replay-session " +
                                    s + " --out " + out.string());
  EXPECT_EQ(kinematic.exit_code, 2) << kinematic.output;
  EXPECT_NE(kinematic.output.find("--replay-session: only with --backend lab"), std::string::npos)
      << kinematic.output;
}

}  // namespace
}  // namespace intman
