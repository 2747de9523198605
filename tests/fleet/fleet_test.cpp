// The fleet emulator's core (fleet/fleet.hpp) on the lab network, driven by
// a PC side written here: every 100 ms an 8-sample horizon and a run
// heartbeat per robot, and the positions read back from the emulated mocap's
// NatNet frames (decoded by the real decoder, projected on the lane paths).
// Robots on opposite lanes, which do not conflict.
#include "fleet/fleet.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <map>

#include "link_protocol.h"
#include "mocap/natnet.hpp"
#include "network/sumo_network.hpp"
#include "run_helpers.hpp"

namespace intman::fleet {
namespace {

using namespace intman_link;

const SumoIntersection& Lab() {
  static const SumoIntersection lab =
      LoadSumoIntersection((testing::BinaryDir() / "sumo_net" / "lab.net.xml").string());
  return lab;
}

struct Harness {
  std::vector<LanePathShape> paths;
  std::unique_ptr<Fleet> fleet;
  std::map<int, double> start;  // robot -> x0
  uint16_t seq = 0;
  double length = 0.1;
  double max_error = 0.0;  // mocap against the reference, after the start-up
  int states = 0;

  Harness(const RobotModel& model, const LinkModel& link) {
    for (int lane : {1, 3}) paths.emplace_back(Lab().paths[static_cast<size_t>(lane - 1)]);
    std::vector<RobotSpec> specs;
    for (int i = 0; i < 2; ++i) {
      const double x0 = paths[static_cast<size_t>(i)].x_min() + 0.12;
      specs.push_back({i + 1, &paths[static_cast<size_t>(i)], length, x0});
      start[i + 1] = x0;
    }
    fleet = std::make_unique<Fleet>(specs, model, link, 42);
  }
  // From rest at t = 0.5 s, 0.2 m/s after a ramp at 0.5 m/s^2.
  double Ref(int id, double t) const {
    const double tau = std::max(0.0, t - 0.5);
    const double s = tau < 0.4 ? 0.25 * tau * tau : 0.04 + 0.2 * (tau - 0.4);
    return start.at(id) + s;
  }
  double RefV(double t) const { return std::clamp(0.5 * (t - 0.5), 0.0, 0.2); }

