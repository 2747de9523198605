// A run on a network of junctions (docs/design.md §18.4): the shipped 3 x 3
// grid in the kinematic world under every crossing-order policy. Robots enter
// at the grid's boundary, cross up to three junctions, and leave; the run's
// monitor finds no violation, every robot leaves, each robot's legs follow
// its route, one leg starting where the one before ends, and no two robots on
// one lane overlap at any step, across the links' hand-overs too (checked
// here from the world's reports alone), and the independent checker passes
// the files. The same stream gives the same files
// twice; the command line runs it, and runs the sumo-native baseline on it.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>
#include "chain_network.hpp"

#include "intman_check/checker.hpp"
#include "run/network_routes.hpp"
#include "run/prepared_run.hpp"
#include "run/run_outputs.hpp"
#include "run_helpers.hpp"
#include "test_worlds.hpp"
#include "util/data_paths.hpp"
#include "util/input_error.hpp"
#include "util/output_directory.hpp"

namespace intman {
namespace {

using testing::FreshTempDir;
using testing::IntmanExe;
using testing::RunCommand;
using testing::Slurp;

ScenarioConfig Grid(const std::string& policy, double rate, uint64_t seed, double duration_s) {
  ScenarioConfig sc = LoadScenario(ResolveScenarioPath("grid3x3"));
  sc.policy = policy;
  sc.traffic.rate_per_lane = rate;
  sc.seed = seed;
  sc.timing.duration_s = duration_s;
  sc.timing.warmup_s = 0.0;
  sc.Validate();
  return sc;
}

RunConfig Kinematic() {
  RunConfig c;
  c.world = "kinematic";
  return c;
}

// The smallest gap x_leader - L_leader - x_follower between robots on one
// lane of one junction, or on the two sides of a link (the leader past the
// split, in the next junction's coordinate), over every step [m].
class LaneGaps final : public RunObserver {
 public:
  explicit LaneGaps(const std::vector<ChainedLink>& links) {
    for (const ChainedLink& l : links) into_[{l.to_junction, l.to_path}] = l;
  }
  void OnStep(const StepSample& s) override {
    std::map<std::pair<std::string, int>, std::vector<std::pair<double, double>>> lanes;
    for (const StepRobot& r : *s.robots)
      lanes[{r.report->junction, r.report->lane}].push_back(
          {r.report->state.x, r.record->params.length_m});
    for (auto& [lane, robots] : lanes) {
      std::sort(robots.begin(), robots.end());
      for (size_t i = 0; i + 1 < robots.size(); ++i)
        Note(robots[i + 1].first - robots[i + 1].second - robots[i].first, s.t);
      // The last robot here and the first behind it on the link into this lane.
      const auto link = into_.find(lane);
      if (link == into_.end() || robots.empty()) continue;
      const auto behind = lanes.find({link->second.from_junction, link->second.from_path});
      if (behind == lanes.end() || behind->second.empty()) continue;
      const double follower = std::max_element(behind->second.begin(), behind->second.end())->first;
      Note(robots.front().first + link->second.offset_m - robots.front().second - follower, s.t);
    }
  }
  double min_gap_m = 1e9;
  double at_s = 0.0;

