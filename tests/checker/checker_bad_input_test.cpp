// intman-check against bad input (issue 31), on small real runs of each
// world: rule 7 (the checker never passes what it cannot check: numeric
// options beyond their bounds are refused, and a run whose files were emptied
// or cut short FAILS) and rule 4 (--json never replaces a file it was not
// asked to, and writes its file whole or not at all).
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
using intman::testing::CheckerExe;
using intman::testing::ExpectCleanRefusals;
using intman::testing::FreshTempDir;
using intman::testing::IntmanExe;
using intman::testing::RunCommand;
using intman::testing::Slurp;

// The files of a run directory that the checker reads, by name.
using RunFiles = std::map<std::string, std::string>;

// A small run of `backend` (kinematic, sumo or lab), written by intman.
RunFiles SmallRun(const std::string& backend) {
  const fs::path dir = FreshTempDir("run_" + backend) / "run";
  const std::string world =
      backend == "lab" ? "--scenario lab --backend lab --lab-config " +
                             (intman::testing::SourceDir() / "lab" / "emulator.toml").string()
                       : "--scenario sim-2 --backend " + backend;
  const auto r = RunCommand(fmt::format("{} run {} --duration 20 --warmup 0 --quiet --out {}",
                                        IntmanExe(), world, dir.string()));
  EXPECT_EQ(r.exit_code, 0) << r.output;
  RunFiles files;
  for (const char* name :
       {"geometry.json", "robots.csv", "trajectories.csv", "summary.json", "world_poses.csv"})
    if (fs::exists(dir / name)) files[name] = Slurp(dir / name);
  return files;
}

// `files` laid under "run/" of a scratch directory, as BadInputCase wants them.
std::map<std::string, std::string> Under(const std::string& dir, const RunFiles& files) {
  std::map<std::string, std::string> out;
  for (const auto& [name, bytes] : files) out[dir + "/" + name] = bytes;
  return out;
}

std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> lines;
  std::stringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

std::string HeaderOnly(const std::string& csv) { return Lines(csv).front() + "\n"; }

std::vector<std::string> Fields(const std::string& line) {
  std::vector<std::string> fields;
  std::stringstream row(line);
  for (std::string f; std::getline(row, f, ',');) fields.push_back(f);
  if (!line.empty() && line.back() == ',') fields.emplace_back();
  return fields;
}

// The CSV with each line cut to its first `columns` fields (the header too),
// followed by `empty` empty fields on every row after the header.
std::string FirstColumns(const std::string& csv, size_t columns, int empty = 0) {
  std::string out;
  bool header = true;
  for (const std::string& line : Lines(csv)) {
    const auto fields = Fields(line);
    for (size_t c = 0; c < columns && c < fields.size(); ++c) out += (c ? "," : "") + fields[c];
    if (!header) out += std::string(static_cast<size_t>(empty), ',');
    out += "\n";
    header = false;
  }
  return out;
}

// The CSV text with only the rows (after the header) that `keep` accepts,
// given the row's fields.
std::string KeepRows(const std::string& csv,
                     const std::function<bool(const std::vector<std::string>&)>& keep) {
  const auto lines = Lines(csv);
  std::string out = lines.front() + "\n";
  for (size_t i = 1; i < lines.size(); ++i)
    if (keep(Fields(lines[i]))) out += lines[i] + "\n";
  return out;
}

// summary.json without the key `key` (a top-level number: "key": value,).
std::string WithoutKey(const std::string& json, const std::string& key) {
  const auto at = json.find("\"" + key + "\"");
  EXPECT_NE(at, std::string::npos) << key;
  const auto end = json.find('\n', at);
  return json.substr(0, json.rfind('\n', at) + 1) + json.substr(end + 1);
}

std::string Replaced(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return text.replace(at, from.size(), to);
}

// The lab is judged as docs/lab.md says.
const char* kLabOptions =
    " --no-dynamics --zone-margin 0.075 --max-tracking-error 0.075 --pose-tol 0.005";

