#include "mocap/mocap_tracker.hpp"

#include <limits>

#include <cmath>
#include <numbers>
#include <stdexcept>

#include <fmt/format.h>

namespace intman::mocap {

Point2 MotiveToNetwork::Map(const natnet::Vec3& p) const {
  const double u = p.x, w = z_up ? p.y : -p.z;
  const double a = yaw_deg * std::numbers::pi / 180.0;
  return {offset.x + std::cos(a) * u - std::sin(a) * w,
          offset.y + std::sin(a) * u + std::cos(a) * w};
}

double MotiveToNetwork::Heading(const natnet::Quaternion& q) const {
  // The body's +x axis rotated by q, in Motive's frame.
  const double x = 1 - 2 * (q.y * q.y + q.z * q.z);
  const double y = 2 * (q.x * q.y + q.w * q.z);
  const double z = 2 * (q.x * q.z - q.w * q.y);
  const double heading = z_up ? std::atan2(y, x) : std::atan2(-z, x);
  return heading + yaw_deg * std::numbers::pi / 180.0;
}

std::string to_string(FixStatus s) {
  switch (s) {
    case FixStatus::kGood:
      return "good";
    case FixStatus::kUntracked:
      return "untracked";
    case FixStatus::kMissing:
      return "missing";
    case FixStatus::kOffPath:
      return "off path";
    case FixStatus::kJump:
      return "jump";
    case FixStatus::kSwap:
      return "identity swap";
  }
  return "unknown";
}

MocapTracker::MocapTracker(std::vector<TrackedRobot> robots, const TrackerSettings& settings,
                           const MotiveToNetwork& frame)
    : settings_(settings), frame_(frame) {
  for (const TrackedRobot& r : robots) {
    if (r.path == nullptr)
      throw std::invalid_argument(fmt::format("mocap tracker: robot {} without a path", r.robot));
    robots_.push_back({r, {}, {}, {}});
  }
}

void MocapTracker::SetPath(int robot, const LanePathShape* path, std::optional<double> x_now) {
  for (State& s : robots_)
    if (s.spec.robot == robot) {
      s.spec.path = path;
      // The old coordinate means nothing on the new path; where the robot is
      // on it, when the caller knows, does.
      if (x_now && s.good_t)
        s.good_x = x_now;
      else
        s.good_x.reset();
      return;
    }
  throw std::invalid_argument(fmt::format("mocap tracker: no robot {}", robot));
}

std::vector<RobotFix> MocapTracker::Update(const natnet::FrameOfData& frame, double t) {
  std::vector<RobotFix> fixes;
  std::vector<std::optional<Point2>> measured(robots_.size());
  for (size_t i = 0; i < robots_.size(); ++i) {
    State& s = robots_[i];
    RobotFix fix;
    fix.robot = s.spec.robot;
    const natnet::RigidBody* body = nullptr;
    for (const natnet::RigidBody& b : frame.rigid_bodies)
      if (b.id == s.spec.rigid_body) body = &b;
    if (body == nullptr) {
      fix.status = FixStatus::kMissing;
    } else if (!body->tracking_valid()) {
      fix.status = FixStatus::kUntracked;
    } else {
      const Point2 origin = frame_.Map(body->position);
      const double h = frame_.Heading(body->orientation);
      const Point2 front{origin.x + s.spec.body_to_front_m * std::cos(h),
                         origin.y + s.spec.body_to_front_m * std::sin(h)};
      measured[i] = front;
      // Near its last good fix when it has one: a path may come back near
      // itself (a lab leg ends where it began).
      const double window = s.good_x ? settings_.max_speed_mps * (t - *s.good_t) +
                                           settings_.jump_margin_m + settings_.max_off_path_m
                                     : std::numeric_limits<double>::infinity();
      LanePathShape::Projection p =
          s.good_x ? s.spec.path->Project(front, *s.good_x - window, *s.good_x + window)
                   : s.spec.path->Project(front);
      // Off the path near there but on it elsewhere: a jump (found below).
      if (s.good_x && p.distance_m > settings_.max_off_path_m) {
        const LanePathShape::Projection anywhere = s.spec.path->Project(front);
        if (anywhere.distance_m <= settings_.max_off_path_m) p = anywhere;
      }
      fix.x_m = p.x;
      fix.off_path_m = p.distance_m;
      fix.status = FixStatus::kGood;
      if (p.distance_m > settings_.max_off_path_m) {
        fix.status = FixStatus::kOffPath;
      } else if (s.good_x) {
        const double reach = settings_.max_speed_mps * (t - *s.good_t) + settings_.jump_margin_m;
        if (std::abs(p.x - *s.good_x) > reach) fix.status = FixStatus::kJump;
      }
    }
    fixes.push_back(fix);
  }
  // A jump, or a step off the path, onto where another robot was last seen:
  // the two bodies' ids swapped.
  for (size_t i = 0; i < robots_.size(); ++i) {
    const FixStatus st = fixes[i].status;
    if ((st != FixStatus::kJump && st != FixStatus::kOffPath) || !measured[i]) continue;
    for (size_t j = 0; j < robots_.size(); ++j) {
      if (j == i || !robots_[j].good_point) continue;
      const double dx = measured[i]->x - robots_[j].good_point->x;
      const double dy = measured[i]->y - robots_[j].good_point->y;
      const double reach =
          settings_.max_speed_mps * (t - *robots_[j].good_t) + settings_.jump_margin_m;
      if (std::hypot(dx, dy) <= reach) fixes[i].status = FixStatus::kSwap;
    }
  }
  for (size_t i = 0; i < robots_.size(); ++i) {
    State& s = robots_[i];
    RobotFix& fix = fixes[i];
    if (fix.status == FixStatus::kGood) {
      s.good_x = fix.x_m;
      s.good_t = t;
      s.good_point = measured[i];
    }
    fix.last_good_x_m = s.good_x;
    fix.last_good_t_s = s.good_t;
    fix.stale = !s.good_t || t - *s.good_t > settings_.stale_after_s;
  }
  return fixes;
}

}  // namespace intman::mocap