 private:
  void Note(double gap, double t) {
    if (gap < min_gap_m) min_gap_m = gap, at_s = t;
  }
  std::map<std::pair<std::string, int>, ChainedLink> into_;
};

struct Case {
  std::string policy;
  double rate;
  std::string offsets = "in_phase";  // timing.coordination_offsets
};
void PrintTo(const Case& c, std::ostream* os) {
  *os << c.policy << " at " << c.rate << " " << c.offsets;
}

// Each junction's coordination instants, as the run tells its observers.
class Instants final : public RunObserver {
 public:
  void OnCoordination(double t, const CoordinationStats& s) override {
    EXPECT_DOUBLE_EQ(t, s.t);
    by_junction[s.junction].push_back(t);
  }
  std::map<std::string, std::vector<double>> by_junction;
};

class NetworkRun : public ::testing::TestWithParam<Case> {};

TEST_P(NetworkRun, EveryRobotCrossesItsJunctionsSafelyAndLeaves) {
  const Case c = GetParam();
  NetworkCache networks;
  ScenarioConfig sc = Grid(c.policy, c.rate, 3, 120.0);
  sc.timing.coordination_offsets.mode = c.offsets;
  PreparedRun run = PrepareRun(sc, Kinematic(), TestWorlds(), networks);
  ASSERT_TRUE(run.network->several_junctions());
  LaneGaps gaps(run.network->links);
  Instants instants;
  const auto dir = FreshTempDir("network_run");
  RunResult r;
  {
    OutputDirectory out((dir / "run").string(), OutputKind::kRun);
    const auto outputs = RunFileOutputs(out, run.spec);
    std::vector<RunObserver*> observers{&gaps, &instants};
    for (const auto& o : outputs) observers.push_back(o.get());
    r = Execute(run, observers);
    out.Commit();
  }
  // Every junction at its own offset + kT_c (docs/design.md §18.2): staggered,
  // junction i of the network at i mod 6 s.
  ASSERT_EQ(instants.by_junction.size(), 9u);
  for (size_t i = 0; i < run.network->network.junctions.size(); ++i) {
    const std::vector<double>& at =
        instants.by_junction[run.network->network.junctions[i].junction_id];
    const double offset = c.offsets == "staggered" ? static_cast<double>(i % 6) : 0.0;
    ASSERT_GT(at.size(), 20u);
    for (size_t k = 0; k < at.size(); ++k)
      EXPECT_DOUBLE_EQ(at[k], offset + 6.0 * static_cast<double>(k + (offset > 0 ? 0 : 1)));
  }
  const auto report = intman_check::CheckRunDirectory(dir / "run");
  EXPECT_TRUE(report.ok()) << intman_check::FormatReport(report);
  EXPECT_GT(report.hand_overs, 0u);
  EXPECT_GT(r.robots_admitted, 60);
  EXPECT_EQ(r.robots_admitted, static_cast<int>(run.stream.size()));
  EXPECT_EQ(r.safety_violations, 0) << r.first_violation;
  EXPECT_TRUE(r.completed);
  EXPECT_EQ(r.robots_exited, r.robots_admitted);
  EXPECT_EQ(r.solver.failures, 0) << r.solver.first_failure;
  EXPECT_GE(gaps.min_gap_m, -1e-9) << "at t = " << gaps.at_s;
  EXPECT_EQ(r.junctions.size(), 9u);
  // Each robot's legs: its route's junctions in order, the next one's arrival
  // at the instant it left the one before (the split is where its rear
  // leaves the zone), every leg entered and left.
  std::map<int, const TentativeRobot*> by_id;
  for (const TentativeRobot& t : run.stream) by_id[t.params.id] = &t;
  std::map<int, std::vector<const LegTimes*>> legs;
  for (const LegTimes& l : r.legs) legs[l.robot].push_back(&l);
  ASSERT_EQ(legs.size(), run.stream.size());
  int crossed_several = 0;
  for (const auto& [id, robot_legs] : legs) {
    const std::vector<RouteLeg>& route = by_id.at(id)->route;
    ASSERT_EQ(robot_legs.size(), route.size()) << "robot " << id;
    crossed_several += route.size() > 1;
    for (size_t i = 0; i < route.size(); ++i) {
      EXPECT_EQ(robot_legs[i]->junction, route[i].junction);
      EXPECT_EQ(robot_legs[i]->lane, route[i].lane);
      ASSERT_TRUE(robot_legs[i]->t_enter && robot_legs[i]->t_exit) << "robot " << id;
      EXPECT_LT(*robot_legs[i]->t_enter, *robot_legs[i]->t_exit);
      if (i > 0) EXPECT_NEAR(robot_legs[i]->t_arrival, *robot_legs[i - 1]->t_exit, 1e-6);
    }
  }
  EXPECT_GT(crossed_several, r.robots_admitted / 2);
}

INSTANTIATE_TEST_SUITE_P(
    Policies, NetworkRun,
    ::testing::Values(Case{"fcfs", 0.05}, Case{"cfifo", 0.05}, Case{"ttr", 0.05}, Case{"pdt", 0.05},
                      Case{"cdt", 0.05}, Case{"random", 0.05}, Case{"ocp", 0.05},
                      Case{"bestseq", 0.05}, Case{"fcfs", 0.12}, Case{"ttr", 0.12},
                      Case{"cdt", 0.12}, Case{"random", 0.12}, Case{"fcfs", 0.12, "staggered"},
                      Case{"ttr", 0.12, "staggered"}, Case{"ocp", 0.05, "staggered"}),
    [](const auto& info) {
      return info.param.policy + "_" + std::to_string(static_cast<int>(info.param.rate * 100)) +
             (info.param.offsets == "staggered" ? "_staggered" : "");
    });

// timing.coordination_offsets: a junction the network does not manage, and
// offsets on one junction, are refused in one line naming the field; the
// junctions named get their offset, the rest 0, echoed in summary.json.
TEST(NetworkRun, CoordinationOffsetsNameTheNetworksJunctions) {
  NetworkCache networks;
  ScenarioConfig sc = Grid("ttr", 0.05, 3, 30.0);
  sc.timing.coordination_offsets = {"by_junction", {{"B1", 3.0}, {"Z9", 1.0}}};
  try {
    PrepareRun(sc, Kinematic(), TestWorlds(), networks);
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("timing.coordination_offsets.Z9"), std::string::npos)
        << e.what();
  }
  sc.timing.coordination_offsets.by_junction_s.erase("Z9");
  const PreparedRun run = PrepareRun(sc, Kinematic(), TestWorlds(), networks);
  EXPECT_EQ(run.spec.coordination_offsets_s, (std::map<std::string, double>{{"B1", 3.0}}));
  sc.timing.coordination_offsets.by_junction_s["B1"] = 2.5;  // not on the plan grid
  EXPECT_THROW(sc.Validate(), InputError);