TEST(CheckerBadInput, Rule7NumericOptionsOutsideTheirBoundsAreRefused) {
  const auto files = Under("run", SmallRun("kinematic"));
  const std::string check = CheckerExe() + " run";
  std::vector<BadInputCase> table;
  // Not numbers, not finite, negative, beyond the documented bounds.
  const std::vector<std::string> bad = {"nan", "NaN", "inf", "-inf", "-1",    "1e308", "1e400",
                                        "''",  "abc", "0x1", "1,5",  "'2 3'", "--"};
  for (const char* option : {"--tol", "--pose-tol", "--max-tracking-error", "--zone-margin"})
    for (const std::string& value : bad)
      table.push_back({fmt::format("{} {} {}", check, option, value), option, files, 2, 10});
  table.push_back({check + " --tol 0.0011", "--tol", files, 2, 10});
  table.push_back({check + " --pose-tol 0.051", "--pose-tol", files, 2, 10});
  table.push_back({check + " --max-tracking-error 10.5", "--max-tracking-error", files, 2, 10});
  table.push_back({check + " --zone-margin 1.01", "--zone-margin", files, 2, 10});
  for (const std::string& value : {"-1", "1.5", "1e3", "1001", "nan", "99999999999999999999", "''",
                                   "abc", "18446744073709551615"})
    table.push_back({check + " --max-examples " + value, "--max-examples", files, 2, 10});
  // A margin that leaves nothing inside a lane's zone (lane 1: w + L = 2.8 + 0.75 m).
  auto short_zones = files;
  short_zones["run/geometry.json"] =
      Replaced(files.at("run/geometry.json"), "\"intersection_length\": 2.8",
               "\"intersection_length\": 0.5");
  table.push_back({check + " --zone-margin 0.7", "--zone-margin", short_zones, 2, 10});
  // Options given twice, unknown options, a missing value, no run directory.
  table.push_back({check + " --tol 0 --tol 1e-6", "--tol", files, 2, 10});
  table.push_back({check + " --bogus", "--bogus", files, 2, 10});
  table.push_back({check + " --zone-margin", "--zone-margin", files, 2, 10});
  table.push_back({CheckerExe(), "run_dir", files, 2, 10});
  table.push_back({CheckerExe() + " nowhere", "nowhere", files, 2, 10});
  ExpectCleanRefusals("intman-check", table);
}

// Each way a run can be cut short, and what the checker must then say.
struct Truncation {
  std::string name;
  std::function<void(RunFiles&)> cut;
  std::string expect;  // a part of the report
};

