// `intman render` against bad input (issue 31), each rule as one table over
// every option (and the run directory's files) it applies to: one line
// "intman: error: ...", exit status 2, nothing written, the user's files byte
// for byte the same, and no "internal error" (rule 2); huge values refused at
// once (rule 1); every option checked before a file or directory is made
// (rule 3); an existing output kept (rule 4).
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <sstream>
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

using Files = std::map<std::string, std::string>;

// A small kinematic run laid under "run/" of each scratch directory.
Files SmallRun() {
  const fs::path dir = FreshTempDir("run") / "run";
  const auto r = RunCommand(fmt::format(
      "{} run --backend kinematic --scenario sim-2 --duration 20 --warmup 0 --quiet --out {}",
      IntmanExe(), dir.string()));
  EXPECT_EQ(r.exit_code, 0) << r.output;
  Files files;
  for (const char* name :
       {"network.net.xml", "geometry.json", "robots.csv", "trajectories.csv", "summary.json"})
    files[std::string("run/") + name] = Slurp(dir / name);
  return files;
}

std::string Replaced(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return at == std::string::npos ? text : text.replace(at, from.size(), to);
}

// `files` with `file` changed by `edit`, or without it (`edit` empty).
Files With(Files files, const std::string& file,
           const std::function<std::string(std::string)>& edit) {
  if (edit)
    files[file] = edit(files[file]);
  else
    files.erase(file);
  return files;
}

// The CSV's line `n` (0: the header) with field `column` set to `value`.
std::function<std::string(std::string)> Field(int n, int column, const std::string& value) {
  return [=](std::string csv) {
    std::vector<std::string> lines;
    std::stringstream in(csv);
    for (std::string l; std::getline(in, l);) lines.push_back(l);
    std::vector<std::string> fields;
    std::stringstream row(lines.at(static_cast<size_t>(n)));
    for (std::string f; std::getline(row, f, ',');) fields.push_back(f);
    fields.at(static_cast<size_t>(column)) = value;
    std::string joined, out;
    for (size_t c = 0; c < fields.size(); ++c) joined += (c ? "," : "") + fields[c];
    lines[static_cast<size_t>(n)] = joined;
    for (const std::string& l : lines) out += l + "\n";
    return out;
  };
}

std::string Render(const std::string& args) {
  return IntmanExe() + " render run " + args + " --quiet";
}

// Refused at once: well within a second or two, whatever the value asks for.
constexpr double kQuick = 5.0;