  const auto dir = FreshTempDir("network_run_offsets");
  std::ofstream(dir / "one.toml") << "name = \"one\"\nnetwork = \"@warehouse\"\n[timing]\n"
                                     "coordination_offsets = \"staggered\"\n";
  const auto one =
      RunCommand(IntmanExe() + " run --quiet --backend kinematic --scenario " +
                 (dir / "one.toml").string() + " --out " + (dir / "out").string() + " 2>&1");
  EXPECT_EQ(one.exit_code, 2) << one.output;
  EXPECT_NE(one.output.find("timing.coordination_offsets: for a network of several junctions"),
            std::string::npos)
      << one.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "out"));
  const auto bad = RunCommand(IntmanExe() +
                              " run --quiet --backend kinematic --scenario grid3x3 "
                              "--coordination-offsets B1 --out " +
                              (dir / "out").string() + " 2>&1");
  EXPECT_EQ(bad.exit_code, 2) << bad.output;
  EXPECT_NE(bad.output.find("--coordination-offsets: expected in_phase, staggered or"),
            std::string::npos)
      << bad.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "out"));
}

// phases.csv without its two timing columns (precedence_s, solve_s).
std::string Untimed(const std::filesystem::path& phases) {
  std::istringstream lines(Slurp(phases));
  std::string out;
  for (std::string line; std::getline(lines, line);) {
    std::vector<std::string> fields;
    std::istringstream row(line);
    for (std::string f; std::getline(row, f, ',');) fields.push_back(f);
    for (size_t i = 0; i < fields.size(); ++i)
      if (i != 5 && i != 6) out += fields[i] + ',';
    out += '\n';
  }
  return out;
}

TEST(NetworkRun, TheSameStreamGivesTheSameFiles) {
  const auto dir = FreshTempDir("network_run_same");
  for (const char* name : {"a", "b"}) {
    NetworkCache networks;
    PreparedRun run = PrepareRun(Grid("ttr", 0.08, 5, 60.0), Kinematic(), TestWorlds(), networks);
    OutputDirectory out((dir / name).string(), OutputKind::kRun);
    const auto outputs = RunFileOutputs(out, run.spec);
    std::vector<RunObserver*> observers;
    for (const auto& o : outputs) observers.push_back(o.get());
    Execute(run, observers);
    out.Commit();
  }
  for (const char* file : {"robots.csv", "legs.csv", "trajectories.csv"})
    EXPECT_EQ(Slurp(dir / "a" / file), Slurp(dir / "b" / file)) << file;
  EXPECT_EQ(Untimed(dir / "a" / "phases.csv"), Untimed(dir / "b" / "phases.csv"));
}