// The run passes untouched; each truncation of it FAILS (exit 1) with
// missing data named, and never "OK".
void ExpectEveryTruncationFails(const std::string& backend, const std::string& options,
                                const std::vector<Truncation>& truncations) {
  const RunFiles run = SmallRun(backend);
  const fs::path dir = FreshTempDir("truncations_" + backend);
  auto check = [&](const std::string& name, const RunFiles& files) {
    fs::create_directories(dir / name);
    for (const auto& [file, bytes] : files) std::ofstream(dir / name / file) << bytes;
    return RunCommand(CheckerExe() + " '" + (dir / name).string() + "'" + options);
  };
  const auto clean = check("untouched", run);
  ASSERT_EQ(clean.exit_code, 0) << clean.output;
  for (const Truncation& t : truncations) {
    RunFiles files = run;
    t.cut(files);
    const auto r = check(t.name, files);
    SCOPED_TRACE(backend + ": " + t.name);
    EXPECT_EQ(r.exit_code, 1) << r.output;
    EXPECT_NE(r.output.find("result: FAILED"), std::string::npos) << r.output;
    EXPECT_EQ(r.output.find("OK, no violations"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find(t.expect), std::string::npos) << r.output;
  }
}

// Rows whose time (the first field) is before `t_s`.
std::function<bool(const std::vector<std::string>&)> Before(double t_s) {
  return [t_s](const std::vector<std::string>& f) { return std::stod(f[0]) < t_s; };
}

TEST(CheckerBadInput, Rule7AKinematicRunCutShortFails) {
  // Robot 3's rows after `after_s` past its arrival (robots.csv line 4).
  const auto robot_rows = [](RunFiles& f, double after_s) {
    const double arrival = std::stod(Fields(Lines(f["robots.csv"]).at(3)).at(6));
    f["trajectories.csv"] = KeepRows(f["trajectories.csv"], [&](const auto& r) {
      return r[1] != "3" || std::stod(r[0]) <= arrival + after_s;
    });
  };
  ExpectEveryTruncationFails(
      "kinematic", "",
      {
          {"trajectories header only",
           [](RunFiles& f) { f["trajectories.csv"] = HeaderOnly(f["trajectories.csv"]); },
           "has no rows in trajectories.csv"},
          {"trajectories after 10 s removed",
           [](RunFiles& f) { f["trajectories.csv"] = KeepRows(f["trajectories.csv"], Before(10)); },
           "inside the RoI"},
          {"robot 3 after its arrival removed", [&](RunFiles& f) { robot_rows(f, 0.5); },
           "the rest of its crossing is not in trajectories.csv"},
          {"robot 3 removed", [&](RunFiles& f) { robot_rows(f, -1.0); },
           "has no rows in trajectories.csv"},
          {"robots header only", [](RunFiles& f) { f["robots.csv"] = HeaderOnly(f["robots.csv"]); },
           "\"robots_admitted\""},
          {"both header only",
           [](RunFiles& f) {
             f["robots.csv"] = HeaderOnly(f["robots.csv"]);
             f["trajectories.csv"] = HeaderOnly(f["trajectories.csv"]);
           },
           "\"robot_steps\""},
          {"the last robot of robots.csv removed",
           [](RunFiles& f) {
             std::string& csv = f["robots.csv"];
             csv = csv.substr(0, csv.rfind('\n', csv.size() - 2) + 1);
           },
           "\"robots_admitted\""},
          {"end_time_s and the counts removed, then the tail cut",
           [](RunFiles& f) {
             for (const char* key :
                  {"end_time_s", "robot_steps", "robots_admitted", "robots_exited"})
               f["summary.json"] = WithoutKey(f["summary.json"], key);
             f["trajectories.csv"] = KeepRows(f["trajectories.csv"], Before(10));
           },
           "summary.json has no \"end_time_s\""},
          {"umin removed, also from the effective scenario",
           [](RunFiles& f) {
             f["summary.json"] = WithoutKey(f["summary.json"], "umin");
             f["summary.json"] = WithoutKey(f["summary.json"], "umin_mps2");
           },
           "summary.json has no \"umin\""},
      });
}

TEST(CheckerBadInput, Rule7ASumoRunWithoutItsPosesFails) {
  ExpectEveryTruncationFails(
      "sumo", "",
      {
          {"pose columns removed",
           [](RunFiles& f) { f["trajectories.csv"] = FirstColumns(f["trajectories.csv"], 9); },
           "has no pos_x, pos_y, angle columns"},
          {"pose fields emptied",
           [](RunFiles& f) {
             // The header as it was; each row's last three fields (the pose) empty.
             const std::string cut = FirstColumns(f["trajectories.csv"], 9, 3);
             f["trajectories.csv"] =
                 Lines(f["trajectories.csv"]).front() + cut.substr(cut.find('\n'));
           },
           "have no pose"},
          {"trajectories after 10 s removed",
           [](RunFiles& f) { f["trajectories.csv"] = KeepRows(f["trajectories.csv"], Before(10)); },
           "inside the RoI"},
      });
}

TEST(CheckerBadInput, Rule7ALabRunWithoutItsWorldPosesFails) {
  ExpectEveryTruncationFails(
      "lab", kLabOptions,
      {
          {"world poses header only",
           [](RunFiles& f) { f["world_poses.csv"] = HeaderOnly(f["world_poses.csv"]); },
           "world_poses.csv has no poses"},
          {"world poses removed", [](RunFiles& f) { f.erase("world_poses.csv"); },
           "the run directory has none"},
          {"world poses after 10 s removed",
           [](RunFiles& f) { f["world_poses.csv"] = KeepRows(f["world_poses.csv"], Before(10)); },
           "world_poses.csv has no poses"},
          {"trajectories header only",
           [](RunFiles& f) { f["trajectories.csv"] = HeaderOnly(f["trajectories.csv"]); },
           "has no rows in trajectories.csv"},
      });
}

TEST(CheckerBadInput, Rule4TheJsonReportNeverReplacesAFile) {
  const auto files = Under("run", SmallRun("kinematic"));
  const std::string check = CheckerExe() + " run --json ";
  auto with = [&](std::map<std::string, std::string> extra) {
    auto all = files;
    all.merge(extra);
    return all;
  };
  auto malformed = files;
  malformed["run/trajectories.csv"] += "1e,1,1,x,0,0,provisional\n";
  ExpectCleanRefusals(
      "intman-check",
      {
          {check + "mine.json", "--json mine.json: exists", with({{"mine.json", "my notes"}}), 2,
           10},
          {check + "mine.json -q", "--json mine.json: exists", with({{"mine.json", ""}}), 2, 10},
          {check + "dir --overwrite", "--json dir: is a directory", with({{"dir/", ""}}), 2, 10},
          {check + "no/such/dir/r.json", "no such directory", files, 2, 10},
          {check + "run/summary.json --overwrite", "is a file of the run", files, 2, 10},
          {check + "run/trajectories.csv --overwrite", "is a file of the run", files, 2, 10},
          {check + "-q", "--json -q", files, 2, 10},
          {check + "''", "--json '': an empty file name", files, 2, 10},
          // The check fails on its input: no report, no temporary file.
          {check + "r.json", "trajectories.csv", malformed, 2, 10},
          // An option error after --json: nothing written either.
          {check + "r.json --tol nan", "--tol nan", files, 2, 10},
      });
  // Written whole, in place, and replaced only with --overwrite.
  const fs::path dir = FreshTempDir("json_written");
  for (const auto& [rel, bytes] : files) {
    fs::create_directories((dir / rel).parent_path());
    std::ofstream(dir / rel) << bytes;
  }
  const std::string cd = "cd '" + dir.string() + "' && ";
  ASSERT_EQ(RunCommand(cd + check + "r.json -q").exit_code, 0);
  const std::string report = Slurp(dir / "r.json");
  EXPECT_NE(report.find("\"total_violations\": 0"), std::string::npos) << report;
  EXPECT_EQ(report.substr(report.find_last_not_of("\n")), "}\n") << report;
  std::ofstream(dir / "r.json") << "older";
  EXPECT_EQ(RunCommand(cd + check + "r.json -q").exit_code, 2);
  EXPECT_EQ(Slurp(dir / "r.json"), "older");
  EXPECT_EQ(RunCommand(cd + check + "r.json -q --overwrite").exit_code, 0);
  EXPECT_EQ(Slurp(dir / "r.json"), report);
  for (const auto& e : fs::directory_iterator(dir))
    EXPECT_TRUE(e.path().filename() == "r.json" || e.path().filename() == "run") << e.path();
}

}  // namespace
