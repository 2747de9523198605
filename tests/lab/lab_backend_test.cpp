// The lab backend on the fleet emulator in lock step: the whole path from the
// controller's plans through the robot link to the firmware cores, their
// motion on the lab circuit, and back through NatNet frames and the mocap
// tracker. The emulator's true states are the reference.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <map>

#include "fleet/fleet_transport.hpp"
#include "run/prepared_run.hpp"
#include "run_helpers.hpp"
#include "scenario/scenario.hpp"
#include "util/data_paths.hpp"
#include "util/input_error.hpp"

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

LabHarness MakeHarness(const std::string& config_text, double duration_s,
                       const std::string& name) {
  const auto dir = testing::FreshTempDir(name);
  const auto file = dir / "lab.toml";
  std::ofstream(file) << config_text;
  ScenarioConfig sc = LoadScenario(ResolveScenarioPath("lab"));
  sc.timing.duration_s = duration_s;
  sc.timing.warmup_s = 0.0;
  RunChoices choices;
  choices.backend = "lab";
  choices.lab_config = file.string();
  NetworkCache networks;
  LabHarness h{PrepareRun(sc, choices, networks)};
  auto circuit = MakeLabCircuit(h.run);
  h.circuit = circuit;
  auto transport = std::make_unique<fleet::FleetTransport>(*h.run.lab, circuit,
                                                           h.run.scenario.robots.length_m);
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
    for (const auto& st : h_.backend->robots()) {
      if (st.visit == 0) continue;
      for (const StepRobot& r : *s.robots) {
        if (r.report->id != st.visit) continue;
        const Fleet& f = h_.emulator->fleet();
        const int lane = r.report->lane;
        double x = f.x(st.id);
        // The step it enters, the emulated robot may still be on its last leg.
        if (f.next_lane(st.id) == lane && x > h_.circuit->RoiEnd(f.lane(st.id)))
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
  EXPECT_LT(truth.max_error, h.run.lab->tracking_error_bound_m);
  std::cerr << "crossings " << crossings << ", max true tracking error " << truth.max_error
            << " m\n";
}

}  // namespace
}  // namespace intman