TEST(NetworkRun, TheStreamEntersAtTheBoundaryOnRoutesAlongTheLinks) {
  NetworkCache networks;
  const ScenarioConfig sc = Grid("ttr", 0.1, 9, 200.0);
  const auto network = networks.Get(sc, true);
  const std::vector<RouteLeg> entries = EntryPaths(network->network, network->links);
  // 3 x 3: 12 boundary roads of 2 lanes each.
  EXPECT_EQ(entries.size(), 24u);
  const std::vector<TentativeRobot> a = NetworkStream(sc, network->network, network->links, 9);
  const std::vector<TentativeRobot> b = NetworkStream(sc, network->network, network->links, 9);
  const std::vector<TentativeRobot> other = NetworkStream(sc, network->network, network->links, 10);
  ASSERT_EQ(a.size(), b.size());
  EXPECT_NE(a.size(), 0u);
  // About 24 lanes x 0.1/s x 200 s = 480.
  EXPECT_NEAR(static_cast<double>(a.size()), 480.0, 4 * std::sqrt(480.0));
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].params.id, static_cast<int>(i + 1));
    EXPECT_EQ(a[i].t_tentative, b[i].t_tentative);
    EXPECT_EQ(a[i].route, b[i].route);
    if (i > 0) EXPECT_LE(a[i - 1].t_tentative, a[i].t_tentative);
    EXPECT_EQ(a[i].route, OnwardRoute(a[i].route.front(), network->links));
    EXPECT_EQ(a[i].params.lane, a[i].route.front().lane);
  }
  EXPECT_NE(a.front().t_tentative, other.front().t_tentative);
}

// A hot-spot aisle (scenarios/grid3x3-hotspot.toml): traffic.entry_rates
// gives the lanes of the named entry edges their own rate; the other entries
// keep the scenario's. An edge where no robot enters is refused in one line,
// and so is the key on one junction.
TEST(NetworkRun, EntryRatesMakeAHotSpotAisle) {
  NetworkCache networks;
  ScenarioConfig sc = LoadScenario(ResolveScenarioPath("grid3x3-hotspot"));
  sc.timing.duration_s = 2000.0;
  sc.Validate();
  const auto network = networks.Get(sc, true);
  const std::vector<TentativeRobot> stream = NetworkStream(sc, network->network, network->links, 4);
  std::map<std::string, int> by_edge;
  for (const TentativeRobot& r : stream)
    ++by_edge[EdgeOfSumoLane(network->network.PathOf(r.route.front()).incoming_lane)];
  EXPECT_EQ(by_edge.size(), 12u);  // every boundary road
  for (const auto& [edge, n] : by_edge) {
    const double expected = (edge == "left1A1" || edge == "right1C1" ? 0.15 : 0.05) * 2 * 2000.0;
    EXPECT_NEAR(n, expected, 4 * std::sqrt(expected)) << edge;
  }
  sc.traffic.entry_rates["A1B1"] = 0.1;  // a link: no robot enters there
  try {
    NetworkStream(sc, network->network, network->links, 4);
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("edge 'A1B1' is not one where robots enter"),
              std::string::npos)
        << e.what();
  }
  const auto dir = FreshTempDir("network_run_entry_rates");
  std::ofstream(dir / "one.toml") << "name = \"one\"\nnetwork = \"@warehouse\"\n[traffic]\n"
                                     "entry_rates = { x = 0.1 }\n";
  const auto one =
      RunCommand(IntmanExe() + " run --quiet --backend kinematic --scenario " +
                 (dir / "one.toml").string() + " --out " + (dir / "out").string() + " 2>&1");
  EXPECT_EQ(one.exit_code, 2) << one.output;
  EXPECT_NE(one.output.find("traffic.entry_rates: for a network of several junctions"),
            std::string::npos)
      << one.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "out"));
}

