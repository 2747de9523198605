// The network's speed limits are part of the geometry: on the warehouse
// intersection with 1.0 m/s lanes, robots whose scenario (or route file) says
// 1.5 m/s get vmax = 1.0 on both backends, the two backends give the same
// robots.csv, no robot is ever faster than its lane allows, and the
// independent checker passes.
#include <gtest/gtest.h>

#include <fmt/format.h>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "intman_check/checker.hpp"
#include "run_helpers.hpp"

namespace intman {
namespace {

namespace fs = std::filesystem;
using testing::FreshTempDir;
using testing::IntmanExe;
using testing::RunCommand;
using testing::SourceDir;

using testing::Slurp;

void WriteFile(const fs::path& p, const std::string& text) { std::ofstream(p) << text; }

std::vector<std::string> SplitCsv(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream ss(line);
  for (std::string cell; std::getline(ss, cell, ',');) out.push_back(cell);
  return out;
}

struct Csv {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  size_t col(const std::string& name) const {
    for (size_t i = 0; i < header.size(); ++i)
      if (header[i] == name) return i;
    throw std::runtime_error("no column " + name);
  }
};

Csv ReadCsv(const fs::path& p) {
  std::ifstream in(p);
  Csv t;
  std::string line;
  if (!std::getline(in, line)) throw std::runtime_error("empty " + p.string());
  t.header = SplitCsv(line);
  while (std::getline(in, line)) t.rows.push_back(SplitCsv(line));
  return t;
}

// The largest speed per lane in a run's trajectories.csv: SUMO's `v` (and,
// under SUMO, the plan's `v_plan`).
std::map<int, double> MaxSpeedPerLane(const fs::path& run) {
  const Csv t = ReadCsv(run / "trajectories.csv");
  const size_t lane = t.col("lane"), v = t.col("v");
  std::map<int, double> out;
  for (const auto& r : t.rows) {
    double speed = std::stod(r[v]);
    for (size_t k = 0; k < t.header.size(); ++k)
      if (t.header[k] == "v_plan") speed = std::max(speed, std::stod(r[k]));
    double& m = out[std::stoi(r[lane])];
    m = std::max(m, speed);
  }
  return out;
}

// The paper's warehouse intersection, built by netconvert from the sources in
// sumo_net/warehouse with every edge's speed limit set to `speed` m/s.
fs::path WarehouseWithSpeed(const fs::path& dir, const std::string& speed) {
  for (const auto& entry : fs::directory_iterator(SourceDir() / "sumo_net" / "warehouse"))
    fs::copy_file(entry.path(), dir / entry.path().filename());
  const fs::path edges = dir / "warehouse.edg.xml";
  std::string text = Slurp(edges);
  size_t n = 0;
  for (size_t p; (p = text.find("speed=\"1.5\"")) != std::string::npos; ++n)
    text.replace(p, 11, "speed=\"" + speed + "\"");
  EXPECT_EQ(n, 8u) << "the warehouse sources changed: " << edges;
  WriteFile(edges, text);
  const fs::path net = dir / "slow.net.xml";
  const std::string env = std::getenv("SUMO_HOME") ? "" : "SUMO_HOME=/usr/share/sumo ";
  const auto r =
      RunCommand(env + INTMAN_NETCONVERT + " --configuration-file " +
                 (dir / "warehouse.netccfg").string() + " --output-file " + net.string());
  EXPECT_EQ(r.exit_code, 0) << r.output;
  return net;
}

// A scenario on `net`: homogeneous robots of 1.5 m/s (TOML lines `extra`
// added at the top level), 120 s of arrivals at 0.15 robots/lane/s.
fs::path Scenario(const fs::path& dir, const fs::path& net, const std::string& extra = "") {
  const fs::path toml = dir / "slow.toml";
  WriteFile(toml, "name = \"slow\"\nnetwork = \"" + net.string() + "\"\n" + extra +
                      "parameter_mode = \"homogeneous\"\n"
                      "[traffic]\nmode = \"homogeneous\"\nrate_per_lane = 0.15\n"
                      "[robots]\nvmax_mps = 1.5\n"
                      "[timing]\nduration_s = 120.0\nwarmup_s = 30.0\n");
  return toml;
}

std::string IntmanRun(const std::string& args) { return IntmanExe() + " run --quiet " + args; }

void ExpectCheckerPasses(const fs::path& run) {
  const auto report = intman_check::CheckRunDirectory(run);
  EXPECT_EQ(report.total_violations(), 0u) << intman_check::FormatReport(report);
}

// Both backends on `toml`; returns the two run directories (sumo, kinematic).
std::pair<fs::path, fs::path> RunBoth(const fs::path& dir, const fs::path& toml) {
  const fs::path sumo = dir / "sumo", kinematic = dir / "kinematic";
  const auto rs = RunCommand(IntmanRun("--scenario " + toml.string() + " --out " + sumo.string()));
  EXPECT_EQ(rs.exit_code, 0) << rs.output;
  const auto rk = RunCommand(IntmanRun("--scenario " + toml.string() +
                                       " --backend kinematic --out " + kinematic.string()));
  EXPECT_EQ(rk.exit_code, 0) << rk.output;
  return {sumo, kinematic};
}

// Every robot's vmax in robots.csv is `vmax`; no speed on any lane exceeds it.
void ExpectLimitKept(const fs::path& run, double vmax, const std::string& what) {
  const Csv robots = ReadCsv(run / "robots.csv");
  ASSERT_GT(robots.rows.size(), 3u) << what;
  for (const auto& r : robots.rows)
    EXPECT_EQ(std::stod(r[robots.col("vmax")]), vmax) << what << ": robot " << r[0];
  double fastest = 0.0;
  for (const auto& [lane, v] : MaxSpeedPerLane(run)) {
    std::cout << what << ": lane " << lane << ": largest speed " << fmt::format("{:.11f}", v)
              << " m/s\n";
    // Exactly, at trajectories.csv's 1e-11: plans trim the solvers' tolerance
    // on v <= vmax (a plan used to reach 1.00000000007 m/s on 1.0 m/s lanes).
    EXPECT_LE(v, vmax) << what << ": lane " << lane;
    fastest = std::max(fastest, v);
  }
  EXPECT_GT(fastest, vmax - 1e-6) << what << ": no robot reached the limit";
}

TEST(SpeedLimit, BothBackendsGiveTheSameRobotsOnOneMetrePerSecondLanes) {
  const fs::path dir = FreshTempDir("speed_limit_same_robots");
  const fs::path toml = Scenario(dir, WarehouseWithSpeed(dir, "1.0"));
  const auto [sumo, kinematic] = RunBoth(dir, toml);
  ASSERT_TRUE(fs::is_regular_file(sumo / "robots.csv"));
  ASSERT_TRUE(fs::is_regular_file(kinematic / "robots.csv"));
  EXPECT_EQ(Slurp(sumo / "robots.csv"), Slurp(kinematic / "robots.csv"));
  ExpectLimitKept(sumo, 1.0, "sumo");
  ExpectLimitKept(kinematic, 1.0, "kinematic");
  ExpectCheckerPasses(sumo);
  ExpectCheckerPasses(kinematic);
  // The limit is part of the geometry the run writes.
  const auto g = nlohmann::json::parse(Slurp(sumo / "geometry.json"));
  for (const auto& lane : g["lanes"]) EXPECT_EQ(lane["speed_limit"].get<double>(), 1.0);
}

TEST(SpeedLimit, RouteFileRobotsGetTheLaneLimitOnBothBackends) {
  const fs::path dir = FreshTempDir("speed_limit_route_file");
  const fs::path net = WarehouseWithSpeed(dir, "1.0");
  // The robots' vType says 1.5 m/s; they start at rest (SUMO's default
  // departSpeed of 0) or at the limit.
  std::string vehicles;
  const char* routes[] = {"n_in s_out", "e_in w_out", "s_in n_out", "w_in e_out",
                          "n_in e_out", "e_in s_out", "s_in w_out", "w_in n_out"};
  for (int k = 0; k < 24; ++k) {
    const int route = k % 8;
    vehicles += "  <vehicle id=\"r" + std::to_string(k + 1) + "\" type=\"fast\" depart=\"" +
                std::to_string(2 * k) + "\" departLane=\"" + (route < 4 ? "0" : "1") + "\"" +
                (k % 3 == 0 ? " departSpeed=\"1\"" : "") + "><route edges=\"" + routes[route] +
                "\"/></vehicle>\n";
  }
  WriteFile(dir / "fast.rou.xml",
            "<routes>\n  <vType id=\"fast\" length=\"0.75\" accel=\"2\" decel=\"2\" "
            "maxSpeed=\"1.5\"/>\n" +
                vehicles + "</routes>\n");
  const fs::path toml = Scenario(dir, net, "routes = \"fast.rou.xml\"\n");
  const auto [sumo, kinematic] = RunBoth(dir, toml);
  ASSERT_TRUE(fs::is_regular_file(sumo / "robots.csv"));
  ASSERT_TRUE(fs::is_regular_file(kinematic / "robots.csv"));
  EXPECT_EQ(Slurp(sumo / "robots.csv"), Slurp(kinematic / "robots.csv"));
  ExpectLimitKept(sumo, 1.0, "sumo, route file");
  ExpectLimitKept(kinematic, 1.0, "kinematic, route file");
  ExpectCheckerPasses(sumo);
  ExpectCheckerPasses(kinematic);

  // A departSpeed above the lane's limit is bad input, named as such.
  std::string text = Slurp(dir / "fast.rou.xml");
  text.replace(text.find("departSpeed=\"1\""), 15, "departSpeed=\"1.2\"");
  WriteFile(dir / "fast.rou.xml", text);
  const auto bad =
      RunCommand(IntmanRun("--scenario " + toml.string() + " --out " + (dir / "bad").string()));
  EXPECT_EQ(bad.exit_code, 2) << bad.output;
  EXPECT_NE(bad.output.find("vehicle 'r1': departSpeed: must be a number in [0, vmax = 1, the "
                            "speed limit of lane 1's path], got '1.2'"),
            std::string::npos)
      << bad.output;
  EXPECT_FALSE(fs::exists(dir / "bad"));
}

TEST(SpeedLimit, TheArrivalFeasibilityCheckUsesTheLimitedSpeed) {
  // At 6 m/s a robot could not stop within the 7 m approach (36 > 2 * 2 * 6.43),
  // but the lanes allow 1.0 m/s: the run goes ahead with vmax = 1.
  const fs::path dir = FreshTempDir("speed_limit_feasibility");
  fs::path toml = Scenario(dir, WarehouseWithSpeed(dir, "1.0"));
  std::string text = Slurp(toml);
  text.replace(text.find("vmax_mps = 1.5"), 14, "vmax_mps = 6.0");
  WriteFile(toml, text);
  const auto r = RunCommand(IntmanRun("--scenario " + toml.string() +
                                      " --backend kinematic --out " + (dir / "k").string()));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  ExpectLimitKept(dir / "k", 1.0, "kinematic, vmax_mps = 6");
}

}  // namespace
}  // namespace intman
