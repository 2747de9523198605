// The lab backend on the fleet emulator in lock step: the whole path from the
// controller's plans through the robot link to the firmware cores, their
// motion on the lab circuit, and back through NatNet frames and the mocap
// tracker. The emulator's true states are the reference.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <sstream>
#include <string>

#include "fleet/fleet_transport.hpp"
#include "intman_check/checker.hpp"
#include "lab/lab_world.hpp"
#include "run/prepared_run.hpp"
#include "run/run_outputs.hpp"
#include "run_helpers.hpp"
#include "scenario/scenario.hpp"
#include "test_worlds.hpp"
#include "util/data_paths.hpp"
#include "util/input_error.hpp"
#include "util/output_directory.hpp"

namespace intman {
namespace {

std::string EightRobots(const std::string& extra_emulator = "") {
  std::string s =
      "[emulator]\nseed = 1\ndelay_s = 0.005\nmocap_noise_m = 0.001\n" + extra_emulator + "\n";
  const char* places[] = {"0.95", "2.15"};
  int id = 1;
  for (int lane = 1; lane <= 4; ++lane)
    for (const char* p : places)
      s += "[[robot]]\nid = " + std::to_string(id++) + "\nnext_lane = " + std::to_string(lane) +
           "\nbefore_entry_m = " + p + "\n";
  return s;
}

struct LabHarness {
  PreparedRun run;
  std::shared_ptr<const LabCircuit> circuit;
  fleet::FleetTransport* emulator = nullptr;  // owned by the backend
  std::unique_ptr<lab::LabBackend> backend;
};

LabHarness MakeHarness(const std::string& config_text, double duration_s, const std::string& name) {
  const auto dir = testing::FreshTempDir(name);
  const auto file = dir / "lab.toml";
  std::ofstream(file) << config_text;
  ScenarioConfig sc = LoadScenario(ResolveScenarioPath("lab"));
  sc.timing.duration_s = duration_s;
  sc.timing.warmup_s = 0.0;
  RunConfig choices;
  choices.world = "lab";
  choices.world_options.text["lab-config"] = file.string();
  NetworkCache networks;
  LabHarness h{PrepareRun(sc, choices, TestWorlds(), networks)};
  auto circuit = MakeLabCircuit(h.run);
  h.circuit = circuit;
  auto transport = std::make_unique<fleet::FleetTransport>(
      LabConfigOf(h.run), circuit, h.run.scenario.robots.length_m, h.run.scenario.seed);
  h.emulator = transport.get();
  h.backend = MakeLabBackend(h.run, circuit, std::move(transport));
  return h;
}

// At every step, each crossing robot's true front (the emulator's) against
// its plan.
class TruthObserver : public RunObserver {
 public:
  TruthObserver(const LabHarness& h) : h_(h) {}
  void OnStep(const StepSample& s) override {
    for (const StepRobot& r : *s.robots) {
      reported.insert(r.report->junction);
      recorded.insert(r.record->junction);
    }
    for (const auto& st : h_.backend->robots()) {
      if (st.visit == 0) continue;
      for (const StepRobot& r : *s.robots) {
        if (r.report->id != st.visit) continue;
        const Fleet& f = h_.emulator->fleet();
        const int lane = r.report->lane;
        double x = f.x(st.id);
        // The step it enters, the emulated robot may still be on its last leg.
        if (f.next_lane(st.id) == lane && x > h_.circuit->RoiEnd(f.lane(st.id)) + 1.0)
          x -= h_.circuit->LegEnd(f.lane(st.id), lane) - h_.circuit->RoiStart(lane);
        else if (f.lane(st.id) != lane)
          continue;
        const double a = h_.run.geometry().lane(lane).zone_entry_offset_m;
        const double err = std::abs(x + a - r.planned.x);
        max_error = std::max(max_error, err);
      }
    }
  }
  double max_error = 0.0;
  std::set<std::string> reported, recorded;  // the junction ids of reports and records