// A network drawn by hand, not a grid: a four-way junction and two
// T-junctions on links of 20 m and 25 m, run as a user would (--network),
// checked by intman-check; robots cross one or two junctions.
TEST(NetworkRun, ANetworkDrawnByHandRunsAndPassesTheChecker) {
  const auto net = testing::HandDrawnNetwork();
  const auto dir = FreshTempDir("network_run_hand");
  const auto run =
      RunCommand(IntmanExe() + " run --quiet --backend kinematic --scenario grid3x3 --network " +
                 net.string() + " --duration 300 --warmup 10 --out " + (dir / "run").string());
  ASSERT_EQ(run.exit_code, 0) << run.output;
  const auto check = RunCommand(testing::CheckerExe() + " " + (dir / "run").string());
  EXPECT_EQ(check.exit_code, 0) << check.output;
  EXPECT_NE(check.output.find("hand-overs"), std::string::npos) << check.output;
  const std::string legs = Slurp(dir / "run" / "legs.csv");
  for (const char* junction : {",A,", ",B,", ",C,"})
    EXPECT_NE(legs.find(junction), std::string::npos) << junction;
  // phases.csv: a row per junction and instant, the junction last.
  const std::string phases = Slurp(dir / "run" / "phases.csv");
  EXPECT_EQ(phases.substr(0, phases.find('\n')),
            "k,t,n_provisional,n_scheduled,n_deferred,precedence_s,solve_s,objective_m,"
            "upper_bound_m,junction");
  for (const char* junction : {",A\n", ",B\n", ",C\n"})
    EXPECT_NE(phases.find(junction), std::string::npos) << junction;
}

