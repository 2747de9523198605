#pragma once
// The robot side of the lab link, as portable C++14 with no Arduino, heap or
// standard library (the 3pi+ sketch calls it; the fleet emulator and the
// tests run it on the PC): it takes the link's frames, tracks the setpoint
// horizon with a PI position controller on top of the horizon's speed, and
// stops the robot on its own when the link goes quiet, the horizon runs out
// or an e-stop comes.
//
// Along the line the robot follows, s is its lane coordinate [m] (odometry:
// the sketch integrates its encoders; the PC corrects s with the motion
// capture in the setpoints). The core commands a forward speed [m/s]; the
// sketch's line follower turns it into wheel speeds.
//
// Clocks: the setpoints' t0 is in the robot's clock. The PC maps its own
// clock to the robot's with the offset it measures by ping/pong (a pong
// carries the robot's clock).
#include <stddef.h>
#include <stdint.h>

#include "link_protocol.h"

namespace intman_robot {

struct CoreConfig {
  uint8_t robot_id = 0;
  uint16_t link_timeout_ms = 300;  // no valid message for this long: hold
  float vmax_mps = 0.4f;           // the robot's saturation
  float brake_mps2 = 1.0f;         // deceleration of hold and of the watchdog stop
  float kp_per_s = 4.0f;           // position error [m] -> speed correction [m/s]
  float ki_per_s2 = 1.0f;
  float integral_limit_m_s = 0.05f;  // anti-windup bound on the integral [m s]
};

class RobotCore {
 public:
  explicit RobotCore(const CoreConfig& config);

  // One frame from the link (without its 0x00). Setpoints replace the horizon
  // (older sequence numbers than the last accepted are ignored); heartbeats
  // set run / hold / e-stop; a ping is answered with a pong frame in `reply`
  // (its size returned; 0 when there is nothing to send). Frames for another
  // robot, or that do not decode, are counted and dropped.
  size_t OnFrame(const uint8_t* frame, size_t size, uint32_t now_ms, uint8_t* reply,
                 size_t capacity);

  // One control step at `now_ms` with the measured lane coordinate: the speed
  // command [m/s], in [0, vmax].
  float Step(uint32_t now_ms, float s_measured_m, float dt_s);

  // A state frame (the last Step's s and command, and the status) into `out`.
  size_t StateFrame(uint32_t now_ms, uint8_t* out, size_t capacity);

  uint8_t status() const;  // intman_link::kStatus* bits
  float command_mps() const { return command_; }
  uint16_t rejected_frames() const { return rejected_; }
  // The lane to turn into at the perimeter ring's next branch (kRoute); 0:
  // none yet, stay on the ring. The sketch's line follower reads it there.
  uint8_t next_lane() const { return next_lane_; }

  // The horizon's target at `now_ms`: linear in s and v between samples.
  // False when the horizon is empty or over.
  bool Target(uint32_t now_ms, float* s_m, float* v_mps) const;

 private:
  CoreConfig config_;
  intman_link::Setpoints horizon_;
  bool have_horizon_ = false;
  bool have_sequence_ = false;
  uint16_t last_sequence_ = 0;
  uint32_t last_message_ms_ = 0;
  bool heard_ = false;
  uint8_t mode_ = intman_link::kHold;  // until the PC says run
  bool estop_ = false, estop_latched_ = false;
  bool timed_out_ = false, horizon_over_ = false;
  float integral_ = 0.0f;
  float command_ = 0.0f;
  float s_ = 0.0f;
  uint16_t state_sequence_ = 0;
  uint16_t rejected_ = 0;
  uint8_t next_lane_ = 0;
};

}  // namespace intman_robot