 private:
  const LabHarness& h_;
  using Fleet = fleet::Fleet;
};

TEST(LabBackend, EightRobotsLoopAndFollowTheirPlansOnTheEmulator) {
  LabHarness h = MakeHarness(EightRobots(), 120.0, "lab_eight");
  TruthObserver truth(h);
  const RunResult r = RunPrepared(h.run, *h.backend, {&truth});
  h.backend->Shutdown();
  EXPECT_EQ(r.safety_violations, 0) << r.first_violation;
  EXPECT_TRUE(r.completed);
  int crossings = 0;
  for (const auto& st : h.backend->robots()) {
    EXPECT_GE(st.crossings, 2) << "robot " << st.id;
    EXPECT_EQ(st.fault, "") << "robot " << st.id;
    crossings += st.crossings;
  }
  EXPECT_EQ(crossings, r.robots_admitted);
  EXPECT_LT(truth.max_error, LabConfigOf(h.run).tracking_error_bound_m);
  const std::set<std::string> junction{h.run.network->intersection().junction_id};
  EXPECT_EQ(truth.reported, junction);
  EXPECT_EQ(truth.recorded, junction);
  std::cerr << "crossings " << crossings << ", max true tracking error " << truth.max_error
            << " m\n";
}

}  // namespace
}  // namespace intman

namespace intman {
namespace {

// Cuts one robot's link (every datagram both ways lost) at the first step
// after t_cut_s at which it is on the ring, or in the RoI, and records when
// the emulated robot stood still.
class CutObserver : public RunObserver {
 public:
  CutObserver(LabHarness& h, int robot, double t_cut_s, bool in_roi)
      : h_(h), robot_(robot), t_cut_(t_cut_s), in_roi_(in_roi) {}
  void OnStep(const StepSample& s) override {
    const fleet::Fleet& f = h_.emulator->fleet();
    if (!cut_at && s.t >= t_cut_) {
      for (const auto& st : h_.backend->robots()) {
        // In the RoI: in the intersection, where it blocks the conflicting lanes.
        const auto& lane = h_.run.geometry().lane(st.lane);
        const double x = st.x + lane.zone_entry_offset_m;
        const bool inside = st.visit != 0 && x > 0.1 && x < lane.intersection_length_m;
        if (st.id == robot_ && (in_roi_ ? inside : st.on_ring) && f.v(robot_) > 0.2) {
          fleet::LinkModel dead;
          dead.loss = 1.0;
          h_.emulator->fleet().SetLink(robot_, dead, dead);
          cut_at = s.t;
          crossings_at_cut = 0;
          for (const auto& o : h_.backend->robots()) crossings_at_cut += o.crossings;
        }
      }
    }
    if (cut_at && !stopped_at && f.v(robot_) < 1e-3) stopped_at = s.t;
    if (cut_at && !timed_out_at && (f.core(robot_).status() & intman_link::kStatusLinkTimeout) != 0)
      timed_out_at = s.t;
  }
  std::optional<double> cut_at, stopped_at, timed_out_at;
  int crossings_at_cut = 0;

