#pragma once
// The fleet emulator's core, in lock step: lab robots that run the firmware
// core (firmware/core/robot_core.h) on a line-following model, each behind an
// emulated XBee link, watched by an emulated motion-capture system that
// publishes NatNet frames of their poses. Everything advances only when
// Step() is called, from seeded random streams, so a run is deterministic.
//
// A robot follows its lane path (LanePathShape, the lab network's) exactly
// sideways: the line follower is not modelled, its speed is. The speed
// follows the core's command with a first-order lag, saturates at the
// motors' limit, and its odometry (what the core tracks against) may drift
// by a scale error. The mocap sees the true pose with Gaussian noise.
#include <cstdint>
#include <deque>
#include <memory>
#include <random>
#include <vector>

#include "mocap/natnet.hpp"
#include "network/lab_circuit.hpp"
#include "network/lane_path_shape.hpp"
#include "robot_core.h"

namespace intman::fleet {

struct RobotModel {
  double motor_lag_s = 0.05;      // first-order lag of the speed behind the command
  double saturation_mps = 0.4;    // the motors' limit
  double odometry_scale = 1.0;    // odometry reads the distance times this
  double mocap_noise_m = 0.0;     // standard deviation of each mocap coordinate
  intman_robot::CoreConfig core;  // the firmware's parameters (robot_id is set per robot)
};

// One direction of an XBee link: every datagram arrives after delay plus a
// uniform jitter, unless lost; some arrive twice.
struct LinkModel {
  double delay_s = 0.005;
  double jitter_s = 0.0;
  double loss = 0.0;         // probability a datagram is lost
  double duplication = 0.0;  // probability it arrives twice
};

class EmulatedLink {
 public:
  EmulatedLink(const LinkModel& model, uint64_t seed) : model_(model), rng_(seed) {}
  void Send(std::vector<uint8_t> datagram, double now_s);
  // The datagrams due by now, in arrival order.
  std::vector<std::vector<uint8_t>> Deliver(double now_s);
  void set_model(const LinkModel& model) { model_ = model; }
  int sent() const { return sent_; }
  int lost() const { return lost_; }

 private:
  struct InFlight {
    double arrival_s;
    uint64_t order;
    std::vector<uint8_t> datagram;
  };
  LinkModel model_;
  std::mt19937_64 rng_;
  std::vector<InFlight> in_flight_;
  uint64_t order_ = 0;
  int sent_ = 0, lost_ = 0;
};

// A robot follows one lane path to its end, or loops on the lab circuit: it
// starts on the leg (lane, next_lane) and, on each later leg, commits at the
// leg's RoI end to the lane its core was last routed to (kRoute; none: the
// same lane again, once round the ring), whose leg it joins at that lane's
// RoI entry.
struct RobotSpec {
  int id = 0;                           // robot id on the link and mocap rigid-body id
  const LanePathShape* path = nullptr;  // not owned; null with a circuit
  double length_m = 0.1;
  double x0_m = 0.0;                    // its front on the path (the first leg) at the start
  const LabCircuit* circuit = nullptr;  // not owned
  int lane = 0;                         // with a circuit: the lane of its first leg,
  int next_lane = 0;                    // and that leg's next lane (0: routed by its core)
};

class Fleet {
 public:
  Fleet(const std::vector<RobotSpec>& robots, const RobotModel& model, const LinkModel& link,
        uint64_t seed);

  // A datagram from the PC to robot `id` (a link frame, its 0x00 included).
  void SendToRobot(int id, std::vector<uint8_t> datagram);
  // Advances every robot by dt: deliveries, the cores' control steps, motion.
  void Step(double dt_s);
  // The datagrams the robots sent that reached the PC by now, with their senders.
  struct FromRobot {
    int robot = 0;
    std::vector<uint8_t> datagram;
  };
  std::vector<FromRobot> ReceiveFromRobots();
  // A NatNet 3.0 frame of data with every robot as a rigid body at its
  // centre, heading about +z (Motive streaming z up, in the network frame).
  std::vector<uint8_t> MocapFrame();

  double now_s() const { return t_; }
  uint32_t clock_ms() const { return static_cast<uint32_t>(t_ * 1000.0 + 0.5); }
  size_t size() const { return robots_.size(); }
  // The true state of robot `id` (x on its current path: with a circuit, its leg).
  double x(int id) const;
  // With a circuit: the lane of its current leg, and the next lane (0 while
  // it may still change); legs completed.
  int lane(int id) const;
  int next_lane(int id) const;
  int laps(int id) const;
  double v(int id) const;
  PlanePose pose(int id) const;
  const intman_robot::RobotCore& core(int id) const;
  // The link models can change during a run (to cut one robot off).
  void SetLink(int id, const LinkModel& to_robot, const LinkModel& from_robot);

 private:
  struct Robot {
    RobotSpec spec;
    intman_robot::RobotCore core;
    intman_link::FrameReader reader;
    EmulatedLink to_robot, from_robot;
    double x = 0.0, v = 0.0, odometry = 0.0;
    const LanePathShape* path = nullptr;  // the current one
    int lane = 0, next_lane = 0, laps = 0;
    uint32_t last_state_ms = 0;  // when it last reported its state
  };
  void Advance(Robot& r, double moved);
  Robot& Find(int id);
  const Robot& Find(int id) const;

  RobotModel model_;
  std::vector<std::unique_ptr<Robot>> robots_;
  std::mt19937_64 noise_;
  double t_ = 0.0;
  uint32_t frame_number_ = 0;
  std::deque<FromRobot> to_pc_;
};

}  // namespace intman::fleet