  void Talk(int id, uint8_t mode, uint8_t latch = 0) {
    const double t = fleet->now_s();
    const uint32_t now = fleet->clock_ms();
    uint8_t frame[kMaxFrameSize];
    Message hb;
    hb.type = kHeartbeat;
    hb.robot = static_cast<uint8_t>(id);
    hb.sequence = seq++;
    hb.heartbeat = {mode, latch};
    size_t n = Encode(hb, frame, sizeof(frame));
    fleet->SendToRobot(id, {frame, frame + n});
    Message sp;
    sp.type = kSetpoints;
    sp.robot = static_cast<uint8_t>(id);
    sp.sequence = seq++;
    sp.setpoints.t0_ms = now;  // the robots' clocks are the fleet's here
    sp.setpoints.count = kMaxSetpoints;
    for (int k = 0; k < kMaxSetpoints; ++k) {
      const double tk = t + 0.1 * k;
      // Odometry starts at 0: s is relative to the start.
      sp.setpoints.samples[k] = {
          static_cast<uint16_t>(100 * k),
          static_cast<int32_t>(std::lround((Ref(id, tk) - start.at(id)) * 1e6)),
          static_cast<int16_t>(std::lround(RefV(tk) * 1e3))};
    }
    n = Encode(sp, frame, sizeof(frame));
    fleet->SendToRobot(id, {frame, frame + n});
  }
  // Where the mocap sees each robot's front, on its path.
  std::map<int, double> Mocap() {
    const auto packet = natnet::Decode(fleet->MocapFrame());
    std::map<int, double> x;
    for (const natnet::RigidBody& b : std::get<natnet::FrameOfData>(packet.message).rigid_bodies) {
      const LanePathShape& path = paths[static_cast<size_t>(b.id - 1)];
      const double yaw = 2 * std::atan2(b.orientation.z, b.orientation.w);
      const Point2 front{b.position.x + 0.5 * length * std::cos(yaw),
                         b.position.y + 0.5 * length * std::sin(yaw)};
      x[b.id] = path.Project(front).x;
    }
    return x;
  }
  // Runs to t1 with 10 ms steps; `talk` says whether the PC talks to a robot.
  void Run(
      double t1, const std::function<bool(int, double)>& talk = [](int, double) { return true; },
      uint8_t mode = kRun) {
    while (fleet->now_s() < t1 - 1e-9) {
      if (fleet->clock_ms() % 100 == 0)
        for (int id : {1, 2})
          if (talk(id, fleet->now_s())) Talk(id, mode);
      fleet->Step(0.01);
      for (const auto& d : fleet->ReceiveFromRobots()) {
        Message m;
        if (Decode(d.datagram.data(), d.datagram.size() - 1, &m) == kOk && m.type == kState &&
            m.robot == d.robot)
          ++states;
      }
      if (fleet->clock_ms() % 50 == 0 && fleet->now_s() > 2.0) {
        for (const auto& [id, x] : Mocap())
          if (talk(id, fleet->now_s()))
            max_error = std::max(max_error, std::abs(x - Ref(id, fleet->now_s())));
      }
    }
  }
};

TEST(Fleet, RobotsTrackTheirHorizonAsTheMocapSeesIt) {
  RobotModel model;
  model.mocap_noise_m = 0.0005;
  Harness h(model, LinkModel{});
  h.Run(6.0);
  std::printf("largest mocap tracking error: %.4f m\n", h.max_error);
  EXPECT_LT(h.max_error, 0.01);
  EXPECT_NEAR(h.fleet->v(1), 0.2, 0.01);
  EXPECT_GT(h.states, 2 * 100);  // each robot reports every 50 ms
}

TEST(Fleet, LossAndJitterAreRiddenThrough) {
  RobotModel model;
  LinkModel link;
  link.delay_s = 0.02;
  link.jitter_s = 0.03;  // 20 to 50 ms
  link.loss = 0.05;
  link.duplication = 0.01;
  Harness h(model, link);
  h.Run(6.0);
  std::printf("largest mocap tracking error with 5 %% loss and 20-50 ms: %.4f m\n", h.max_error);
  EXPECT_LT(h.max_error, 0.075);  // b of the paper's lab
  EXPECT_NEAR(h.fleet->v(2), 0.2, 0.02);
}

TEST(Fleet, ARobotCutOffStopsWithinItsWatchdogAndTheOtherGoesOn) {
  RobotModel model;
  Harness h(model, LinkModel{});
  h.Run(4.0);
  ASSERT_GT(h.fleet->v(1), 0.15);
  LinkModel dead;
  dead.loss = 1.0;
  h.fleet->SetLink(1, dead, dead);
  // Watchdog 0.3 s, braking 0.2 s from 0.2 m/s at 1 m/s^2, the motor's lag.
  h.Run(4.65);
  EXPECT_LT(h.fleet->v(1), 0.01);
  EXPECT_NE(h.fleet->core(1).status() & kStatusLinkTimeout, 0);
  EXPECT_NEAR(h.fleet->v(2), 0.2, 0.01);
}

TEST(Fleet, AnEStopStopsEveryRobotWithin300ms) {
  RobotModel model;
  Harness h(model, LinkModel{});
  h.Run(4.0);
  for (int id : {1, 2}) ASSERT_GT(h.fleet->v(id), 0.15);
  for (int id : {1, 2}) h.Talk(id, kEStop, 1);
  h.Run(4.3, [](int, double) { return false; });  // the PC says nothing more
  for (int id : {1, 2}) {
    EXPECT_LT(h.fleet->v(id), 0.005) << "robot " << id;
    EXPECT_NE(h.fleet->core(id).status() & kStatusEStopLatched, 0);
  }
  h.Run(5.0);  // run heartbeats again: the latch holds
  for (int id : {1, 2}) EXPECT_LT(h.fleet->v(id), 1e-4);
}

}  // namespace
}  // namespace intman::fleet
