// The mocap tracker (mocap/mocap_tracker.hpp) on the fleet emulator's NatNet
// frames of two robots at rest on the lab network: good fixes at their
// positions, in Motive's z-up and y-up conventions, and each kind of
// implausible measurement refused.
#include "mocap/mocap_tracker.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "fleet/fleet.hpp"
#include "network/sumo_network.hpp"
#include "run_helpers.hpp"

namespace intman::mocap {
namespace {

struct Scene {
  SumoIntersection lab =
      LoadSumoIntersection((testing::BinaryDir() / "sumo_net" / "lab.net.xml").string());
  std::vector<LanePathShape> paths{LanePathShape(lab.paths[0]), LanePathShape(lab.paths[2])};
  std::unique_ptr<fleet::Fleet> fleet;
  double x0[2];
  Scene() {
    fleet::RobotModel model;
    model.mocap_noise_m = 0.0005;
    x0[0] = paths[0].x_min() + 0.2;
    x0[1] = paths[1].x_min() + 0.3;
    fleet = std::make_unique<fleet::Fleet>(
        std::vector<fleet::RobotSpec>{{1, &paths[0], 0.1, x0[0]}, {2, &paths[1], 0.1, x0[1]}},
        model, fleet::LinkModel{}, 7);
  }
  natnet::FrameOfData Frame() {
    fleet->Step(0.01);
    return std::get<natnet::FrameOfData>(natnet::Decode(fleet->MocapFrame()).message);
  }
  MocapTracker Tracker(bool z_up = true) {
    MotiveToNetwork m;
    m.z_up = z_up;
    return MocapTracker({{1, 1, &paths[0], 0.05}, {2, 2, &paths[1], 0.05}}, TrackerSettings{}, m);
  }
};

TEST(MocapTracker, GoodFixesAreTheRobotsPositionsInBothUpConventions) {
  Scene s;
  MocapTracker z = s.Tracker(true), y = s.Tracker(false);
  for (int k = 0; k < 20; ++k) {
    natnet::FrameOfData f = s.Frame();
    const double t = 0.01 * (k + 1);
    const auto fz = z.Update(f, t);
    // The same frame as Motive streams it with y up: (x, y, z) -> (x, z, -y),
    // and the yaw about +z becomes one about +y.
    for (natnet::RigidBody& b : f.rigid_bodies) {
      b.position = {b.position.x, b.position.z, -b.position.y};
      b.orientation = {0.0f, b.orientation.z, 0.0f, b.orientation.w};
    }
    const auto fy = y.Update(f, t);
    for (int i = 0; i < 2; ++i) {
      ASSERT_EQ(fz[static_cast<size_t>(i)].status, FixStatus::kGood);
      EXPECT_NEAR(fz[static_cast<size_t>(i)].x_m, s.x0[i],
                  0.003);  // the noise, 0.5 mm a coordinate
      EXPECT_LT(fz[static_cast<size_t>(i)].off_path_m, 0.003);
      EXPECT_FALSE(fz[static_cast<size_t>(i)].stale);
      ASSERT_EQ(fy[static_cast<size_t>(i)].status, FixStatus::kGood);
      EXPECT_NEAR(fy[static_cast<size_t>(i)].x_m, fz[static_cast<size_t>(i)].x_m, 1e-6);
    }
  }
}

TEST(MocapTracker, RefusesUntrackedMissingOffPathJumpsAndSwaps) {
  Scene s;
  MocapTracker tracker = s.Tracker();
  double t = 0.0;
  auto update = [&](natnet::FrameOfData f) { return tracker.Update(f, t += 0.01); };
  ASSERT_EQ(update(s.Frame())[0].status, FixStatus::kGood);
  ASSERT_EQ(update(s.Frame())[1].status, FixStatus::kGood);

  natnet::FrameOfData f = s.Frame();
  f.rigid_bodies[0].params = 0;  // Motive lost it
  EXPECT_EQ(update(f)[0].status, FixStatus::kUntracked);

  f = s.Frame();
  f.rigid_bodies[0].position.x += 0.08f;  // across the lane (lane 1 runs along y)
  f.rigid_bodies[0].position.y += 0.08f;
  const auto off = update(f);
  EXPECT_TRUE(off[0].status == FixStatus::kOffPath || off[0].status == FixStatus::kJump)
      << to_string(off[0].status);

  f = s.Frame();
  const PlanePose ahead = s.paths[0].PoseAt(s.x0[0] + 0.3, 0.1);  // 0.3 m on in 10 ms
  const double h = (90.0 - ahead.heading_deg) * std::numbers::pi / 180.0;
  f.rigid_bodies[0].position.x = static_cast<float>(ahead.x_m - 0.05 * std::cos(h));
  f.rigid_bodies[0].position.y = static_cast<float>(ahead.y_m - 0.05 * std::sin(h));
  EXPECT_EQ(update(f)[0].status, FixStatus::kJump);

  f = s.Frame();
  std::swap(f.rigid_bodies[0].id, f.rigid_bodies[1].id);  // Motive swapped the labels
  const auto swapped = update(f);
  EXPECT_EQ(swapped[0].status, FixStatus::kSwap);
  EXPECT_EQ(swapped[1].status, FixStatus::kSwap);
  EXPECT_NEAR(*swapped[0].last_good_x_m, s.x0[0], 0.003);  // the last good fixes stay

  // Missing for longer than stale_after_s (0.1 s): stale; then good again.
  RobotFix last;
  for (int k = 0; k < 12; ++k) {
    f = s.Frame();
    f.rigid_bodies.erase(f.rigid_bodies.begin());
    last = update(f)[0];
    EXPECT_EQ(last.status, FixStatus::kMissing);
  }
  EXPECT_TRUE(last.stale);
  const auto back = update(s.Frame());
  EXPECT_EQ(back[0].status, FixStatus::kGood);
  EXPECT_FALSE(back[0].stale);
  EXPECT_FALSE(back[1].stale);
}

}  // namespace
}  // namespace intman::mocap