 private:
  LabHarness& h_;
  int robot_;
  double t_cut_;
  bool in_roi_;
};

TEST(LabBackend, ARobotCutOffOnTheRingStopsByItsWatchdogAndTheOthersGoOnAroundIt) {
  LabHarness h = MakeHarness(EightRobots(), 240.0, "lab_cut_ring");
  CutObserver cut(h, 3, 60.0, false);
  const RunResult r = RunPrepared(h.run, *h.backend, {&cut});
  h.backend->Shutdown();
  ASSERT_TRUE(cut.cut_at);
  ASSERT_TRUE(cut.timed_out_at);
  ASSERT_TRUE(cut.stopped_at);
  // Its watchdog (300 ms without a message) holds it, braking at 1 m/s^2 from
  // at most 0.25 m/s behind a motor lag of 0.05 s.
  EXPECT_LE(*cut.timed_out_at - *cut.cut_at, 0.3 + 0.05 + 1e-9);
  EXPECT_LE(*cut.stopped_at - *cut.cut_at, 0.3 + 0.05 + 0.25 + 0.25);
  EXPECT_EQ(r.safety_violations, 0) << r.first_violation;
  int after = 0;
  for (const auto& st : h.backend->robots()) {
    after += st.crossings;
    if (st.id == 3) {
      EXPECT_TRUE(st.held);
      EXPECT_NE(st.fault.find("link lost"), std::string::npos) << st.fault;
    } else {
      EXPECT_FALSE(st.held) << "robot " << st.id << ": " << st.fault;
    }
  }
  EXPECT_GT(after, cut.crossings_at_cut + 10);  // the others went on crossing
  std::cerr << "cut at " << *cut.cut_at << " s; watchdog after " << *cut.timed_out_at - *cut.cut_at
            << " s; stood still after " << *cut.stopped_at - *cut.cut_at << " s; crossings "
            << cut.crossings_at_cut << " then " << after << "\n";
}

// Every pair of mocap footprints in world_poses.csv apart (beyond 5 mm, the
// mocap's noise), with the independent checker's footprint test.
int PoseOverlaps(const std::filesystem::path& file) {
  std::ifstream in(file);
  std::string line;
  std::getline(in, line);
  std::map<std::string, std::vector<intman_check::Footprint>> by_t;
  while (std::getline(in, line)) {
    std::stringstream ss(line);
    std::string t, robot, x, y, angle, length, width;
    std::getline(ss, t, ',');
    std::getline(ss, robot, ',');
    std::getline(ss, x, ',');
    std::getline(ss, y, ',');
    std::getline(ss, angle, ',');
    std::getline(ss, length, ',');
    std::getline(ss, width, ',');
    by_t[t].push_back(intman_check::FootprintFromPose(std::stod(x), std::stod(y), std::stod(angle),
                                                      std::stod(length), std::stod(width)));
  }
  int overlaps = 0;
  for (const auto& [t, fp] : by_t)
    for (size_t a = 0; a < fp.size(); ++a)
      for (size_t b = a + 1; b < fp.size(); ++b)
        if (intman_check::PenetrationDepth(fp[a], fp[b]) > 0.005) ++overlaps;
  EXPECT_GT(by_t.size(), 1000u);
  return overlaps;
}

TEST(LabBackend, ARobotCutOffInTheIntersectionIsAStoppedBodyTheOthersAreHeldAroundOrGoOn) {
  LabHarness h = MakeHarness(EightRobots(), 240.0, "lab_cut_intersection");
  const auto logs = testing::FreshTempDir("logs");
  h.backend->SetLogDirectory(logs);
  CutObserver cut(h, 5, 60.0, true);
  const RunResult r = RunPrepared(h.run, *h.backend, {&cut});
  h.backend->Shutdown();
  ASSERT_TRUE(cut.cut_at);
  ASSERT_TRUE(cut.stopped_at);
  EXPECT_FALSE(r.completed);  // robot 5 never leaves the RoI
  int held_around = 0, free = 0, after = 0;
  for (const auto& st : h.backend->robots()) {
    after += st.crossings;
    if (st.id == 5) {
      EXPECT_TRUE(st.held);
      EXPECT_NE(st.fault.find("link lost"), std::string::npos) << st.fault;
      continue;
    }
    if (st.held) {
      EXPECT_EQ(st.fault, "") << "robot " << st.id;
      EXPECT_NE(st.held_by, 0) << "robot " << st.id;
      ++held_around;
    } else {
      ++free;
    }
  }
  EXPECT_GT(free, 0);
  EXPECT_GT(held_around, 0);  // it stopped in the intersection: some had to wait
  // The lanes it does not block go on crossing.
  EXPECT_GT(after, cut.crossings_at_cut + 5);
  EXPECT_EQ(PoseOverlaps(logs / "world_poses.csv"), 0);
  std::cerr << "cut at " << *cut.cut_at << " s, robot 5 still after "
            << *cut.stopped_at - *cut.cut_at << " s; " << held_around << " held around it, " << free
            << " not; crossings " << cut.crossings_at_cut << " then " << after << "\n";
}

class EStopObserver : public RunObserver {
 public:
  // At the first step at or after t (with `entering`: at which a robot has
  // been granted an entry it has not reached; braking, it reaches it late,
  // off the plan it was admitted with).
  EStopObserver(LabHarness& h, double t, bool entering = false)
      : h_(h), t_(t), entering_(entering) {}
  void OnStep(const StepSample& s) override {
    if (!triggered_at && s.t >= t_ && (!entering_ || SomeoneEntering(s.t))) {
      h_.backend->TriggerEStop();
      triggered_at = h_.emulator->Now();  // the emulator's clock
      for (int id = 1; id <= 8; ++id) moving += h_.emulator->fleet().v(id) > 0.1 ? 1 : 0;
    }
    if (triggered_at && !all_stopped_at) {
      bool all = true;
      for (int id = 1; id <= 8; ++id) all = all && h_.emulator->fleet().v(id) < 1e-3;
      if (all) all_stopped_at = h_.emulator->Now();
    }
  }
  std::optional<double> triggered_at, all_stopped_at;
  int moving = 0;  // robots faster than 0.1 m/s when it came

