// Faults injected into a world (docs/design.md §17): a stalled robot brakes at
// its braking bound to a standstill and stays there for the stall; a lagging
// one reaches the fraction of its commanded acceleration and of its speed
// bound; the same on the kinematic world and on SUMO (one layer over the
// world contract); random faults are the same for the same seed and a robot's
// do not depend on the others; closures are told from when they are known;
// a run without faults is as before, and bad faults are refused before any
// work, nothing written.
#include "run/fault_injection.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "bad_input.hpp"
#include "kinematic/kinematic_backend.hpp"
#include "network/sumo_network.hpp"
#include "run_helpers.hpp"
#include "scenario/scenario.hpp"
#include "sumo/sumo_backend.hpp"

namespace intman {
namespace {

using testing::IntmanExe;
using testing::RunCommand;
using testing::Slurp;

constexpr double kDt = 0.1;

FaultList Faults(const std::string& toml) { return ParseScenario(toml, "faults.toml").faults; }

// One robot on lane 1 entering at v0 and following `plan`, under `faults`,
// on the world `make` builds: its reported state at every step.
struct Track {
  std::vector<double> t;
  std::vector<RobotState> s;
};
template <class Make>
Track Drive(Make make, const SumoIntersection& net, const std::string& toml, double v0,
            const Trajectory& plan, double until_s,
            std::shared_ptr<FaultInjection>* keep = nullptr) {
  auto faults = std::make_shared<FaultInjection>(Faults(toml), 1, net.geometry);
  if (keep) *keep = faults;
  auto world = WithFaults(make(), faults);
  const RunClock clock(world->clock());
  world->Start(clock);
  const double d = net.geometry.lane(1).approach_length_m;
  const RobotParams p{1, 1, 0.75, 1.5, -2.0, 2.0, 1.0};
  world->Admit(p, {-d, v0}, {});
  Track out;
  for (int n = 0; (n + 1) * kDt <= until_s + 1e-9; ++n) {
    const WorldSample s = world->Step(std::map<int, const Trajectory*>{{1, &plan}}, kDt * (n + 1));
    for (const RobotReport& r : s.robots) {
      out.t.push_back(s.t_s);
      out.s.push_back(r.state);
    }
  }
  world->Shutdown();
  return out;
}

Trajectory Accelerating(double x0, double v0, double u, double until_s) {
  std::vector<double> times, controls;
  for (int k = 0; k * kDt <= until_s + 1e-9; ++k) times.push_back(k * kDt);
  controls.assign(times.size() - 1, u);
  return Trajectory::FromControls(times, {x0, v0}, controls);
}

// From rest at x0, accelerating at 1 m/s^2 to v_max = 1.5 m/s, then at it.
Trajectory ToTopSpeed(double x0, double until_s) {
  std::vector<double> times, controls;
  for (int k = 0; k * kDt <= until_s + 1e-9; ++k) times.push_back(k * kDt);
  for (size_t k = 0; k + 1 < times.size(); ++k) controls.push_back(times[k] < 1.5 - 1e-9 ? 1.0 : 0);
  return Trajectory::FromControls(times, {x0, 0.0}, controls);
}

// Stalled at 1 s for 2 s: from x(1) it brakes at -2 m/s^2 to a standstill
// v^2 / 4 further on and stays there, behind its plan, until 3 s; then it
// does what its plan says from where it is (here u = 0: it stays at rest;
// the controller is what re-plans a robot off its plan, docs/design.md §17.4).
void ExpectStall(const Track& track, double d, double tol) {
  const double x1 = -d + 1.0, x_stop = x1 + 1.0 * 1.0 / (2 * 2.0);
  ASSERT_GT(track.t.size(), 45u);
  EXPECT_NEAR(track.t.back(), 5.0, 1e-9);
  for (size_t i = 0; i < track.t.size(); ++i) {
    const double t = track.t[i];
    const RobotState& s = track.s[i];
    if (t <= 1.0 + 1e-9) {
      EXPECT_NEAR(s.x, -d + t, tol) << "t = " << t;
    } else if (t <= 1.5 + 1e-9) {
      EXPECT_NEAR(s.v, 1.0 - 2.0 * (t - 1.0), tol) << "t = " << t;
    } else {
      EXPECT_NEAR(s.v, 0.0, tol) << "t = " << t;
      EXPECT_NEAR(s.x, x_stop, tol) << "t = " << t;
      EXPECT_LT(s.x, -d + t) << "t = " << t << ": not behind its plan";
    }
  }
}

// Lagging at half from 0.5 s for 2 s, its plan accelerating at 1 m/s^2 from
// rest to 1.5 m/s: half the acceleration, and no faster than half of
// 1.5 m/s; then its plan's u = 0 from where it is: on at 0.75 m/s.
void ExpectLag(const Track& track, double tol) {
  ASSERT_GT(track.t.size(), 35u);
  EXPECT_NEAR(track.t.back(), 4.0, 1e-9);
  for (size_t i = 0; i < track.t.size(); ++i) {
    const double t = track.t[i];
    const double v = track.s[i].v;
    if (t <= 0.5 + 1e-9)
      EXPECT_NEAR(v, t, tol) << "t = " << t;
    else if (t <= 1.0 + 1e-9)
      EXPECT_NEAR(v, 0.5 + 0.5 * (t - 0.5), tol) << "t = " << t;
    else
      EXPECT_NEAR(v, 0.75, tol) << "t = " << t;
  }
}

const char* const kStall = "[[faults]]\nkind = \"stall\"\nrobot = 1\nat_s = 1.0\nduration_s = 2\n";
const char* const kLag =
    "[[faults]]\nkind = \"lag\"\nrobot = 1\nfraction = 0.5\nat_s = 0.5\nduration_s = 2\n";

SumoIntersection Warehouse() { return LoadSumoIntersection(testing::WarehouseNetwork().string()); }

TEST(FaultInjection, AStalledRobotOfTheKinematicWorldStopsAtItsBrakingBoundAndStays) {
  const SumoIntersection net = Warehouse();
  const double d = net.geometry.lane(1).approach_length_m;
  std::shared_ptr<FaultInjection> faults;
  const Track track = Drive([&] { return MakeKinematicBackend(net.geometry, kDt); }, net, kStall,
                            1.0, Trajectory::ConstantSpeed(0.0, {-d, 1.0}), 5.0, &faults);
  ExpectStall(track, d, 1e-12);
  ASSERT_EQ(faults->records().size(), 1u);
  const FaultRecord& r = faults->records()[0];
  EXPECT_EQ(r.robot, 1);
  EXPECT_EQ(r.lane, 1);
  EXPECT_NEAR(*r.begin_s, 1.0, 1e-9);
  EXPECT_NEAR(*r.end_s, 3.0, 1e-9);
  EXPECT_EQ(faults->Summary()["stall"], 1);
}

TEST(FaultInjection, ALaggingRobotOfTheKinematicWorldReachesTheFraction) {
  const SumoIntersection net = Warehouse();
  const double d = net.geometry.lane(1).approach_length_m;
  const Track track = Drive([&] { return MakeKinematicBackend(net.geometry, kDt); }, net, kLag, 0.0,
                            ToTopSpeed(-d, 4.0), 4.0);
  ExpectLag(track, 1e-12);
}

// A lag weakens the drive, not the brakes: at 0.3 of u, a robot whose plan
// brakes at -1 m/s^2 to a stop 0.5 m on stops there, as planned.
TEST(FaultInjection, ALagLeavesThePlannedBrakingAsItIs) {
  const SumoIntersection net = Warehouse();
  const double d = net.geometry.lane(1).approach_length_m;
  const Trajectory plan = Accelerating(-d, 1.0, -1.0, 1.0);
  const Track track =
      Drive([&] { return MakeKinematicBackend(net.geometry, kDt); }, net,
            "[[faults]]\nkind = \"lag\"\nrobot = 1\nfraction = 0.3\n", 1.0, plan, 2.0);
  for (size_t i = 0; i < track.t.size(); ++i) {
    const double t = std::min(track.t[i], 1.0);
    EXPECT_NEAR(track.s[i].v, 1.0 - t, 1e-12) << "t = " << track.t[i];
    EXPECT_NEAR(track.s[i].x, -d + t - 0.5 * t * t, 1e-12) << "t = " << track.t[i];
  }
}

// A lag that begins above its cap, 0.5 of 1.5 m/s: the robot slows at 0.5 of
// u_min = -2 m/s^2 to 0.75 m/s, its plan going on at 1 m/s.
TEST(FaultInjection, ALagThatBeginsAboveItsCapSlowsAtTheFractionOfTheBrakingBound) {
  const SumoIntersection net = Warehouse();
  const double d = net.geometry.lane(1).approach_length_m;
  const Track track = Drive([&] { return MakeKinematicBackend(net.geometry, kDt); }, net,
                            "[[faults]]\nkind = \"lag\"\nrobot = 1\nfraction = 0.5\n", 1.0,
                            Trajectory::ConstantSpeed(0.0, {-d, 1.0}), 1.0);
  // Seen, and faulted, from its first sample at 0.1 s.
  const std::vector<double> v = {1.0, 0.9, 0.8, 0.75, 0.75};
  for (size_t i = 0; i < v.size(); ++i) EXPECT_NEAR(track.s[i].v, v[i], 1e-12) << i;
}

SumoBackendOptions SumoOptions() {
  SumoBackendOptions o;
  o.net_file = testing::WarehouseNetwork().string();
  o.step_s = kDt;
  return o;
}

TEST(FaultInjection, AStalledRobotOfSumoStopsAtItsBrakingBoundAndStays) {
  const SumoIntersection net = Warehouse();
  const double d = net.geometry.lane(1).approach_length_m;
  const Track track = Drive([&] { return MakeSumoBackend(net, SumoOptions()); }, net, kStall, 1.0,
                            Trajectory::ConstantSpeed(0.0, {-d, 1.0}), 5.0);
  ExpectStall(track, d, 1e-9);
}

TEST(FaultInjection, ALaggingRobotOfSumoReachesTheFraction) {
  const SumoIntersection net = Warehouse();
  const double d = net.geometry.lane(1).approach_length_m;
  const Track track = Drive([&] { return MakeSumoBackend(net, SumoOptions()); }, net, kLag, 0.0,
                            ToTopSpeed(-d, 4.0), 4.0);
  ExpectLag(track, 1e-9);
}

// Random faults over robots 1..n in the world for 300 s, their records.
std::vector<FaultRecord> RandomOver(uint64_t seed, int n, const Geometry& g) {
  FaultInjection faults(
      Faults("[[faults]]\nkind = \"random\"\nstall_rate = 0.01\nlag_rate = 0.005\n"), seed, g);
  for (int k = 0; k <= 3000; ++k) {
    WorldSample s;
    s.t_s = k * kDt;
    for (int id = n; id >= 1; --id) s.robots.push_back({id, 1 + id % 8, {-5.0, 0.5}, {}, ""});
    faults.Observe(s);
  }
  return faults.records();
}

std::string Describe(const std::vector<FaultRecord>& records, int robot) {
  std::ostringstream out;
  for (const FaultRecord& r : records)
    if (r.robot == robot)
      out << to_string(r.kind) << ' ' << *r.begin_s << ' ' << *r.end_s << ' ' << r.fraction << ';';
  return out.str();
}

TEST(FaultInjection, RandomFaultsAreTheSameForTheSameSeedAndEachRobotsItsOwn) {
  const SumoIntersection net = Warehouse();
  const auto a = RandomOver(7, 10, net.geometry);
  const auto b = RandomOver(7, 10, net.geometry);
  const auto other = RandomOver(8, 10, net.geometry);
  const auto more = RandomOver(7, 20, net.geometry);  // ten more robots beside them
  int stalls = 0, lags = 0;
  for (const FaultRecord& r : a) (r.kind == FaultKind::kStall ? stalls : lags)++;
  // 3,000 robot-seconds at 0.01 and 0.005 per robot-second, less the faults' own time.
  EXPECT_GE(stalls, 8);
  EXPECT_LE(stalls, 40);
  EXPECT_GE(lags, 3);
  EXPECT_LE(lags, 20);
  EXPECT_EQ(a.size(), b.size());
  for (int robot = 1; robot <= 10; ++robot) {
    EXPECT_EQ(Describe(a, robot), Describe(b, robot)) << "robot " << robot;
    EXPECT_EQ(Describe(a, robot), Describe(more, robot)) << "robot " << robot;
  }
  int same = 0;
  for (int robot = 1; robot <= 10; ++robot)
    same += Describe(a, robot) == Describe(other, robot) ? 1 : 0;
  EXPECT_LT(same, 10) << "another seed drew the same faults";
  for (const FaultRecord& r : a) {
    EXPECT_NE(r.origin.find("drawn from faults.toml faults[0]"), std::string::npos) << r.origin;
    if (r.kind == FaultKind::kLag) {
      EXPECT_GE(r.fraction, 0.3);
      EXPECT_LE(r.fraction, 0.8);
      EXPECT_GE(*r.end_s - *r.begin_s, 10.0 - 1e-9);
      EXPECT_LE(*r.end_s - *r.begin_s, 60.0 + 1e-9);
    }
  }
}

TEST(FaultInjection, ClosuresAreToldFromTheirAnnouncementOrWhenARobotIsFoundInThem) {
  const SumoIntersection net = Warehouse();
  FaultInjection faults(Faults("[[faults]]\nkind = \"closure\"\nlanes = [1]\nstart_s = 10\n"
                               "end_s = 20\nannounce_s = 4\n"
                               "[[faults]]\nkind = \"closure\"\nlane = 2\nfrom_m = -2\n"
                               "to_m = -1\nstart_s = 5\n"),
                        1, net.geometry);
  faults.Admitted({7, 2, 0.75, 1.5, -2.0, 2.0, 1.0});
  std::vector<size_t> told;
  for (int k = 0; k <= 250; ++k) {
    WorldSample s;
    s.t_s = k * kDt;
    // Robot 7 on lane 2 reaches the stretch's start -2 m at 8 s (its front past it).
    s.robots.push_back({7, 2, {-10.0 + s.t_s, 1.0}, {}, ""});
    faults.Observe(s);
    told.push_back(s.closures.size());
    if (k == 60) EXPECT_EQ(s.closures.size(), 1u);  // announced at 6 s
    if (k == 59) EXPECT_TRUE(s.closures.empty());
    if (k == 150) {
      ASSERT_EQ(s.closures.size(), 2u);
      EXPECT_TRUE(s.closures[0].announced);
      EXPECT_NEAR(s.closures[0].region[0].to_m, net.geometry.lane(1).intersection_length_m, 0);
      EXPECT_FALSE(s.closures[1].announced);
      EXPECT_NEAR(s.closures[1].known_s, 8.1, 1e-9);  // the first step its front is past -2 m
    }
    if (k == 200) EXPECT_EQ(s.closures.size(), 1u);  // the first is over
  }
  EXPECT_EQ(told[80], 1u);
  EXPECT_EQ(told[81], 2u);
}

TEST(FaultInjection, AClosureBeginsOnlyOnceTheClockReachesItsStart) {
  const SumoIntersection net = Warehouse();
  FaultInjection faults(Faults("[[faults]]\nkind = \"closure\"\nlanes = [1]\nstart_s = 5\n"
                               "[[faults]]\nkind = \"closure\"\nlanes = [2]\nstart_s = 1000\n"
                               "announce_s = 995\n"),
                        1, net.geometry);
  for (int k = 0; k <= 100; ++k) {
    WorldSample s;
    s.t_s = k * kDt;
    faults.Observe(s);
    if (k == 49) EXPECT_FALSE(faults.records()[0].begin_s.has_value());
    if (k == 60) ASSERT_EQ(s.closures.size(), 1u);  // the second, told from 5 s
    if (k == 60) EXPECT_NEAR(s.closures[0].start_s, 1000.0, 0);
  }
  EXPECT_NEAR(*faults.records()[0].begin_s, 5.0, 1e-12);
  EXPECT_FALSE(faults.records()[1].begin_s.has_value());  // the run ended at 10 s
  EXPECT_EQ(faults.Summary()["closure"], 1);
  EXPECT_EQ(faults.Summary()["never_began"], 1);
}

TEST(FaultInjection, TheNthRobotToReachALaneOrAPlaceOnItIsTheOneFaulted) {
  const SumoIntersection net = Warehouse();
  FaultInjection faults(Faults("[[faults]]\nkind = \"stall\"\nlane = 1\nnth = 2\nat_m = -3\n"
                               "[[faults]]\nkind = \"stall\"\nlane = 1\nnth = 1\nat_m = -3\n"
                               "[[faults]]\nkind = \"lag\"\nlane = 2\nnth = 2\nfraction = 0.5\n"
                               "at_s = 4\n"),
                        1, net.geometry);
  for (int k = 0; k <= 100; ++k) {
    WorldSample s;
    s.t_s = k * kDt;
    // Robots 1 and 2 on lane 1 pass x = -3 m at 2 s and 5 s; 3 and 4 enter lane 2 at 0 s and 1 s.
    s.robots.push_back({1, 1, {-5.0 + s.t_s, 1.0}, {}, ""});
    if (s.t_s >= 3.0 - 1e-9) s.robots.push_back({2, 1, {-8.0 + s.t_s, 1.0}, {}, ""});
    s.robots.push_back({3, 2, {-5.0 + s.t_s, 1.0}, {}, ""});
    if (s.t_s >= 1.0 - 1e-9) s.robots.push_back({4, 2, {-6.0 + s.t_s, 1.0}, {}, ""});
    faults.Observe(s);
  }
  const auto& r = faults.records();
  ASSERT_EQ(r.size(), 3u);
  EXPECT_EQ(r[0].robot, 2);
  EXPECT_NEAR(*r[0].begin_s, 5.0, 1e-9);
  EXPECT_EQ(r[1].robot, 1);
  EXPECT_NEAR(*r[1].begin_s, 2.0, 1e-9);
  EXPECT_FALSE(r[1].end_s.has_value());  // for good
  EXPECT_EQ(r[2].robot, 4);
  EXPECT_NEAR(*r[2].begin_s, 4.0, 1e-9);
  EXPECT_EQ(faults.Summary()["stall"], 2);
  EXPECT_EQ(faults.Summary()["lag"], 1);
}

// --- through intman run ------------------------------------------------------

std::string RunSim2(const std::filesystem::path& out, const std::string& extra) {
  const auto r = RunCommand(IntmanExe() +
                            " run --quiet --backend kinematic --scenario sim-2 --rate 0.1 "
                            "--seed 7 --duration 60 --warmup 0 --out " +
                            out.string() + " " + extra);
  EXPECT_EQ(r.exit_code, 0) << r.output;
  return r.output;
}

// A closure (for good from 20 s, announced at 15 s) keeps the robots of its lanes out of their
// zones from then on (docs/design.md §17.4); a faults file without faults
// changes nothing.
TEST(FaultInjection, ARunWithoutFaultsIsUnchangedAndAClosureKeepsItsLanesOutOfTheirZones) {
  const auto dir = testing::FreshTempDir("runs");
  std::ofstream(dir / "none.toml") << "# no faults\n";
  std::ofstream(dir / "closure.toml")
      << "fault_seed = 3\n[[faults]]\nkind = \"closure\"\nlanes = [1, 2]\nstart_s = 20\n"
         "announce_s = 5\n";
  RunSim2(dir / "plain", "");
  RunSim2(dir / "none", "--faults " + (dir / "none.toml").string());
  RunSim2(dir / "closure", "--faults " + (dir / "closure.toml").string());
  for (const char* file : {"robots.csv", "trajectories.csv", "collisions.csv"})
    EXPECT_EQ(Slurp(dir / "plain" / file), Slurp(dir / "none" / file)) << file;
  EXPECT_FALSE(std::filesystem::exists(dir / "none" / "faults.csv"));
  EXPECT_FALSE(std::filesystem::exists(dir / "none" / "supervision.csv"));
  const std::string csv = Slurp(dir / "closure" / "faults.csv");
  EXPECT_EQ(csv.rfind("fault,kind,robot,lane,region,t_begin,t_end,t_known,announced,fraction,"
                      "origin,t_detected,robots_delayed,delayed,delay_s,recovery_s,"
                      "distance_lost_m,throughput_lost,lab_robot\n1,closure,,,1:0:",
                      0),
            0u)
      << csv;
  std::istringstream robots(Slurp(dir / "closure" / "robots.csv"));
  std::string line;
  std::getline(robots, line);
  int kept_out = 0;
  while (std::getline(robots, line)) {
    std::vector<std::string> f;
    std::stringstream ss(line);
    for (std::string x; std::getline(ss, x, ',');) f.push_back(x);
    if (f[1] != "1" && f[1] != "2") continue;
    if (!f[9].empty()) EXPECT_LT(std::stod(f[9]), 20.0) << "robot " << f[0] << " entered";
    if (f[9].empty() || std::stod(f[9]) >= 20.0) ++kept_out;
  }
  EXPECT_GT(kept_out, 0);
  const auto summary = nlohmann::json::parse(Slurp(dir / "closure" / "summary.json"));
  EXPECT_EQ(summary["faults"]["closure"], 1);
  EXPECT_EQ(summary["fault_seed"], 3u);
  EXPECT_EQ(summary["scenario_config"]["faults"].size(), 1u);
  EXPECT_FALSE(nlohmann::json::parse(Slurp(dir / "plain" / "summary.json")).contains("faults"));
}

TEST(FaultInjection, BadFaultsAreRefusedInOneLineAndNothingIsWritten) {
  const std::string run =
      IntmanExe() + " run --quiet --backend kinematic --duration 60 --warmup 0 --out o ";
  auto file = [](const std::string& toml) {
    return std::map<std::string, std::string>{{"f.toml", "[[faults]]\n" + toml}};
  };
  testing::ExpectCleanRefusals(
      "intman",
      {
          {run + "--faults f.toml", "f.toml: faults[0].lane: no lane 9 in the network",
           file("kind = \"stall\"\nlane = 9\n")},
          {run + "--faults f.toml", "f.toml: faults[0].robot: no robot 100000 in the run's stream",
           file("kind = \"lag\"\nrobot = 100000\nfraction = 0.5\n")},
          {run + "--faults f.toml", "faults[0].to_m: 99 m is outside lane 1's region of interest",
           file("kind = \"closure\"\nlane = 1\nfrom_m = 0\nto_m = 99\n")},
          // A robot's place is checked against its own lane's RoI.
          {run + "--faults f.toml", "f.toml: faults[0].at_m: 1e+300 m is outside lane",
           file("kind = \"stall\"\nrobot = 1\nat_m = 1e300\n")},
          {run + "--faults f.toml", "f.toml:2: faults[0].kind: unknown kind 'jam'",
           file("kind = \"jam\"\n")},
          {run + "--faults none.toml", "none.toml: faults file does not exist"},
          {run + "--scenario s.toml --faults f.toml",
           "faults[0].at_m: 50 m is outside lane 3",
           {{"s.toml", "[[faults]]\nkind = \"stall\"\nrobot = 1\n"},
            {"f.toml", "[[faults]]\nkind = \"stall\"\nlane = 3\nat_m = 50\n"}}},
          {run + "--scenario s.toml",
           "s.toml:3: faults[0].fraction: must be in (0, 1], got 2",
           {{"s.toml", "[[faults]]\nkind = \"lag\"\nfraction = 2\nrobot = 1\n"}}},
      });
}

}  // namespace
}  // namespace intman