// Spill-back at run level (docs/design.md §18.2, N4): on a row of three
// junctions A0 - B0 - C0 (links of 14 m), eastbound robots cross all three
// while C0's north-south traffic is saturated for the first 200 s. A queue
// forms on C0's eastbound approach and eastbound robots wait at B0's stop
// line (they are not planned out of B0 onto the link until C0 can take them)
// while B0's own cross traffic keeps crossing; nothing collides, the checker
// passes, nothing gridlocks, and once C0's demand stops the queue drains and
// the last eastbound robots cross at close to free flow.
TEST(NetworkRun, ASaturatedJunctionHoldsTheOneBehindItAndTheQueueDrains) {
  const auto dir = FreshTempDir("network_run_spill_back");
  const auto grid = RunCommand(IntmanExe() +
                               " network grid --quiet --columns 3 --rows 1 --link-length 14 "
                               "--boundary-length 7 --out " +
                               (dir / "row").string());
  ASSERT_EQ(grid.exit_code, 0) << grid.output;
  struct Vehicle {
    double depart;
    std::string edges;
  };
  std::vector<Vehicle> vehicles;
  for (double t = 0.5; t < 300.0; t += 5.0) vehicles.push_back({t, "left0A0 A0B0 B0C0 C0right0"});
  for (double t = 0.2; t < 200.0; t += 1.6) {  // C0 north-south, both ways: saturated
    vehicles.push_back({t, "bottom2C0 C0top2"});
    vehicles.push_back({t + 0.8, "top2C0 C0bottom2"});
  }
  for (double t = 1.0; t < 300.0; t += 9.0) vehicles.push_back({t, "bottom1B0 B0top1"});
  std::stable_sort(vehicles.begin(), vehicles.end(),
                   [](const Vehicle& a, const Vehicle& b) { return a.depart < b.depart; });
  {
    std::ofstream routes(dir / "spill.rou.xml");
    routes << "<routes>\n  <vType id=\"robot\" length=\"0.75\" width=\"0.69\" maxSpeed=\"1.5\" "
              "accel=\"2\" decel=\"2\"/>\n";
    for (size_t i = 0; i < vehicles.size(); ++i)
      routes << "  <vehicle id=\"r" << i + 1 << "\" type=\"robot\" depart=\"" << vehicles[i].depart
             << "\" departLane=\"0\" departSpeed=\"1\">\n    <route edges=\"" << vehicles[i].edges
             << "\"/>\n  </vehicle>\n";
    routes << "</routes>\n";
  }
  std::ofstream(dir / "spill.toml")
      << "name = \"spill\"\nnetwork = \"" << (dir / "row" / "row.net.xml").string()
      << "\"\nroutes = \"" << (dir / "spill.rou.xml").string()
      << "\"\npolicy = \"ttr\"\n[timing]\nduration_s = 300.0\n"
         "warmup_s = 10.0\n";
  const auto run = RunCommand(IntmanExe() + " run --quiet --backend kinematic --scenario " +
                              (dir / "spill.toml").string() + " --out " + (dir / "out").string());
  ASSERT_EQ(run.exit_code, 0) << run.output;
  const auto check = RunCommand(testing::CheckerExe() + " " + (dir / "out").string());
  EXPECT_EQ(check.exit_code, 0) << check.output;
  const auto summary = nlohmann::json::parse(Slurp(dir / "out" / "summary.json"));
  EXPECT_TRUE(summary["completed"].get<bool>());
  EXPECT_FALSE(summary["liveness"]["gridlock"].get<bool>());
  EXPECT_EQ(summary["robots_exited"], summary["robots_admitted"]);
  // The rows: eastbound robots waiting at B0's stop line while the link
  // ahead is full, and B0's cross traffic crossing meanwhile.
  std::istringstream rows(Slurp(dir / "out" / "trajectories.csv"));
  std::string line;
  std::getline(rows, line);
  std::map<std::string, int> waiting_at_c0;  // t -> eastbound robots on C0's approach
  std::set<std::string> held_at_b0;          // t at which one stood at B0's stop line
  std::set<std::string> crossing_b0;         // t at which a cross robot was in B0's zone
  while (std::getline(rows, line)) {
    std::vector<std::string> f;
    std::istringstream fields(line);
    for (std::string x; std::getline(fields, x, ',');) f.push_back(x);
    const double x = std::stod(f[3]), v = std::stod(f[4]);
    if (f[7] == "C0" && f[2] == "7" && x <= 0.0) ++waiting_at_c0[f[0]];
    if (f[7] == "B0" && f[2] == "7" && v < 1e-6 && x > -0.5 && x <= 1e-6) held_at_b0.insert(f[0]);
    if (f[7] == "B0" && f[2] == "5" && x > 0.0 && x < 2.8) crossing_b0.insert(f[0]);
  }
  int longest_queue = 0;
  for (const auto& [t, n] : waiting_at_c0) longest_queue = std::max(longest_queue, n);
  EXPECT_GE(longest_queue, 4) << "no queue formed on C0's eastbound approach";
  int crossed_while_held = 0;
  for (const std::string& t : held_at_b0) crossed_while_held += crossing_b0.count(t);
  EXPECT_GT(held_at_b0.size(), 10u) << "no eastbound robot waited at B0 for the full link";
  EXPECT_GT(crossed_while_held, 0) << "B0's cross traffic never crossed while eastbound waited";
  // After C0's demand stops, the last eastbound robots cross near free flow.
  std::istringstream legs(Slurp(dir / "out" / "robots.csv"));
  std::getline(legs, line);
  double last_eastbound_ttc = 0.0;
  while (std::getline(legs, line)) {
    std::vector<std::string> f;
    std::istringstream fields(line);
    for (std::string x; std::getline(fields, x, ',');) f.push_back(x);
    if (std::stod(f[6]) > 280.0 && f[1] == "7" && !f[10].empty())
      last_eastbound_ttc = std::stod(f[10]) - std::stod(f[6]);
  }
  EXPECT_GT(last_eastbound_ttc, 0.0);
  EXPECT_LT(last_eastbound_ttc, 60.0) << "the queue did not drain";
}