 private:
  // Granted an entry that is at most two steps away: braking, it reaches the
  // RoI late and slow, off the plan it was admitted with.
  bool SomeoneEntering(double t) const {
    for (const auto& r : h_.backend->robots())
      if (r.t_entry && *r.t_entry - t <= 0.1 + 1e-9) return true;
    return false;
  }
  LabHarness& h_;
  double t_;
  bool entering_;
};

TEST(LabBackend, AnEStopStopsEveryRobotWithin300MsAndStaysLatched) {
  LabHarness h = MakeHarness(EightRobots(), 240.0, "lab_estop");
  EStopObserver estop(h, 100.0);
  const RunResult r = RunPrepared(h.run, *h.backend, {&estop});
  ASSERT_TRUE(r.ended_by_world) << "the run went on";
  EXPECT_NE(r.ended_by_world->find("e-stop"), std::string::npos) << *r.ended_by_world;
  EXPECT_LT(r.end_time_s, 110.0);
  ASSERT_TRUE(estop.triggered_at);
  EXPECT_GE(estop.moving, 4);
  // The run ended when the mocap saw them all still; the emulator goes on
  // until each robot is below 1 mm/s (the commands stopped with the run).
  auto all_stopped = [&] {
    for (int id = 1; id <= 8; ++id)
      if (h.emulator->fleet().v(id) >= 1e-3) return false;
    return true;
  };
  if (!estop.all_stopped_at) {
    while (!all_stopped() && h.emulator->Now() < *estop.triggered_at + 2.0)
      h.emulator->AdvanceTo(h.emulator->Now() + 0.01);
    estop.all_stopped_at = h.emulator->Now();
  }
  const double stopped_after = *estop.all_stopped_at - *estop.triggered_at;
  // The e-stop goes out with the next step's commands (50 ms later at most).
  EXPECT_LE(stopped_after, 0.3);
  h.backend->Shutdown();
  h.emulator->AdvanceTo(h.emulator->Now() + 1.0);
  for (int id = 1; id <= 8; ++id) {
    EXPECT_NE(h.emulator->fleet().core(id).status() & intman_link::kStatusEStopLatched, 0);
    EXPECT_LT(h.emulator->fleet().v(id), 1e-3);
  }
  std::cerr << estop.moving << " robots moving; every robot below 1 mm/s " << stopped_after
            << " s after the e-stop\n";
}

// An early end whose reason is not UTF-8 (an exception's message may hold
// anything): every robot is told to hold all the same, and the log, JSON,
// holds the reason with those bytes replaced.
TEST(LabBackend, AnEarlyEndWhoseReasonIsNotUtf8StillStopsEveryRobot) {
  LabHarness h = MakeHarness(EightRobots(), 10.0, "lab_bad_reason");
  const auto logs = testing::FreshTempDir("lab_bad_reason_logs");
  h.backend->SetLogDirectory(logs);
  RunPrepared(h.run, *h.backend, {});
  ASSERT_NO_THROW(h.backend->EndEarly("the link is lost \xff\xfe here"));
  h.emulator->AdvanceTo(h.emulator->Now() + 0.1);
  for (int id = 1; id <= 8; ++id)
    EXPECT_NE(h.emulator->fleet().core(id).status() & intman_link::kStatusHolding, 0) << id;
  std::istringstream log(testing::Slurp(logs / "lab_log.jsonl"));
  int shutdown = 0;
  std::optional<std::string> why;
  for (std::string line; std::getline(log, line);) {
    const auto j = nlohmann::json::parse(line);
    if (j.value("stage", "") == "shutdown") ++shutdown;
    if (j.value("event", "") == "ended_early") why = j.at("why").get<std::string>();
  }
  EXPECT_EQ(shutdown, 3 * 8);
  EXPECT_EQ(why, "the link is lost \uFFFD\uFFFD here");
}

// world_poses.csv with robot `b` put on robot `a`'s pose at the last time.
void PutOnAnother(const std::filesystem::path& file, const std::string& a, const std::string& b) {
  std::istringstream in(testing::Slurp(file));
  std::vector<std::vector<std::string>> rows;
  for (std::string line; std::getline(in, line);) {
    std::vector<std::string> cells;
    std::stringstream ss(line);
    for (std::string cell; std::getline(ss, cell, ',');) cells.push_back(cell);
    rows.push_back(cells);
  }
  const std::string t = rows.back()[0];
  const std::vector<std::string>* pose = nullptr;
  for (const auto& r : rows)
    if (r[0] == t && r[1] == a) pose = &r;
  ASSERT_NE(pose, nullptr) << "no row of robot " << a << " at " << t;
  std::ofstream out(file);
  for (auto r : rows) {
    if (r[0] == t && r[1] == b)
      for (size_t c = 2; c <= 4; ++c) r[c] = (*pose)[c];
    for (size_t c = 0; c < r.size(); ++c) out << (c ? "," : "") << r[c];
    out << '\n';
  }
}

// The checker after an e-stop (docs/design.md §12): every robot brakes off
// its plan, which is what the e-stop asks for, not a violation; a collision
// there still is one, and so is a record that disagrees with itself, and
// the report names the e-stop.
TEST(LabBackend, TheCheckerExcusesOnlyTheBrakingAfterAnEStopAndReportsIt) {
  LabHarness h = MakeHarness(EightRobots(), 240.0, "lab_estop_check");
  const auto run_dir = testing::FreshTempDir("run") / "run";
  {
    OutputDirectory out(run_dir.string(), OutputKind::kRun);
    h.backend->SetLogDirectory(out.File("x").parent_path());
    {
      const auto outputs = RunFileOutputs(out, h.run.spec);
      EStopObserver estop(h, 100.0, /*entering=*/true);
      std::vector<RunObserver*> observers{&estop};
      for (const auto& o : outputs) observers.push_back(o.get());
      const RunResult r = RunPrepared(h.run, *h.backend, observers);
      ASSERT_TRUE(r.ended_by_world) << "the run went on";
      h.backend->Shutdown();
    }
    out.Commit();
  }
  intman_check::CheckOptions o;
  o.check_dynamics = false;
  o.zone_margin_m = 0.075;
  o.max_tracking_error_m = 0.075;
  o.pose_tol_m = 0.005;
  const auto report = intman_check::CheckRunDirectory(run_dir, o);
  const std::string text = intman_check::FormatReport(report);
  ASSERT_TRUE(report.estop_t) << text;
  EXPECT_GE(*report.estop_t, 100.0 - 0.1);
  EXPECT_LT(*report.estop_t, 140.0) << "no robot was granted an entry from t = 100 s on";
  EXPECT_TRUE(report.ok()) << text;
  size_t apart = 0;
  for (size_t n : report.after_estop) apart += n;
  EXPECT_GT(apart, 0u) << "the braking broke nothing the checker judges: this shows nothing\n"
                       << text;
  EXPECT_NE(text.find("e-stop: at t = "), std::string::npos) << text;

  // Two robots on each other after the e-stop: a collision, judged as ever.
  PutOnAnother(run_dir / "world_poses.csv", "1", "2");
  const auto tampered = intman_check::CheckRunDirectory(run_dir, o);
  EXPECT_GT(tampered.count(intman_check::Kind::kPoseOverlap), 0u)
      << intman_check::FormatReport(tampered);

  // A record that disagrees with itself after the e-stop (its last row
  // twice): no braking does that, it is judged as ever.
  const std::string rows = testing::Slurp(run_dir / "trajectories.csv");
  const size_t last = rows.rfind('\n', rows.size() - 2) + 1;
  std::ofstream(run_dir / "trajectories.csv", std::ios::app) << rows.substr(last);
  const auto twice = intman_check::CheckRunDirectory(run_dir, o);
  EXPECT_GT(twice.count(intman_check::Kind::kConsistency), 0u) << intman_check::FormatReport(twice);
}

}  // namespace
}  // namespace intman
