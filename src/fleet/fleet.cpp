#include "fleet/fleet.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include <fmt/format.h>

#include "mocap/natnet_encode.hpp"

namespace intman::fleet {
namespace {

constexpr uint32_t kStatePeriodMs = 50;  // firmware/sketch/intman_3pi: 20 states a second

}  // namespace

void EmulatedLink::Send(std::vector<uint8_t> datagram, double now_s) {
  ++sent_;
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  if (unit(rng_) < model_.loss) {
    ++lost_;
    return;
  }
  const int copies = unit(rng_) < model_.duplication ? 2 : 1;
  for (int i = 0; i < copies; ++i)
    in_flight_.push_back(
        {now_s + model_.delay_s + model_.jitter_s * unit(rng_), order_++, datagram});
}

std::vector<std::vector<uint8_t>> EmulatedLink::Deliver(double now_s) {
  std::vector<InFlight> due;
  std::erase_if(in_flight_, [&](InFlight& f) {
    if (f.arrival_s > now_s + 1e-12) return false;
    due.push_back(std::move(f));
    return true;
  });
  std::sort(due.begin(), due.end(), [](const InFlight& a, const InFlight& b) {
    return a.arrival_s != b.arrival_s ? a.arrival_s < b.arrival_s : a.order < b.order;
  });
  std::vector<std::vector<uint8_t>> out;
  for (InFlight& f : due) out.push_back(std::move(f.datagram));
  return out;
}

Fleet::Fleet(const std::vector<RobotSpec>& robots, const RobotModel& model, const LinkModel& link,
             uint64_t seed)
    : model_(model), noise_(seed) {
  for (size_t i = 0; i < robots.size(); ++i) {
    const RobotSpec& s = robots[i];
    if ((s.path == nullptr) == (s.circuit == nullptr))
      throw std::invalid_argument("fleet: a robot needs a path or a circuit");
    if (s.id < 0 || s.id > 255) throw std::invalid_argument("fleet: robot ids are 0 .. 255");
    intman_robot::CoreConfig core = model.core;
    core.robot_id = static_cast<uint8_t>(s.id);
    auto r = std::unique_ptr<Robot>(new Robot{s,
                                              intman_robot::RobotCore(core),
                                              {},
                                              EmulatedLink(link, seed + 2 * i + 1),
                                              EmulatedLink(link, seed + 2 * i + 2),
                                              s.x0_m,
                                              0.0,
                                              0.0});
    r->lane = s.lane;
    r->next_lane = s.next_lane;
    r->path = s.circuit ? &s.circuit->Leg(s.lane, s.next_lane != 0 ? s.next_lane : s.lane) : s.path;
    robots_.push_back(std::move(r));
  }
}

Fleet::Robot& Fleet::Find(int id) {
  for (auto& r : robots_)
    if (r->spec.id == id) return *r;
  throw std::invalid_argument(fmt::format("fleet: no robot {}", id));
}
const Fleet::Robot& Fleet::Find(int id) const { return const_cast<Fleet*>(this)->Find(id); }

void Fleet::SendToRobot(int id, std::vector<uint8_t> datagram) {
  Find(id).to_robot.Send(std::move(datagram), t_);
}

void Fleet::SetLink(int id, const LinkModel& to_robot, const LinkModel& from_robot) {
  Robot& r = Find(id);
  r.to_robot.set_model(to_robot);
  r.from_robot.set_model(from_robot);
}

void Fleet::Step(double dt) {
  t_ += dt;
  const uint32_t now = clock_ms();
  uint8_t reply[intman_link::kMaxFrameSize];
  for (auto& rp : robots_) {
    Robot& r = *rp;
    // The XBee writes each datagram to the UART; the core reads frames.
    for (const auto& d : r.to_robot.Deliver(t_))
      for (uint8_t byte : d) {
        if (!r.reader.Push(byte) || r.reader.overflowed() || r.reader.size() == 0) continue;
        const size_t n =
            r.core.OnFrame(r.reader.frame(), r.reader.size(), now, reply, sizeof(reply));
        if (n > 0) r.from_robot.Send({reply, reply + n}, t_);
      }
    const double command = r.core.Step(now, static_cast<float>(r.odometry), static_cast<float>(dt));
    const double target = std::clamp(command, 0.0, model_.saturation_mps);
    r.v += (target - r.v) * std::min(1.0, dt / model_.motor_lag_s);
    const double moved = r.v * dt;
    Advance(r, moved);
    r.odometry += moved * model_.odometry_scale;
    // The robot reports its state every 50 ms, as the 3pi+ sketch does: once
    // 50 ms of its clock have passed, whatever the control period.
    if (now - r.last_state_ms >= kStatePeriodMs) {
      r.last_state_ms = now;
      const size_t n = r.core.StateFrame(now, reply, sizeof(reply));
      if (n > 0) r.from_robot.Send({reply, reply + n}, t_);
    }
    for (auto& d : r.from_robot.Deliver(t_)) to_pc_.push_back({r.spec.id, std::move(d)});
  }
}

void Fleet::Advance(Robot& r, double moved) {
  const LabCircuit* c = r.spec.circuit;
  if (!c) {
    r.x = std::min(r.x + moved, r.path->x_max());
    return;
  }
  // Until its RoI end the robot may still be routed elsewhere: the legs of a
  // lane share the path up to there.
  if (r.next_lane == 0) {
    const int routed = r.core.next_lane();
    const auto lanes = c->lanes();
    const int to = std::find(lanes.begin(), lanes.end(), routed) != lanes.end() ? routed : r.lane;
    r.path = &c->Leg(r.lane, to);
    if (r.x + moved >= c->RoiEnd(r.lane)) r.next_lane = to;
  }
  r.x += moved;
  const int to = r.next_lane != 0 ? r.next_lane : r.lane;
  const double end = c->LegEnd(r.lane, to);
  if (r.x >= end) {
    r.x = c->RoiStart(to) + (r.x - end);
    r.lane = to;
    r.next_lane = 0;
    r.path = &c->Leg(to, to);
    ++r.laps;
  }
}

std::vector<Fleet::FromRobot> Fleet::ReceiveFromRobots() {
  std::vector<FromRobot> out(std::make_move_iterator(to_pc_.begin()),
                             std::make_move_iterator(to_pc_.end()));
  to_pc_.clear();
  return out;
}

PlanePose Fleet::pose(int id) const {
  const Robot& r = Find(id);
  return r.path->PoseAt(r.x, r.spec.length_m);
}
int Fleet::lane(int id) const { return Find(id).lane; }
int Fleet::next_lane(int id) const { return Find(id).next_lane; }
int Fleet::laps(int id) const { return Find(id).laps; }
double Fleet::x(int id) const { return Find(id).x; }
double Fleet::v(int id) const { return Find(id).v; }
const intman_robot::RobotCore& Fleet::core(int id) const { return Find(id).core; }

std::vector<uint8_t> Fleet::MocapFrame() {
  natnet::FrameOfData f;
  f.frame_number = frame_number_++;
  f.timestamp_s = t_;
  const auto ticks = static_cast<uint64_t>(t_ * 1e6);
  f.mid_exposure_ticks = f.data_received_ticks = f.transmit_ticks = ticks;
  std::normal_distribution<double> noise(0.0, model_.mocap_noise_m);
  for (const auto& rp : robots_) {
    const Robot& r = *rp;
    const PlanePose front = r.path->PoseAt(r.x, r.spec.length_m);
    // Heading: navigational degrees (0 = +y, clockwise); the body's centre is
    // half a length behind its front.
    const double h = front.heading_deg * std::numbers::pi / 180.0;
    const double dx = std::sin(h), dy = std::cos(h);
    natnet::RigidBody b;
    b.id = r.spec.id;
    const double n1 = model_.mocap_noise_m > 0 ? noise(noise_) : 0.0;
    const double n2 = model_.mocap_noise_m > 0 ? noise(noise_) : 0.0;
    b.position = {static_cast<float>(front.x_m - 0.5 * r.spec.length_m * dx + n1),
                  static_cast<float>(front.y_m - 0.5 * r.spec.length_m * dy + n2), 0.05f};
    // Yaw about +z, counter-clockwise from +x: atan2(dy, dx).
    const double yaw = std::atan2(dy, dx);
    b.orientation = {0.0f, 0.0f, static_cast<float>(std::sin(yaw / 2)),
                     static_cast<float>(std::cos(yaw / 2))};
    b.params = 1;  // tracking valid
    f.rigid_bodies.push_back(b);
  }
  return natnet::EncodeFrame(f, {3, 0, 0, 0});
}

}  // namespace intman::fleet