// A route file's route that starts where a link leads on (A1 -> A0 is the
// link from A1 into A0) is refused before the run, in one line naming it.
TEST(NetworkRun, ARouteFromTheMiddleOfTheNetworkIsRefused) {
  const auto dir = FreshTempDir("network_run_mid_route");
  std::ofstream(dir / "mid.rou.xml")
      << "<routes>\n  <vType id=\"robot\" length=\"0.75\" width=\"0.69\" maxSpeed=\"1.5\" "
         "accel=\"2\" decel=\"2\"/>\n"
         "  <vehicle id=\"r1\" type=\"robot\" depart=\"1.0\" departLane=\"0\" "
         "departSpeed=\"0.5\">\n    <route edges=\"A1A0 A0bottom0\"/>\n  </vehicle>\n</routes>\n";
  std::ofstream(dir / "mid.toml") << "name = \"mid\"\nnetwork = \"@grid3x3\"\nroutes = \""
                                  << (dir / "mid.rou.xml").string()
                                  << "\"\n[timing]\nduration_s = 100.0\nwarmup_s = 10.0\n";
  const auto r =
      RunCommand(IntmanExe() + " run --quiet --backend kinematic --scenario " +
                 (dir / "mid.toml").string() + " --out " + (dir / "out").string() + " 2>&1");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("where a link leads on"), std::string::npos) << r.output;
  EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "out"));
}

TEST(NetworkRun, TheCommandLineRunsAGrid) {
  const auto dir = FreshTempDir("network_run_cli");
  const auto ok =
      RunCommand(IntmanExe() +
                 " run --quiet --backend kinematic --scenario grid3x3 --duration 60 --warmup 10 "
                 "--out " +
                 (dir / "grid").string());
  ASSERT_EQ(ok.exit_code, 0) << ok.output;
  const std::string legs = Slurp(dir / "grid" / "legs.csv");
  EXPECT_NE(legs.find(",B1,"), std::string::npos) << "no robot crossed the middle junction";
}

// The sumo-native baseline on the grid (docs/design.md §18.4): SUMO's own
// junction logic drives every robot along its route of many edges; the run
// records a leg per junction from where SUMO has the robot past each split,
// and the checker finds the files consistent with themselves and with the
// links (what it counts otherwise is SUMO's doing, as on one junction).
TEST(NetworkRun, SumoNativeDrivesTheGridAndItsRecordIsConsistent) {
  const auto dir = FreshTempDir("network_run_native");
  const auto run = RunCommand(IntmanExe() +
                              " run --quiet --backend sumo --policy sumo-native --scenario grid3x3 "
                              "--rate 0.05 --duration 150 --warmup 10 --seed 3 --out " +
                              (dir / "native").string() + " 2>/dev/null");
  ASSERT_TRUE(run.exit_code == 0 || run.exit_code == 3) << run.output;  // 3: unsafe, SUMO's
  const auto report = intman_check::CheckRunDirectory(dir / "native");
  using intman_check::Kind;
  for (Kind kind : {Kind::kConsistency, Kind::kEventTimes, Kind::kSpeedBound, Kind::kAccelBound,
                    Kind::kProvisionalEntry, Kind::kStopping, Kind::kTracking, Kind::kMissingData})
    EXPECT_EQ(report.count(kind), 0u) << intman_check::KindName(kind) << "\n"
                                      << intman_check::FormatReport(report);
  EXPECT_GT(report.hand_overs, 50u);
  std::ifstream summary_file(dir / "native" / "summary.json");
  const auto summary = nlohmann::json::parse(summary_file);
  EXPECT_EQ(summary["policy"], "sumo-native");
  EXPECT_EQ(summary["junctions"].size(), 9u);
  EXPECT_EQ(summary["liveness"]["robots_in_network_at_end"], 0);
  EXPECT_EQ(summary["robots_exited"], summary["robots_generated"]);
  // Legs: every robot's route, one leg starting where the one before ends.
  const std::string legs = Slurp(dir / "native" / "legs.csv");
  const std::string robots = Slurp(dir / "native" / "robots.csv");
  EXPECT_GT(std::count(legs.begin(), legs.end(), '\n'),
            std::count(robots.begin(), robots.end(), '\n') + 50);
  EXPECT_TRUE(std::filesystem::exists(dir / "native" / "junctions.json"));
}

}  // namespace
}  // namespace intman
