// The controller's reaction to faults through intman run
// (docs/design.md §17.4, §17.5): with fault tolerance, stalls on the approach, in the
// intersection and on the exit, a lag and closures announced and not cause
// no collision, intman-check finds no violation, every robot leaves, each
// stall and lag is found within a sample or two of its begin, and each fault
// has its cost against the stream without faults; the same on SUMO.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "run_helpers.hpp"

namespace intman {
namespace {

using testing::FreshTempDir;
using testing::IntmanExe;
using testing::RunCommand;
using testing::Slurp;

constexpr const char* kFaults = R"([[faults]]
kind = "stall"
lane = 1
nth = 2
at_m = 1.0
duration_s = 10
[[faults]]
kind = "stall"
lane = 3
nth = 2
at_m = -3.0
duration_s = 8
[[faults]]
kind = "stall"
lane = 5
nth = 2
at_m = 5.0
duration_s = 6
[[faults]]
kind = "lag"
lane = 7
nth = 2
at_m = -4.0
fraction = 0.4
duration_s = 15
[[faults]]
kind = "closure"
lanes = [2]
start_s = 40
end_s = 55
announce_s = 5
[[faults]]
kind = "closure"
lane = 4
from_m = -3.0
to_m = -1.5
start_s = 60
end_s = 70
)";

// faults.csv as rows of named fields.
std::vector<std::map<std::string, std::string>> Rows(const std::string& csv) {
  std::istringstream in(csv);
  std::string line;
  std::vector<std::string> names;
  std::getline(in, line);
  std::stringstream header(line);
  for (std::string n; std::getline(header, n, ',');) names.push_back(n);
  std::vector<std::map<std::string, std::string>> rows;
  while (std::getline(in, line)) {
    std::map<std::string, std::string> row;
    std::stringstream ss(line);
    std::string f;
    for (size_t i = 0; i < names.size() && std::getline(ss, f, ','); ++i) row[names[i]] = f;
    rows.push_back(row);
  }
  return rows;
}

void ExpectSafeReaction(const std::string& backend) {
  const auto dir = FreshTempDir("reaction-" + backend);
  std::ofstream(dir / "faults.toml") << kFaults;
  const auto run = dir / "run";
  const auto r = RunCommand(IntmanExe() + " run --quiet --backend " + backend +
                            " --scenario sim-2 --fault-tolerant --policy ttr --rate 0.15 "
                            "--seed 11 --duration 120 --warmup 0 --faults " +
                            (dir / "faults.toml").string() + " --out " + run.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto s = nlohmann::json::parse(Slurp(run / "summary.json"));
  EXPECT_EQ(s["safety_violations"], 0);
  EXPECT_EQ(s["world_collisions"], 0);
  EXPECT_EQ(s["robots_exited"], s["robots_admitted"]) << "a robot did not leave";
  EXPECT_TRUE(s["fault_tolerance"]["enabled"]);
  EXPECT_GT(s["supervision"]["held"].get<int>(), 0);
  EXPECT_GT(s["fault_costs"]["fault_free"]["J"].get<double>(), s["objective"].get<double>());
  const auto check = RunCommand(IntmanExe() + "-check " + run.string());
  EXPECT_EQ(check.exit_code, 0) << check.output;
  const auto rows = Rows(Slurp(run / "faults.csv"));
  ASSERT_EQ(rows.size(), 6u);
  for (const auto& f : rows) {
    ASSERT_FALSE(f.at("t_begin").empty()) << "fault " << f.at("fault") << " never began";
    EXPECT_FALSE(f.at("distance_lost_m").empty()) << "fault " << f.at("fault");
    if (f.at("kind") == "closure") continue;
    // Found at one of the next two samples (0.1 s), unless it stood then.
    ASSERT_FALSE(f.at("t_detected").empty()) << "fault " << f.at("fault");
    EXPECT_LE(std::stod(f.at("t_detected")) - std::stod(f.at("t_begin")), 0.2 + 1e-9);
    EXPECT_FALSE(f.at("recovery_s").empty()) << "fault " << f.at("fault");
    EXPECT_GT(std::stoi(f.at("robots_delayed")), 0) << "fault " << f.at("fault");
  }
}

TEST(FaultReaction, StallsLagsAndClosuresCauseNoCollisionOnTheKinematicWorld) {
  ExpectSafeReaction("kinematic");
}

TEST(FaultReaction, StallsLagsAndClosuresCauseNoCollisionOnSumo) { ExpectSafeReaction("sumo"); }

TEST(FaultReaction, ARunWithoutFaultsWritesNoSupervisionAndFaultToleranceIsEchoed) {
  const auto dir = FreshTempDir("reaction-plain");
  const auto run = dir / "run";
  const auto r = RunCommand(IntmanExe() +
                            " run --quiet --backend kinematic --scenario sim-2 --fault-tolerant "
                            "--rate 0.1 --seed 7 --duration 60 --warmup 0 --out " +
                            run.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_FALSE(std::filesystem::exists(run / "supervision.csv"));
  const auto s = nlohmann::json::parse(Slurp(run / "summary.json"));
  EXPECT_TRUE(s["scenario_config"]["fault_tolerant"]);
  EXPECT_TRUE(s["fault_tolerance"]["enabled"]);
  EXPECT_EQ(s["supervision"]["held"], 0);
}

}  // namespace
}  // namespace intman