TEST(RenderBadInput, Rule2NoInputReachesAnInternalError) {
  const Files run = SmallRun();
  std::vector<BadInputCase> table;
  auto add = [&](const std::string& args, const std::string& expect, const Files& files) {
    table.push_back({Render(args), expect, files, 2, kQuick});
  };
  // Every numeric option: not a number, not finite, negative, zero, huge.
  for (const char* option : {"--fps", "--speed", "--from", "--to"})
    for (const char* value : {"nan", "inf", "-1", "abc", "''"})
      add(fmt::format("-o v.mp4 {} {}", option, value), option, run);
  for (const char* value : {"0", "1e-9", "241"})
    add("-o v.mp4 --fps " + std::string(value), "--fps", run);
  for (const char* value : {"0", "1e-300", "1001"})
    add("-o v.mp4 --speed " + std::string(value), "--speed", run);
  add("-o v.mp4 --from 5 --to 5", "--from 5 --to 5", run);
  add("-o v.mp4 --from 1e6", "--from", run);
  add("-o v.mp4 --to 1e6", "--to", run);
  // --size: malformed, too small (the renderer's own minimum), odd, too large.
  for (const char* size : {"''", "12x", "0x0", "-640x480", "640x480x3", "99999999999x480",
                           "320x180", "641x480", "100000x100000"})
    add(std::string("-o v.mp4 --size ") + size, "--size", run);
  for (const char* size : {"639x480", "5000x900"})
    add(std::string("--space-time -o s.png --size ") + size, "--size", run);
  // Output names: no container, an image for a video, a video for a picture.
  for (const char* out : {"v", "v.png", "''", "nodir/v.mp4"})
    add(std::string("-o ") + out, "-o", run);
  for (const char* out : {"s.mp4", "nodir/s.png"})
    add(std::string("--space-time -o ") + out, "-o", run);
  add("-o v.mp4 --codec vp9", "--codec", run);
  // Video options that a picture would silently ignore.
  for (const char* option :
       {"--fps 5", "--speed 2", "--from 1", "--to 2", "--frames f", "--codec mpeg4"})
    add(std::string("--space-time -o s.png ") + option,
        std::string(option).substr(0, std::string(option).find(' ')), run);
  add("-o v.mp4 --frames v.mp4", "--frames", run);
  add("-o v.mp4 --frames no/such/f", "--frames", run);
  // The run directory: missing files, and fields no run writes.
  for (const char* file :
       {"network.net.xml", "geometry.json", "robots.csv", "trajectories.csv", "summary.json"})
    add("-o v.mp4", file, With(run, std::string("run/") + file, nullptr));
  const auto summary = [&](const std::string& from, const std::string& to) {
    return With(run, "run/summary.json", [=](std::string s) { return Replaced(s, from, to); });
  };
  // (Top-level keys: the effective scenario below repeats some of their names.)
  add("-o v.mp4", "sim_step_s", summary("\n  \"sim_step_s\": 0.1", "\n  \"sim_step_s\": 0"));
  add("-o v.mp4", "end_time_s", summary("\"end_time_s\": ", "\"end_time_s\": -"));
  // (The value becomes another key's: the JSON stays well-formed.)
  add("-o v.mp4", "end_time_s", summary("\"end_time_s\": ", "\"end_time_s\": 1e300, \"was\": "));
  add("-o v.mp4", "coordination_period_s",
      summary("\"coordination_period_s\": 6.0", "\"coordination_period_s\": -6"));
  const auto geometry = [&](const std::string& from, const std::string& to) {
    return With(run, "run/geometry.json", [=](std::string s) { return Replaced(s, from, to); });
  };
  add("-o v.mp4", "intersection_length",
      geometry("\"intersection_length\": 2.8", "\"intersection_length\": 0"));
  add("-o v.mp4", "approach_length",
      geometry("\"approach_length\": 7.0", "\"approach_length\": 1e300"));
  add("-o v.mp4", "width", geometry("\"width\": 0.7", "\"width\": -0.7"));
  add("-o v.mp4", "lane id", geometry("\"id\": 1,", "\"id\": 1.5,"));
  add("-o v.mp4", "appears twice", geometry("\"id\": 2,", "\"id\": 1,"));
  add("-o v.mp4", "length", With(run, "run/robots.csv", Field(1, 4, "1e300")));
  add("-o v.mp4", "width", With(run, "run/robots.csv", Field(1, 12, "-1")));
  add("-o v.mp4", "priority", With(run, "run/robots.csv", Field(1, 2, "nan")));
  add("-o v.mp4", "appears twice", With(run, "run/robots.csv", [](std::string csv) {
        return csv +
               csv.substr(csv.find('\n') + 1, csv.find('\n', csv.find('\n') + 1) - csv.find('\n'));
      }));
  add("-o v.mp4", "trajectories.csv", With(run, "run/trajectories.csv", Field(3, 3, "abc")));
  add("--space-time -o s.png", "trajectories.csv",
      With(run, "run/trajectories.csv", Field(3, 0, "inf")));
  ExpectCleanRefusals("intman", table);
}

