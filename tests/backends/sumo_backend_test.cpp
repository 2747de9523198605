// The SUMO backend against the real SUMO 1.15 (libsumo in-process, libtraci
// against a sumo child process): it follows the plans exactly, admits robots
// as (6) says, registers junction collisions, reproduces the kinematic run,
// and handles libsumo's one-simulation-per-process limit.
//
// Tests whose names contain "Long" run full 300 s streams; the ASan preset
// leaves them out (CMakePresets.json), the release suite runs them.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <pugixml.hpp>
#include <random>
#include <set>
#include <sstream>
#include <thread>
#include <vector>

#include "intman_check/checker.hpp"
#include "network/lane_path_shape.hpp"
#include "network/sumo_network.hpp"
#include "run_helpers.hpp"
#include "sumo/sumo_backend.hpp"

namespace intman {
namespace {

using testing::FreshTempDir;
using testing::IntmanExe;
using testing::RunCommand;
using testing::WarehouseNetwork;

// --- reading run outputs (plain CSV with a header line) ----------------------

struct Table {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  int col(const std::string& name) const {
    for (size_t i = 0; i < header.size(); ++i)
      if (header[i] == name) return static_cast<int>(i);
    throw std::runtime_error("no column " + name);
  }
};

std::vector<std::string> SplitCsv(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream ss(line);
  std::string cell;
  while (std::getline(ss, cell, ',')) out.push_back(cell);
  if (!line.empty() && line.back() == ',') out.push_back("");
  return out;
}

Table ReadCsv(const std::filesystem::path& p) {
  std::ifstream in(p);
  Table t;
  std::string line;
  if (!std::getline(in, line)) throw std::runtime_error("empty " + p.string());
  t.header = SplitCsv(line);
  while (std::getline(in, line)) t.rows.push_back(SplitCsv(line));
  return t;
}

nlohmann::json Summary(const std::filesystem::path& dir) {
  std::ifstream in(dir / "summary.json");
  return nlohmann::json::parse(in);
}

std::string IntmanRun(const std::string& args) { return IntmanExe() + " run --quiet " + args; }

// max |x - x_plan| over every row of trajectories.csv, read back from the file.
double MaxTrackingError(const std::filesystem::path& dir, size_t* rows = nullptr) {
  const Table t = ReadCsv(dir / "trajectories.csv");
  const int cx = t.col("x"), cp = t.col("x_plan");
  double worst = 0.0;
  for (const auto& r : t.rows)
    worst = std::max(worst, std::abs(std::stod(r[cx]) - std::stod(r[cp])));
  if (rows) *rows = t.rows.size();
  return worst;
}

void ExpectCheckerPasses(const std::filesystem::path& dir) {
  const auto report = intman_check::CheckRunDirectory(dir);
  EXPECT_EQ(report.total_violations(), 0u) << intman_check::FormatReport(report);
}

// --- tracking ----------------------------------------------------------------

// (plan step h, stream length): 300 s at h = 1; at h = 0.1 the suite runs 90 s
// (the 300 s stream takes several minutes there: run it by hand, see README).
class SumoTrackingLong : public ::testing::TestWithParam<std::pair<double, int>> {};

TEST_P(SumoTrackingLong, FollowsEveryPlanToAMicrometre) {
  const auto [h, duration] = GetParam();
  const auto out = FreshTempDir("sumo_tracking_" + std::to_string(static_cast<int>(h * 10))) / "o";
  const auto r = RunCommand(
      IntmanRun("--backend sumo --scenario sim-2 --policy ttr --rate 0.2 --seed 4 --duration " +
                std::to_string(duration) + " --warmup 30 --plan-step " + std::to_string(h) +
                (h < 1 ? " --horizon 30" : "") + " --out " + out.string()));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  size_t rows = 0;
  const double worst = MaxTrackingError(out, &rows);
  EXPECT_LE(worst, 1e-6);
  EXPECT_GT(rows, static_cast<size_t>(duration) * 300);  // a real stream, not a few robots
  const auto s = Summary(out);
  EXPECT_EQ(s["backend"], "sumo");
  EXPECT_EQ(s["world_collisions"], 0);
  EXPECT_LE(s["max_tracking_error_m"].get<double>(), 1e-6);
  EXPECT_GT(s["robots_admitted"].get<int>(), duration);
  ExpectCheckerPasses(out);
  std::cout << "plan step " << h << " s: max |x_sumo - x_plan| = " << worst << " m over " << rows
            << " rows\n";
}

INSTANTIATE_TEST_SUITE_P(PlanSteps, SumoTrackingLong,
                         ::testing::Values(std::pair{1.0, 300}, std::pair{0.1, 90}));

// --- equivalence with the kinematic world ----------------------------------

TEST(SumoBackend, GivesTheKinematicRunsRobotsCsvOnAGeneratedScenario) {
  const auto dir = FreshTempDir("sumo_equivalence");
  // One generated scenario directory: both backends read its robots.rou.xml.
  const auto gen = RunCommand(IntmanExe() +
                              " scenario generate --quiet --scenario sim-6 --seeds 9 --set "
                              "timing.duration_s=120 --set timing.warmup_s=30 --out " +
                              (dir / "grid").string());
  ASSERT_EQ(gen.exit_code, 0) << gen.output;
  const auto manifest = ReadCsv(dir / "grid" / "manifest.csv");
  ASSERT_EQ(manifest.rows.size(), 1u);
  const std::string scenario = (dir / "grid" / manifest.rows[0][manifest.col("path")]).string();
  const std::string args = "--scenario " + scenario + " --policy pdt --out ";
  const auto rs = RunCommand(IntmanRun("--backend sumo " + args + (dir / "sumo").string()));
  ASSERT_EQ(rs.exit_code, 0) << rs.output;
  const auto rk = RunCommand(IntmanRun("--backend kinematic " + args + (dir / "kin").string()));
  ASSERT_EQ(rk.exit_code, 0) << rk.output;
  const Table a = ReadCsv(dir / "sumo" / "robots.csv");
  const Table b = ReadCsv(dir / "kin" / "robots.csv");
  ASSERT_EQ(a.header, b.header);
  ASSERT_EQ(a.rows.size(), b.rows.size());
  ASSERT_GT(a.rows.size(), 30u);
  double worst = 0.0;
  for (size_t i = 0; i < a.rows.size(); ++i) {
    ASSERT_EQ(a.rows[i].size(), b.rows[i].size());
    for (size_t c = 0; c < a.rows[i].size(); ++c) {
      const std::string &x = a.rows[i][c], &y = b.rows[i][c];
      if (x.empty() || y.empty()) {
        EXPECT_EQ(x, y) << "robot " << a.rows[i][0] << " " << a.header[c];
        continue;
      }
      const double e = std::abs(std::stod(x) - std::stod(y));
      worst = std::max(worst, e);
      EXPECT_LE(e, 1e-6) << "robot " << a.rows[i][0] << " " << a.header[c];
    }
  }
  std::cout << "robots.csv, sumo vs kinematic: largest difference " << worst << "\n";
  ExpectCheckerPasses(dir / "sumo");
}

// --- admission by (6) ---------------------------------------------------------

// The follower's stopping distance on its first plan's grid, computed here on
// its own: brake at umin on a first step to the next multiple of h, then on
// steps of h, each step's deceleration capped so the speed does not go below 0.
double GridStop(double v, double t, double h, double umin) {
  double first = (std::floor(t / h + 1e-9) + 1.0) * h - t;
  double d = 0.0;
  for (double len = first; v > 0.0; len = h) {
    const double u = std::max(umin, -v / len);
    d += v * len + 0.5 * u * len * len;
    v += u * len;
    if (v < 1e-15) v = 0.0;
  }
  return d;
}

// A robot that (6) admits 0.5 mm behind a stopped leader: SUMO's safe speed,
// which keeps 1 mm of the gap, refused it until the backend set
// --emergency-insert (the run ended with a WorldError at t = 138.9 s).
TEST(SumoBackend, InsertsARobotThatSixAdmitsAHalfMillimetreBehindItsLeader) {
  const auto out = FreshTempDir("sumo_tight_insertion") / "o";
  const auto r = RunCommand(IntmanRun(
      "--backend sumo --scenario sim-2 --policy fcfs --rate 0.14 --seed 5 --out " + out.string()));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(r.output.find("emergency"), std::string::npos) << r.output;  // filtered
  const Table robots = ReadCsv(out / "robots.csv");
  const int c_id = robots.col("robot"), c_arrival = robots.col("t_arrival");
  bool found = false;
  for (const auto& row : robots.rows)
    if (row[c_id] == "123") found = std::abs(std::stod(row[c_arrival]) - 138.9) < 1e-9;
  EXPECT_TRUE(found) << "robot 123 entered at 138.9 s";
  ExpectCheckerPasses(out);
}

// A robot admitted at 0.001 m/s, 0.51 mm behind a leader creeping at 4.5e-6
// m/s: SUMO's safe speed is 0, and --emergency-insert compares the emergency
// stopping distance with the vehicle type's brake gap, equal in exact
// arithmetic at tau = 0. With tau = 0 rounding refused robot 280 at t = 320.9 s
// (and two more robots in the Sim-2 campaign); the backend's tau of 1e-9 s
// breaks the tie.
TEST(SumoBackend, InsertsARobotAtAHalfMillimetreBehindACreepingLeader) {
  const auto out = FreshTempDir("sumo_tie_insertion") / "o";
  const auto r = RunCommand(IntmanRun(
      "--backend sumo --scenario sim-2 --policy fcfs --rate 0.14 --seed 83 --out " + out.string()));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const Table robots = ReadCsv(out / "robots.csv");
  const int c_id = robots.col("robot"), c_arrival = robots.col("t_arrival");
  bool found = false;
  for (const auto& row : robots.rows)
    if (row[c_id] == "280") found = std::abs(std::stod(row[c_arrival]) - 320.9) < 1e-9;
  EXPECT_TRUE(found) << "robot 280 entered at 320.9 s";
  ExpectCheckerPasses(out);
}

TEST(SumoBackend, InsertsEveryRobotAtTheFirstStepAtWhichSixHolds) {
  const auto dir = FreshTempDir("sumo_admission");
  const auto out = dir / "o";
  const auto tripinfo = dir / "tripinfo.xml";
  const double h = 1.0, dt = 0.1, umin = -2.0;
  const auto r = RunCommand(
      IntmanRun("--backend sumo --scenario sim-2 --policy ttr --rate 0.3 --seed 13 --duration 120 "
                "--warmup 30 --out " +
                out.string() + " -- --tripinfo-output " + tripinfo.string() + " --precision 6"));
  ASSERT_EQ(r.exit_code, 0) << r.output;

  const Table robots = ReadCsv(out / "robots.csv");
  const Table traj = ReadCsv(out / "trajectories.csv");
  // The run's own geometry: x = 0 at the (padded) conflict zone entry, and the
  // lane's rear-end clearance on top of L_j.
  std::map<int, std::pair<double, double>> lane_d_g;
  {
    std::ifstream g(out / "geometry.json");
    const nlohmann::json geometry = nlohmann::json::parse(g);
    for (const auto& lane : geometry["lanes"])
      lane_d_g[lane["id"].get<int>()] = {lane["approach_length"].get<double>(),
                                         lane["rear_end_clearance"].get<double>()};
  }
  struct Row {
    double x, v;
  };
  std::map<std::pair<long long, int>, Row> at;  // (step, robot) -> state
  for (const auto& row : traj.rows)
    at[{std::llround(std::stod(row[traj.col("t")]) / dt), std::stoi(row[traj.col("robot")])}] = {
        std::stod(row[traj.col("x")]), std::stod(row[traj.col("v")])};

  // SUMO's own record of every insertion: at the run's admission time, at the
  // state the plan has one step later.
  pugi::xml_document trips;
  ASSERT_TRUE(trips.load_file(tripinfo.c_str()));
  std::map<int, pugi::xml_node> trip_of;
  for (auto t : trips.child("tripinfos").children("tripinfo"))
    trip_of[std::stoi(std::string(t.attribute("id").value()).substr(1))] = t;

  std::map<int, int> previous_on_lane;  // lane -> last robot admitted
  struct Rec {
    int id, lane;
    double length, t_tentative, t_arrival;
  };
  std::vector<Rec> recs;
  for (const auto& row : robots.rows)
    recs.push_back({std::stoi(row[robots.col("robot")]), std::stoi(row[robots.col("lane")]),
                    std::stod(row[robots.col("length")]), std::stod(row[robots.col("t_tentative")]),
                    std::stod(row[robots.col("t_arrival")])});
  std::map<int, Rec> by_id;
  for (const auto& rec : recs) by_id[rec.id] = rec;
  std::stable_sort(recs.begin(), recs.end(),
                   [](const Rec& a, const Rec& b) { return a.t_arrival < b.t_arrival; });

  int checked = 0, delayed_by_six = 0, later_than_continuous = 0;
  for (const Rec& f : recs) {
    const long long n = std::llround(f.t_arrival / dt);
    ASSERT_TRUE(at.count({n, f.id})) << "robot " << f.id;
    const Row entry = at.at({n, f.id});
    const double d = lane_d_g.at(f.lane).first, clearance = lane_d_g.at(f.lane).second;
    EXPECT_NEAR(entry.x, -d, 1e-9) << "robot " << f.id;
    ASSERT_TRUE(trip_of.count(f.id)) << "SUMO has no tripinfo for robot " << f.id;
    EXPECT_NEAR(trip_of[f.id].attribute("depart").as_double(), f.t_arrival, 1e-6) << f.id;
    if (at.count({n + 1, f.id}))
      EXPECT_NEAR(trip_of[f.id].attribute("departPos").as_double(), at.at({n + 1, f.id}).x + d,
                  1e-5)
          << f.id;
    auto prev = previous_on_lane.find(f.lane);
    if (prev != previous_on_lane.end()) {
      const Rec& l = by_id.at(prev->second);
      auto six = [&](long long step, Row follower, double t) -> std::pair<double, double> {
        auto it = at.find({step, l.id});
        if (it == at.end()) return {1e9, 1e9};  // the leader has left the RoI
        const Row lead = it->second;
        const double gap = lead.x - l.length - clearance - follower.x;
        const double lead_stop = lead.v * lead.v / (2 * -umin);
        return {std::min(gap, gap + lead_stop - GridStop(follower.v, t, h, umin)),
                std::min(gap, gap + lead_stop - follower.v * follower.v / (2 * -umin))};
      };
      // (6) holds at insertion, on SUMO's states...
      const auto [grid, continuous] = six(n, entry, f.t_arrival);
      EXPECT_GE(grid, -1e-9) << "robot " << f.id << " admitted against " << l.id;
      EXPECT_GE(continuous, -1e-9) << "robot " << f.id;
      // ...and did not hold one step earlier, unless the robot was not due yet
      // or its leader was not in yet.
      const double t_before = f.t_arrival - dt;
      if (t_before >= f.t_tentative - 1e-9 && l.t_arrival <= t_before + 1e-9) {
        ++delayed_by_six;
        const Row entry_before{-d, entry.v};
        const auto [grid_before, cont_before] = six(n - 1, entry_before, t_before);
        EXPECT_LT(grid_before, 0.0) << "robot " << f.id << " could have entered at " << t_before;
        if (cont_before >= 0.0) ++later_than_continuous;
      }
      ++checked;
    }
    previous_on_lane[f.lane] = f.id;
  }
  EXPECT_GT(checked, 100);
  EXPECT_GT(delayed_by_six, 10);  // the rate is high enough that (6) really delays robots
  std::cout << checked << " followers checked; " << delayed_by_six << " waited for (6); "
            << later_than_continuous
            << " of them entered later than the continuous form of (6) alone would allow\n";
}

// --- collisions: none for any heuristic, and SUMO does register them --------

TEST(SumoBackendLong, NoCollisionForAnyHeuristicPolicyAndRate) {
  for (const std::string policy : {"fcfs", "cfifo", "ttr", "pdt", "cdt", "random"}) {
    for (const std::string rate : {"0.05", "0.1", "0.2", "0.3"}) {
      const auto out = FreshTempDir("sumo_matrix_" + policy + "_" + rate) / "o";
      const auto r = RunCommand(
          IntmanRun("--backend sumo --scenario sim-2 --policy " + policy + " --rate " + rate +
                    " --seed 21 --duration 120 --warmup 30 --out " + out.string()));
      ASSERT_EQ(r.exit_code, 0) << policy << " " << rate << ": " << r.output;
      const auto s = Summary(out);
      EXPECT_EQ(s["world_collisions"], 0) << policy << " " << rate;
      EXPECT_EQ(s["safety_violations"], 0) << policy << " " << rate;
      EXPECT_EQ(ReadCsv(out / "collisions.csv").rows.size(), 0u) << policy << " " << rate;
      ExpectCheckerPasses(out);
    }
  }
}

// A plan from (x0, v0) at t0 with the accelerations u on steps of h.
Trajectory Plan(double t0, RobotState start, const std::vector<double>& u, double h) {
  std::vector<double> nodes;
  for (size_t k = 0; k <= u.size(); ++k) nodes.push_back(t0 + static_cast<double>(k) * h);
  return Trajectory::FromControls(nodes, start, u);
}

TEST(SumoBackend, SumoRegistersACollisionInsideTheJunction) {
  const auto net = LoadSumoIntersection(WarehouseNetwork().string());
  SumoBackendOptions o;
  o.net_file = WarehouseNetwork().string();
  o.step_s = 0.1;
  auto world = MakeSumoBackend(net, o);
  // Lanes 1 (north, straight) and 3 (east, straight) conflict (docs/design.md §2.4):
  // lane 1's path crosses lane 3's 0.35 m after entering the junction, lane
  // 3's crosses lane 1's after 2.45 m. At 1.2 m/s, robot 1 entering 1.75 s
  // after robot 2 makes them meet at the crossing.
  ASSERT_TRUE(net.geometry.Conflict(1, 3));
  const double v = 1.2, d = net.geometry.lane(1).approach_length_m;
  const RobotParams a{1, 1, 0.75, 1.5, -2.0, 2.0, 1.0};
  const RobotParams b{2, 3, 0.75, 1.5, -2.0, 2.0, 1.0};
  std::map<int, Trajectory> plans;
  std::map<int, const Trajectory*> refs;
  const RunClock clock(world->clock());
  WorldSample sample = world->Start(clock);
  world->Admit(b, {-d, v}, {});
  plans.emplace(2, Plan(0.0, {-d, v}, std::vector<double>(300, 0.0), 0.1));
  refs[2] = &plans.at(2);
  std::vector<WorldCollision> seen;
  for (int n = 0; n < 250 && seen.empty(); ++n) {
    if (n == 17) {  // 1.7 s, then 0.05 s more of travel folded into the start
      world->Admit(a, {-d, v}, {});
      plans.emplace(1, Plan(sample.t_s, {-d, v}, std::vector<double>(300, 0.0), 0.1));
      refs[1] = &plans.at(1);
    }
    sample = world->Step(refs, 0.1 * (n + 1));
    for (const auto& c : sample.collisions) seen.push_back(c);
  }
  ASSERT_FALSE(seen.empty()) << "SUMO registered no collision between robots 1 and 2";
  EXPECT_TRUE((seen[0].robot == 1 && seen[0].other == 2) ||
              (seen[0].robot == 2 && seen[0].other == 1));
  EXPECT_EQ(seen[0].lane.rfind(':', 0), 0u) << "not inside the junction: " << seen[0].lane;
  std::cout << "SUMO: " << seen[0].type << " collision of robots " << seen[0].robot << " and "
            << seen[0].other << " on " << seen[0].lane << " at t = " << seen[0].t << " s\n";
  world->Shutdown();
}

TEST(SumoBackend, FollowsRandomAccelerationsExactly) {
  const auto net = LoadSumoIntersection(WarehouseNetwork().string());
  SumoBackendOptions o;
  o.net_file = WarehouseNetwork().string();
  o.step_s = 0.1;
  auto world = MakeSumoBackend(net, o);
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> accel(-2.0, 2.0);
  // One robot per lane, each with its own random piecewise-constant plan that
  // stays within 0 <= v <= 1.5; plan step = the simulation step.
  const RunClock clock(world->clock());
  WorldSample sample = world->Start(clock);
  EXPECT_EQ(sample.t_s, 0.0);
  std::map<int, Trajectory> plans;
  for (const auto& lane : net.geometry.lanes()) {
    std::vector<double> u;
    double v = 0.5;
    for (int k = 0; k < 300; ++k) {
      double a = accel(rng);
      if (v + a * 0.1 < 0) a = -v / 0.1;
      if (v + a * 0.1 > 1.5) a = (1.5 - v) / 0.1;
      v += a * 0.1;
      u.push_back(a);
    }
    const RobotParams p{lane.id, lane.id, 0.75, 1.5, -2.0, 2.0, 1.0};
    const RobotReport entry = world->Admit(p, {-lane.approach_length_m, 0.5}, {});
    EXPECT_EQ(entry.id, lane.id);
    EXPECT_EQ(entry.state.x, -lane.approach_length_m);
    ASSERT_TRUE(entry.pose.has_value());
    plans.emplace(lane.id, Plan(0.0, {-lane.approach_length_m, 0.5}, u, 0.1));
  }
  std::map<int, const Trajectory*> refs;
  for (auto& [id, p] : plans) refs[id] = &p;
  // SUMO's poses are LanePathShape's (network/lane_path_shape.hpp) at the
  // reported lane coordinate, on every lane, bends included.
  std::map<int, LanePathShape> shapes;
  for (const SumoLanePath& path : net.paths) shapes.emplace(path.id, LanePathShape(path));
  double worst_x = 0.0, worst_v = 0.0, worst_pos = 0.0, worst_heading = 0.0;
  int reports = 0;
  for (int n = 0; n < 300; ++n) {
    sample = world->Step(refs, 0.1 * (n + 1));
    EXPECT_NEAR(sample.t_s, 0.1 * (n + 1), 1e-9);
    for (const auto& rep : sample.robots) {
      const RobotState s = plans.at(rep.id).At(sample.t_s);
      worst_x = std::max(worst_x, std::abs(rep.state.x - s.x));
      worst_v = std::max(worst_v, std::abs(rep.state.v - s.v));
      ASSERT_TRUE(rep.pose.has_value());
      const PlanePose mine = shapes.at(rep.lane).PoseAt(
          rep.state.x - net.geometry.lane(rep.lane).zone_entry_offset_m, 0.75);
      worst_pos =
          std::max(worst_pos, std::hypot(mine.x_m - rep.pose->x_m, mine.y_m - rep.pose->y_m));
      const double dh = std::fmod(std::abs(mine.heading_deg - rep.pose->heading_deg), 360.0);
      worst_heading = std::max(worst_heading, std::min(dh, 360.0 - dh));
      ++reports;
    }
  }
  std::cout << fmt::format(
      "LanePathShape vs SUMO over {} poses: position within {:.2e} m, heading within {:.2e} deg\n",
      reports, worst_pos, worst_heading);
  EXPECT_LE(worst_pos, 1e-6);
  EXPECT_LE(worst_heading, 1e-4);
  EXPECT_GT(reports, 1000);
  EXPECT_LE(worst_x, 1e-9);
  EXPECT_LE(worst_v, 1e-9);
}

TEST(SumoBackend, OneLibsumoSimulationPerProcessAndANewOneAfterShutdown) {
  const auto net = LoadSumoIntersection(WarehouseNetwork().string());
  SumoBackendOptions o;
  o.net_file = WarehouseNetwork().string();
  o.step_s = 0.1;
  auto first = MakeSumoBackend(net, o);
  EXPECT_THROW(MakeSumoBackend(net, o), std::logic_error);
  first->Shutdown();
  auto second = MakeSumoBackend(net, o);  // libsumo can start again
  const RunClock clock(second->clock());
  EXPECT_EQ(second->Start(clock).t_s, 0.0);
  EXPECT_NEAR(second->Step({}, 0.1).t_s, 0.1, 1e-12);
  second.reset();  // the destructor shuts SUMO down too
  auto third = MakeSumoBackend(net, o);
  EXPECT_EQ(third->name(), "sumo (libsumo)");
}

TEST(SumoBackend, SumoRejectsABadOptionWithAnInputError) {
  const auto net = LoadSumoIntersection(WarehouseNetwork().string());
  SumoBackendOptions o;
  o.net_file = WarehouseNetwork().string();
  o.extra_args = {"--no-such-option", "1"};
  EXPECT_THROW(MakeSumoBackend(net, o), std::exception);
  o.extra_args.clear();
  EXPECT_NO_THROW(MakeSumoBackend(net, o));  // the failed start left nothing behind
}

// --- TraCI: the same run against a sumo started separately -------------------

// Starts `sumo` in the background on `net_file`, as the libsumo run would
// (step 0.1 s, `seed`), serving TraCI; returns its port, or 0 if it did not start.
int StartSumoServer(const std::string& net_file, int seed, const std::filesystem::path& log) {
  std::random_device rd;
  const int port = 20000 + static_cast<int>(rd() % 30000);
  SumoBackendOptions o;
  o.net_file = net_file;
  o.step_s = 0.1;
  o.seed = seed;
  std::string cmd;
  for (const auto& a : SumoCommandLine(o)) cmd += "'" + a + "' ";
  cmd += "--remote-port " + std::to_string(port) + " > " + log.string() + " 2>&1 &";
  return std::system(cmd.c_str()) == 0 ? port : 0;
}

std::string FileText(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

TEST(SumoBackend, OverTraciGivesTheLibsumoRun) {
  const auto dir = FreshTempDir("sumo_traci");
  const int port = StartSumoServer(WarehouseNetwork().string(), 3, dir / "sumo.log");
  ASSERT_GT(port, 0);
  const std::string args =
      "--scenario sim-2 --policy cdt --rate 0.1 --seed 3 --duration 60 "
      "--warmup 10 --out ";
  const auto rt = RunCommand(IntmanRun("--traci localhost:" + std::to_string(port) + " " + args +
                                       (dir / "traci").string()));
  ASSERT_EQ(rt.exit_code, 0) << rt.output;
  EXPECT_NE(Summary(dir / "traci")["backend_detail"].get<std::string>().find("TraCI"),
            std::string::npos);
  const auto rl = RunCommand(IntmanRun(args + (dir / "libsumo").string()));
  ASSERT_EQ(rl.exit_code, 0) << rl.output;
  const std::string traci_robots = FileText(dir / "traci" / "robots.csv");
  EXPECT_EQ(traci_robots, FileText(dir / "libsumo" / "robots.csv"));
  EXPECT_GT(traci_robots.size(), 500u);
}

// A network over TraCI: robots on routes of many edges, handed from junction
// to junction, give the files of the libsumo run (issue 32, item 4).
TEST(SumoBackend, OverTraciANetworkGivesTheLibsumoRun) {
  const auto dir = FreshTempDir("sumo_traci_grid");
  const int port =
      StartSumoServer((testing::BinaryDir() / "sumo_net" / "grid3x3" / "grid3x3.net.xml").string(),
                      5, dir / "sumo.log");
  ASSERT_GT(port, 0);
  const std::string args =
      "--scenario grid3x3 --policy cdt --rate 0.1 --seed 5 --duration 60 --warmup 10 --out ";
  const auto rt = RunCommand(IntmanRun("--traci localhost:" + std::to_string(port) + " " + args +
                                       (dir / "traci").string()));
  ASSERT_EQ(rt.exit_code, 0) << rt.output;
  EXPECT_NE(Summary(dir / "traci")["backend_detail"].get<std::string>().find("TraCI"),
            std::string::npos);
  const auto rl = RunCommand(IntmanRun(args + (dir / "libsumo").string()));
  ASSERT_EQ(rl.exit_code, 0) << rl.output;
  for (const char* file : {"robots.csv", "legs.csv", "collisions.csv"}) {
    SCOPED_TRACE(file);
    EXPECT_EQ(FileText(dir / "traci" / file), FileText(dir / "libsumo" / file));
  }
  const auto legs = ReadCsv(dir / "traci" / "legs.csv");
  std::set<std::string> junctions;
  for (const auto& row : legs.rows)
    junctions.insert(row.at(static_cast<size_t>(legs.col("junction"))));
  EXPECT_GE(junctions.size(), 4u);  // robots crossed several junctions
  EXPECT_EQ(ReadCsv(dir / "traci" / "collisions.csv").rows.size(), 0u);
}

TEST(SumoBackend, PassesSumoOptionsThroughAndKeepsSumosOwnOutputs) {
  const auto dir = FreshTempDir("sumo_passthrough");
  const auto r =
      RunCommand(IntmanRun("--scenario default --duration 30 --warmup 5 --out " +
                           (dir / "o").string() + " -- --fcd-output " + (dir / "fcd.xml").string() +
                           " --tripinfo-output " + (dir / "trip.xml").string()));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  pugi::xml_document fcd, trip;
  ASSERT_TRUE(fcd.load_file((dir / "fcd.xml").c_str()));
  ASSERT_TRUE(trip.load_file((dir / "trip.xml").c_str()));
  const auto n_exited = Summary(dir / "o")["robots_exited"].get<size_t>();
  size_t trips = 0;
  for ([[maybe_unused]] auto t : trip.child("tripinfos").children("tripinfo")) ++trips;
  EXPECT_EQ(trips, n_exited);
  EXPECT_GT(trips, 3u);
  EXPECT_TRUE(fcd.child("fcd-export").child("timestep"));
}

TEST(SumoBackend, OptionsThatNeedSumoAreRejectedOnTheKinematicBackend) {
  const auto r = RunCommand(IntmanRun("--backend kinematic --traci localhost:1 --out x"));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("--traci: only with --backend sumo"), std::string::npos) << r.output;
  const auto bad = RunCommand(IntmanRun("--traci nohostport --out x"));
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.output.find("HOST:PORT"), std::string::npos) << bad.output;
}

}  // namespace
}  // namespace intman
