// SUMO on a network of junctions (issue 32, item 4; docs/design.md §18.4):
// SUMO moves every robot along its route of many edges, the controller of
// each junction commands it while it is in that junction's region, and SUMO
// follows every plan exactly. On the shipped 3 x 3 grid, on a grid of
// another size and link length made by `intman network grid`, and on the
// network drawn by hand, the SUMO run gives the kinematic run's robots.csv
// and legs.csv (to 1e-6), its positions stay within a micrometre of the
// plans across every hand-over, SUMO registers no collision, and the
// independent checker passes the files.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "chain_network.hpp"
#include "intman_check/checker.hpp"
#include "run_helpers.hpp"

namespace intman {
namespace {

using testing::FreshTempDir;
using testing::IntmanExe;
using testing::RunCommand;

using Rows = std::vector<std::vector<std::string>>;

// Every line of a CSV file split at its commas, the header first.
Rows ReadCsv(const std::filesystem::path& path) {
  Rows rows;
  std::ifstream in(path);
  for (std::string line; std::getline(in, line);) {
    std::vector<std::string>& row = rows.emplace_back();
    std::istringstream fields(line);
    for (std::string field; std::getline(fields, field, ',');) row.push_back(field);
    if (!line.empty() && line.back() == ',') row.emplace_back();
  }
  return rows;
}

// The largest difference between two files of the same rows: numbers to
// within 1e-6 (each one outside is a failure), text and blanks equal.
double ExpectSameRows(const std::filesystem::path& a, const std::filesystem::path& b) {
  const Rows x = ReadCsv(a), y = ReadCsv(b);
  EXPECT_EQ(x.size(), y.size()) << a;
  EXPECT_GT(x.size(), 20u) << a;
  if (x.size() != y.size() || x.empty()) return 1e9;
  EXPECT_EQ(x[0], y[0]) << a;
  double worst = 0.0;
  for (size_t i = 1; i < x.size(); ++i) {
    EXPECT_EQ(x[i].size(), y[i].size()) << a << " row " << i;
    for (size_t c = 0; c < std::min(x[i].size(), y[i].size()); ++c) {
      char* end = nullptr;
      const double u = std::strtod(x[i][c].c_str(), &end);
      const bool number = !x[i][c].empty() && *end == '\0';
      if (!number) {
        EXPECT_EQ(x[i][c], y[i][c]) << a << " row " << i << " " << x[0][c];
        continue;
      }
      const double e = std::abs(u - std::stod(y[i][c]));
      worst = std::max(worst, e);
      EXPECT_LE(e, 1e-6) << a << " row " << i << " " << x[0][c];
    }
  }
  return worst;
}

// max |x - x_plan| over every row of trajectories.csv, and the rows read.
std::pair<double, size_t> TrackingError(const std::filesystem::path& dir) {
  const Rows t = ReadCsv(dir / "trajectories.csv");
  const auto col = [&](const std::string& name) {
    return static_cast<size_t>(std::find(t[0].begin(), t[0].end(), name) - t[0].begin());
  };
  const size_t cx = col("x"), cp = col("x_plan");
  double worst = 0.0;
  for (size_t i = 1; i < t.size(); ++i)
    worst = std::max(worst, std::abs(std::stod(t[i][cx]) - std::stod(t[i][cp])));
  return {worst, t.size() - 1};
}

struct Case {
  std::string name;
  std::string network;  // --network, or empty for the scenario's 3 x 3 grid
  std::string policy;
  double rate;
  int duration_s;
  std::string offsets = "in_phase";  // --coordination-offsets
};
void PrintTo(const Case& c, std::ostream* os) { *os << c.name; }

class SumoOnNetwork : public ::testing::TestWithParam<Case> {};

TEST_P(SumoOnNetwork, FollowsEveryPlanAcrossTheJunctionsAndGivesTheKinematicRun) {
  const Case& c = GetParam();
  const auto dir = FreshTempDir("sumo_network_" + c.name);
  std::string network = c.network;
  if (network == "generated") {
    const auto grid = RunCommand(IntmanExe() +
                                 " network grid --quiet --columns 4 --rows 2 --link-length 19.5 "
                                 "--boundary-length 9 --out " +
                                 (dir / "grid4x2").string());
    ASSERT_EQ(grid.exit_code, 0) << grid.output;
    network = (dir / "grid4x2" / "grid4x2.net.xml").string();
  } else if (network == "hand") {
    network = testing::HandDrawnNetwork().string();
  }
  const auto run = [&](const std::string& world) {
    return RunCommand(
        IntmanExe() + " run --quiet --backend " + world + " --scenario grid3x3 --policy " +
        c.policy + " --rate " + std::to_string(c.rate) + " --seed 21 --duration " +
        std::to_string(c.duration_s) + " --warmup 10" +
        (network.empty() ? "" : " --network " + network) + " --coordination-offsets " + c.offsets +
        " --out " + (dir / (world == "sumo" ? "sumo" : "kin")).string());
  };
  const auto sumo = run("sumo");
  ASSERT_EQ(sumo.exit_code, 0) << sumo.output;
  const auto kin = run("kinematic");
  ASSERT_EQ(kin.exit_code, 0) << kin.output;

  const double robots = ExpectSameRows(dir / "sumo" / "robots.csv", dir / "kin" / "robots.csv");
  const double legs = ExpectSameRows(dir / "sumo" / "legs.csv", dir / "kin" / "legs.csv");
  const auto [tracking, rows] = TrackingError(dir / "sumo");
  EXPECT_LE(tracking, 1e-6);
  std::ifstream summary_file(dir / "sumo" / "summary.json");
  const auto summary = nlohmann::json::parse(summary_file);
  EXPECT_EQ(summary["backend"], "sumo");
  EXPECT_EQ(summary["world_collisions"], 0);
  EXPECT_GT(summary["junctions"].size(), 2u);
  // Robots that crossed several junctions: more legs than robots.
  EXPECT_GT(ReadCsv(dir / "sumo" / "legs.csv").size(), ReadCsv(dir / "sumo" / "robots.csv").size());
  const auto report = intman_check::CheckRunDirectory(dir / "sumo");
  EXPECT_EQ(report.total_violations(), 0u) << intman_check::FormatReport(report);
  EXPECT_GT(report.hand_overs, 0u);
  std::cout << c.name << ": sumo vs kinematic, robots.csv " << robots << ", legs.csv " << legs
            << "; max |x - x_plan| " << tracking << " m over " << rows << " rows, "
            << report.hand_overs << " hand-overs\n";
}

INSTANTIATE_TEST_SUITE_P(Networks, SumoOnNetwork,
                         ::testing::Values(Case{"grid3x3_ttr", "", "ttr", 0.12, 200},
                                           Case{"grid3x3_pdt_saturated", "", "pdt", 0.15, 120},
                                           Case{"generated_4x2", "generated", "fcfs", 0.1, 150},
                                           Case{"hand_drawn", "hand", "cml", 0.1, 200},
                                           Case{"grid3x3_cdt_staggered", "", "cdt", 0.12, 150,
                                                "staggered"}),
                         [](const auto& info) { return info.param.name; });

}  // namespace
}  // namespace intman
