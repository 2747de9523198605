// `intman run --backend lab` against bad input (issue 31): one line "intman:
// error: ...", exit status 2, nothing written, for every key of a lab
// configuration the rules apply to. Rule 8: robots placed on each other (the
// same spot, closer than a robot's length, round a ring corner, with the
// scenario's footprint); rule 1: tiny and huge values that hung the emulator
// or let no robot in; rule 3: what the configuration, the scenario or the
// session's header alone says cannot work is refused before the run starts,
// not at run time with exit 1.
#include <gtest/gtest.h>
#include <zlib.h>

#include <map>
#include <string>
#include <vector>

#include "bad_input.hpp"
#include "run_helpers.hpp"

namespace {

namespace fs = std::filesystem;
using intman::testing::BadInputCase;
using intman::testing::ExpectCleanRefusals;
using intman::testing::FreshTempDir;
using intman::testing::IntmanExe;
using intman::testing::RunCommand;
using intman::testing::Slurp;
using intman::testing::SourceDir;

std::string Lab(const std::string& file) { return Slurp(SourceDir() / "lab" / file); }

// `text` with `from` replaced by `to` (the first time).
std::string With(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

// A short lab run of the configuration `config` (written as lab.toml) that
// must be refused; `options` replace the scenario's.
BadInputCase LabRun(const std::string& config, const std::string& expect,
                    const std::string& options = "--scenario lab") {
  return {IntmanExe() + " run --backend lab --lab-config lab.toml " + options +
              " --duration 5 --warmup 0 --quiet --out run",
          expect,
          {{"lab.toml", config}},
          2,
          20.0};
}

// emulator.toml with `text` added to its [emulator] table.
std::string Emulator(const std::string& text) {
  return With(Lab("emulator.toml"), "[emulator]\n", "[emulator]\n" + text + "\n");
}

// Two robots waiting for lane 1, `a` and `b` before its entry.
std::string TwoRobots(const std::string& a, const std::string& b) {
  return "[emulator]\n[[robot]]\nid = 1\nnext_lane = 1\nbefore_entry_m = " + a +
         "\n[[robot]]\nid = 2\nnext_lane = 1\nbefore_entry_m = " + b + "\n";
}

TEST(LabBadInput, Rule8RobotsPlacedOnEachOtherAreRefused) {
  const std::string on_robot_1 = "robot 2: before_entry_m: ";
  ExpectCleanRefusals(
      "intman",
      {
          // The issue's: two robots at 0.95 m on lane 1 of lab/emulator.toml.
          LabRun(With(Lab("emulator.toml"), "before_entry_m = 2.15", "before_entry_m = 0.95"),
                 "robot 2: before_entry_m: 0.95 m before the entry of lane 1 puts it on robot 1 "
                 "(0.95 m before the entry of lane 1): 0.1 m x 0.097 m robots overlap there"),
          // Closer than a robot's length on one leg.
          LabRun(TwoRobots("0.95", "1.0"),
                 "robot 2: before_entry_m: 1 m before the entry of lane "
                 "1 puts it on robot 1"),
          // 0.15 m apart along the ring, more than a length, but round its
          // north-east corner, where the posed footprints meet.
          LabRun(TwoRobots("2.15", "2.3"),
                 "robot 2: before_entry_m: 2.3 m before the entry of "
                 "lane 1 puts it on robot 1 (2.15 m"),
          // The real lab (no emulator) is checked the same.
          LabRun(With(Lab("realtime.toml"), "before_entry_m = 2.15", "before_entry_m = 0.95"),
                 "robot 2: before_entry_m: 0.95 m before the entry of lane 1 puts it on robot 1"),
          // The scenario's footprint on its network's ring: 0.75 m robots of
          // lanes 1 and 2 on the warehouse's.
          LabRun(With(Lab("emulator.toml"), "[emulator]\n",
                      "[mocap]\nbody_to_front_m = 0.375\n[emulator]\n"),
                 "robot 3: before_entry_m: 0.95 m before the entry of lane 2 puts it on robot 1 "
                 "(0.95 m before the entry of lane 1): 0.75 m x 0.69 m robots overlap there",
                 "--scenario default"),
      });
}

TEST(LabBadInput, Rule1TinyAndHugeValuesAreRefusedBeforeTheRun) {
  ExpectCleanRefusals(
      "intman",
      {
          // The emulator's clock never moved on: the run hung.
          LabRun(Emulator("step_s = 1e-300"),
                 "emulator.step_s: 1e-300 is out of range [0.001, "
                 "0.05]"),
          LabRun(Emulator("step_s = 0.5"), "emulator.step_s: 0.5 is out of range [0.001, 0.05]"),
          // No robot ever got in (exit 0 with "robots 0").
          LabRun(With(Lab("emulator.toml"), "provisional_s = 0.1", "provisional_s = 10"),
                 "precompute.provisional_s + precompute.link_delay_s = 10 s must be shorter than "
                 "coordination_period_s = 3 s"),
          LabRun(With(Lab("emulator.toml"), "coordinated_per_robot_s = 0.2",
                      "coordinated_per_robot_s = 10"),
                 "precompute.max_provisional_robots x precompute.coordinated_per_robot_s + "
                 "precompute.link_delay_s = 40 s must be shorter"),
          LabRun(Lab("emulator.toml") + "[safety]\nsetpoint_horizon_s = 1e-9\n",
                 "safety.setpoint_horizon_s: 1e-09 is out of range [0.05, 10]"),
          LabRun(Lab("emulator.toml") + "[safety]\nsetpoint_horizon_s = 60\n",
                 "safety.setpoint_horizon_s: 60 is out of range [0.05, 10]"),
          LabRun(Lab("emulator.toml") + "[safety]\nlink_timeout_s = 0.01\n",
                 "safety.link_timeout_s: 0.01 is out of range [0.1, 60]"),
          LabRun(With(Lab("realtime.toml"), "[mocap]\n", "[mocap]\noffset_m = [1e308, 0]\n"),
                 "mocap.offset_m: 1e+308 is out of range [-1000, 1000] m"),
          LabRun(With(Lab("realtime.toml"), "[mocap]\n", "[mocap]\noffset_m = [nan, 0]\n"),
                 "mocap.offset_m: nan is out of range"),
      });
}

// A session of 5 s of lab/emulator.toml, recorded here.
std::string FiveSecondSession() {
  const fs::path dir = FreshTempDir("session");
  const auto r = RunCommand(IntmanExe() + " run --scenario lab --backend lab --lab-config " +
                            (SourceDir() / "lab" / "emulator.toml").string() +
                            " --duration 5 --warmup 0 --quiet --out " + (dir / "run").string());
  EXPECT_EQ(r.exit_code, 0) << r.output;
  return Slurp(dir / "run" / "lab_session.jsonl.gz");
}

TEST(LabBadInput, Rule3WhatTheConfigurationScenarioOrSessionSaysCannotWorkIsRefusedUpFront) {
  const std::string session = FiveSecondSession();
  ASSERT_FALSE(session.empty());
  const std::string emulator = (SourceDir() / "lab" / "emulator.toml").string();
  const auto replay = [&](const std::string& duration) -> BadInputCase {
    return {IntmanExe() + " run --scenario lab --backend lab --lab-config " + emulator +
                " --duration " + duration +
                " --warmup 0 --quiet --out replay --replay-session "
                "s/lab_session.jsonl.gz",
            "s/lab_session.jsonl.gz: a session of duration_s 5.0, this run has " + duration +
                ".0 (give the session's --duration)",
            {{"s/lab_session.jsonl.gz", session}},
            2,
            20.0};
  };
  ExpectCleanRefusals(
      "intman",
      {
          // The issue's: the session's length, longer and shorter.
          replay("10"),
          replay("3"),
          // The issue's: --scenario default's 0.75 m robots on the emulator,
          // whose rigid bodies are at their centres.
          LabRun(Lab("emulator.toml"),
                 "lab.toml: mocap.body_to_front_m: 0.05 m, but the fleet emulator carries each "
                 "rigid body at its robot's centre, 0.375 m behind the front of the scenario's "
                 "0.75 m robots",
                 "--scenario default"),
          // The emulator streams the network's frame.
          LabRun(Lab("emulator.toml") + "[mocap]\nyaw_deg = 90\n", "mocap.yaw_deg: 90"),
          LabRun(Lab("emulator.toml") + "[mocap]\nz_up = false\n", "mocap.z_up: false"),
          LabRun(Lab("emulator.toml") + "[mocap]\noffset_m = [0.5, 0]\n", "mocap.offset_m"),
          LabRun(With(Lab("emulator.toml"), "id = 1\n", "id = 1\nrigid_body = 9\n"),
                 "robot[0].rigid_body: 9 with [emulator]"),
          // Robots entering faster than they may cross, or unable to follow.
          LabRun(Lab("emulator.toml") + "[ring]\nspeed_mps = 0.26\n",
                 "ring.speed_mps: 0.26 m/s is faster than vmax_mps = 0.25 m/s"),
          LabRun(Emulator("saturation_mps = 0.2"),
                 "emulator.saturation_mps: 0.2 m/s is slower than vmax_mps = 0.25 m/s"),
          LabRun(With(Lab("emulator.toml"), "vmax_mps = 0.25", "vmax_mps = 0.5") +
                     "[ring]\nspeed_mps = 0.5\n",
                 "vmax_mps: 0.5 m/s is faster than the emulated robots' firmware goes (0.4 m/s"),
          // Addresses the real lab cannot reach, found at load, not on connecting.
          LabRun(With(Lab("realtime.toml"), "server = \"127.0.0.1\"", "server = \"mocap\""),
                 "mocap.server: expected an IPv4 address, got 'mocap'"),
          LabRun(With(Lab("realtime.toml"), "127.0.0.1:19802", "127.0.0.1:19801"),
                 "robot 2: address: 127.0.0.1:19801 is robot 1's"),
          LabRun(With(Lab("realtime.toml"), "127.0.0.1:19802", "127.0.0.1:19800"),
                 "robot 2: address: 127.0.0.1:19800 is the mocap's"),
          LabRun(With(Lab("realtime.toml"), "127.0.0.1:19802", "127.0.0.1:0"),
                 "robot 2: address: expected IPV4:PORT, got '127.0.0.1:0'"),
      });
}

// The lines of a gzip file.
std::vector<std::string> Lines(const fs::path& file) {
  std::vector<std::string> lines;
  gzFile in = gzopen(file.c_str(), "rb");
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

TEST(LabBadInput, ASessionRecordedBeforeItsLengthWasKeptStillReplays) {
  const fs::path dir = FreshTempDir("old");
  const std::string run = IntmanExe() + " run --scenario lab --backend lab --lab-config " +
                          (SourceDir() / "lab" / "emulator.toml").string() +
                          " --duration 5 --warmup 0 --quiet ";
  const auto r = RunCommand(run + "--out " + (dir / "run").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::vector<std::string> lines = Lines(dir / "run" / "lab_session.jsonl.gz");
  ASSERT_FALSE(lines.empty());
  for (const char* key : {",\"duration_s\":5.0", ",\"drain_limit_s\":600.0"}) {
    const auto at = lines[0].find(key);
    ASSERT_NE(at, std::string::npos) << key << " in " << lines[0];
    lines[0].erase(at, std::string(key).size());
  }
  {
    gzFile out = gzopen((dir / "old.jsonl.gz").c_str(), "wb");
    for (std::string l : lines) {
      l += '\n';
      gzwrite(out, l.data(), static_cast<unsigned>(l.size()));
    }
    gzclose(out);
  }
  const auto replay = RunCommand(run + "--out " + (dir / "replay").string() + " --replay-session " +
                                 (dir / "old.jsonl.gz").string());
  EXPECT_EQ(replay.exit_code, 0) << replay.output;
  EXPECT_TRUE(Slurp(dir / "run" / "lab_log.jsonl") == Slurp(dir / "replay" / "lab_log.jsonl"));
}

}  // namespace