TEST(RenderBadInput, Rule1HugeValuesAreRefusedBeforeAnyWork) {
  const Files run = SmallRun();
  // Each would take gigabytes or hours; each is refused within kQuick.
  ExpectCleanRefusals(
      "intman",
      {
          {Render("-o v.mp4 --size 100000x100000"), "4096x4096", run, 2, kQuick},
          {Render("-o v.mp4 --size 4096x4098"), "--size", run, 2, kQuick},
          {Render("--space-time -o s.png --size 100000x100000"), "--size", run, 2, kQuick},
          {Render("-o v.mp4 --speed 1e-300"), "--speed", run, 2, kQuick},
          {Render("-o v.mp4 --fps 240 --speed 0.001"), "more than 1000000", run, 2, kQuick},
          {Render("-o v.mp4 --to 1e308"), "--to", run, 2, kQuick},
          {Render("-o v.mp4"), "more than 1000000",
           With(run, "run/summary.json",
                [](std::string s) {
                  return Replaced(s, "\"end_time_s\": ", "\"end_time_s\": 1e8, \"was\": ");
                }),
           2, kQuick},
      });
}

TEST(RenderBadInput, Rule3EveryOptionIsCheckedBeforeAnythingIsWritten) {
  const Files run = SmallRun();
  const Files bad_row = With(run, "run/trajectories.csv", [](std::string csv) {
    // A malformed row half way through: found mid-render, after frames were written.
    const size_t mid = csv.find('\n', csv.size() / 2) + 1;
    return csv.substr(0, mid) + "10,1,1,abc,1,0,provisional\n" + csv.substr(mid);
  });
  Files empty_frames = run;
  empty_frames["mine/"] = "";
  ExpectCleanRefusals("intman",
                      {
                          // --frames is not created for a render refused by a later option.
                          {Render("-o v.mp4 --frames f --size 320x180"), "--size", run, 2, kQuick},
                          {Render("-o v.mp4 --frames f --codec vp9"), "--codec", run, 2, kQuick},
                          {Render("-o v.mp4 --frames f --to 1e9"), "--to", run, 2, kQuick},
                          {Render("-o v.xyz --frames f"), "-o v.xyz", run, 2, kQuick},
                          {Render("-o v.mp4 --frames f"), "summary.json",
                           With(run, "run/summary.json", nullptr), 2, kQuick},
                          // A render that fails mid-way leaves neither the video nor its frames ...
                          {Render("-o v.mp4 --frames f"), "trajectories.csv", bad_row, 2, 30},
                          // ... and an empty frames directory of the user's as it was.
                          {Render("-o v.mp4 --frames mine"), "trajectories.csv",
                           [&] {
                             Files f = bad_row;
                             f["mine/"] = "";
                             return f;
                           }(),
                           2, 30},
                          {Render("--space-time -o s.png"), "trajectories.csv", bad_row, 2, 30},
                      });
}

TEST(RenderBadInput, Rule4AnExistingOutputIsKept) {
  Files run = SmallRun();
  auto with = [&](const std::string& name, const std::string& bytes) {
    Files f = run;
    f[name] = bytes;
    return f;
  };
  ExpectCleanRefusals(
      "intman",
      {
          {Render("-o mine.mp4"), "exists", with("mine.mp4", "my video"), 2, kQuick},
          {Render("--space-time -o mine.png"), "exists", with("mine.png", "my picture"), 2, kQuick},
          {Render("-o dir.mp4 --overwrite"), "not a regular file", with("dir.mp4/", ""), 2, kQuick},
          {Render("-o v.mp4 --frames full"), "--frames full: exists and is not an empty directory",
           with("full/frame_000000.png", "mine"), 2, kQuick},
          {Render("-o v.mp4 --frames file"), "--frames file", with("file", "mine"), 2, kQuick},
      });
  // With --overwrite the file is replaced, by a whole video.
  const fs::path dir = FreshTempDir("overwrite");
  for (const auto& [rel, bytes] : with("mine.mp4", "my video")) {
    fs::create_directories((dir / rel).parent_path());
    std::ofstream(dir / rel) << bytes;
  }
  const auto r =
      RunCommand("cd '" + dir.string() + "' && " + Render("-o mine.mp4 --overwrite --to 2"));
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_GT(fs::file_size(dir / "mine.mp4"), 1000u);
}

}  // namespace
