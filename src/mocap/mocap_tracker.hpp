#pragma once
// From motion-capture frames to the robots' lane coordinates, trusting a
// measurement only when it is plausible: each robot's rigid body is mapped
// from Motive's frame to the network's, its front is projected onto the
// robot's lane path (LanePathShape::Project), and the fix is refused when
// Motive does not track the body, the body is missing from the frame, it lies
// off the path, or it moved further than the robot can since its last good
// fix (a jump; a jump or a step off the path that lands where another
// tracked robot is, is an identity swap). A robot without a good fix for stale_after_s is stale.
// The lab backend stops a robot whose fix is not good and treats it as a stopped obstacle.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "mocap/natnet.hpp"
#include "network/lane_path_shape.hpp"

namespace intman::mocap {

// Motive's frame to the network's plane: the up axis Motive streams with (z
// up: the plane is (X, Y); y up: the plane is (X, -Z)), then a rotation by
// yaw about up and an offset.
struct MotiveToNetwork {
  bool z_up = true;
  double yaw_deg = 0.0;  // counter-clockwise
  Point2 offset;         // [m], network frame
  Point2 Map(const natnet::Vec3& p) const;
  // The body's heading in the network plane, counter-clockwise from +x [rad].
  double Heading(const natnet::Quaternion& q) const;
};

struct TrackedRobot {
  int robot = 0;
  int rigid_body = 0;
  const LanePathShape* path = nullptr;  // its current lane path; not owned
  double body_to_front_m = 0.05;        // from the body's origin to the robot's front
};

struct TrackerSettings {
  double max_off_path_m = 0.05;  // farther from the path: not this robot, or off its line
  double max_speed_mps = 0.5;    // faster than the robots can move: a jump
  double jump_margin_m = 0.03;   // allowance for noise on top of max_speed * dt
  double stale_after_s = 0.1;
};

enum class FixStatus {
  kGood,
  kUntracked,  // Motive does not track the body (its tracking-valid bit)
  kMissing,    // the body is not in the frame
  kOffPath,    // farther than max_off_path_m from the robot's path
  kJump,       // further from the last good fix than the robot could move
  kSwap,       // a jump or a step off the path onto another robot's last good
               // position: swapped identities
};
std::string to_string(FixStatus status);

struct RobotFix {
  int robot = 0;
  FixStatus status = FixStatus::kMissing;
  double x_m = 0.0;  // the measured lane coordinate (front), when measured
  double off_path_m = 0.0;
  std::optional<double> last_good_x_m, last_good_t_s;
  bool stale = true;  // no good fix within stale_after_s (or none yet)
};

class MocapTracker {
 public:
  MocapTracker(std::vector<TrackedRobot> robots, const TrackerSettings& settings,
               const MotiveToNetwork& frame);
  // One frame received at t_s (the run's clock): a fix per robot, in the
  // order of the robots given.
  std::vector<RobotFix> Update(const natnet::FrameOfData& frame, double t_s);
  // The robot has a new path (it re-entered on another lane); the next fix
  // is not compared with the old path's, but with x_now on the new one when
  // given (where the robot was at its last good fix, in the new path's x).
  void SetPath(int robot, const LanePathShape* path, std::optional<double> x_now = std::nullopt);

 private:
  struct State {
    TrackedRobot spec;
    std::optional<double> good_x, good_t;
    std::optional<Point2> good_point;  // in the plane, for the swap test
  };
  std::vector<State> robots_;
  TrackerSettings settings_;
  MotiveToNetwork frame_;
};

}  // namespace intman::mocap
