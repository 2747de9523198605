// IntMan on a Pololu 3pi+ 32U4 Turtle edition: the thin sketch around the
// portable firmware core (firmware/core, firmware/link). The XBee S6B in
// transparent mode is on Serial1 (the 32U4's UART, 57600 baud): every byte
// it writes goes to the core's FrameReader; replies go back the same way.
//
// Needs the Arduino IDE with Pololu's "Pololu A-Star Boards" package (board
// "Pololu A-Star 32U4") and the Pololu3piPlus32U4 library (Library Manager:
// "3pi+"); copy firmware/core/robot_core.{h,cpp} and
// firmware/link/link_protocol.{h,cpp} next to this file. Neither the board
// package nor the library is in Debian, so CI compiles only the core and the
// link for the ATmega32U4 (tests/firmware/avr_build.cmake), not this sketch.
//
// Not run on a robot yet: a sketch of how the core sits on the hardware.
//
// The core gives the forward speed; the line follower steers with the line
// sensors (a PD controller on the line position), and at a branch of the
// perimeter ring (both outer sensors dark) it turns off when the branch is
// the one of the routed lane (core.next_lane()): the branches come in the
// ring's order after the robot's exit, kBranchAfterExit says which.
#include <Pololu3piPlus32U4.h>

#include "robot_core.h"

using namespace Pololu3piPlus32U4;

namespace {

const uint8_t kRobotId = 1;  // this robot's id on the link (its rigid body in Motive)
// The lane whose exit it last came out of where it is put on the ring at the
// start (the leg `intman run` reports for its next_lane and before_entry_m).
const uint8_t kFirstLeg = 4;
// Turtle edition: 75.81:1 gearmotors, 12 counts per motor revolution, 32 mm wheels.
const float kMetresPerCount = 3.14159265f * 0.032f / (12.0f * 75.81f);
const float kMaxSpeedMps = 0.4f;  // motors.setSpeeds(400, 400)
const uint16_t kControlPeriodMs = 10;
// The ring's branches after leaving lane L (1-based, counter-clockwise): the
// k-th branch met leads into lane kBranchAfterExit[L - 1][k].
const uint8_t kBranchAfterExit[4][4] = {{3, 2, 1, 4}, {4, 3, 2, 1}, {1, 4, 3, 2}, {2, 1, 4, 3}};

Motors motors;
Encoders encoders;
LineSensors lineSensors;
ButtonA buttonA;

intman_robot::CoreConfig Config() {
  intman_robot::CoreConfig c;
  c.robot_id = kRobotId;
  return c;
}
intman_robot::RobotCore core(Config());
intman_link::FrameReader reader;

float odometry_m = 0.0f;
uint32_t last_step_ms = 0, last_state_ms = 0;
int16_t last_error = 0;
uint8_t lane_exited = kFirstLeg, branches_seen = 0;
bool on_branch = false, turning_off = false;

void Send(const uint8_t* frame, size_t n) { Serial1.write(frame, n); }

}  // namespace

void setup() {
  Serial1.begin(57600);
  // Calibrate the line sensors by sweeping over the line (button A).
  buttonA.waitForButton();
  for (uint16_t i = 0; i < 80; i++) {
    motors.setSpeeds(i < 20 || i >= 60 ? 60 : -60, i < 20 || i >= 60 ? -60 : 60);
    lineSensors.calibrate();
  }
  motors.setSpeeds(0, 0);
  encoders.getCountsAndResetLeft();
  encoders.getCountsAndResetRight();
}

void loop() {
  uint8_t reply[intman_link::kMaxFrameSize];
  while (Serial1.available() > 0) {
    if (!reader.Push(static_cast<uint8_t>(Serial1.read())) || reader.size() == 0) continue;
    const size_t n = core.OnFrame(reader.frame(), reader.size(), millis(), reply, sizeof(reply));
    if (n > 0) Send(reply, n);
  }
  const uint32_t now = millis();
  if (now - last_step_ms < kControlPeriodMs) return;
  const float dt = (now - last_step_ms) / 1000.0f;
  last_step_ms = now;
  const int16_t left = encoders.getCountsAndResetLeft();
  const int16_t right = encoders.getCountsAndResetRight();
  odometry_m += 0.5f * (left + right) * kMetresPerCount;
  const float speed = core.Step(now, odometry_m, dt);

  // Steering: a PD controller on the line position (0 .. 4000, 2000 centred).
  uint16_t values[5];
  const int16_t position = static_cast<int16_t>(lineSensors.readLineBlack(values));
  const bool branch = values[0] > 700 && values[4] > 700;
  if (branch && !on_branch) {  // a new branch of the ring
    const uint8_t lane = core.next_lane();
    turning_off = lane != 0 && lane_exited != 0 &&
                  kBranchAfterExit[lane_exited - 1][branches_seen % 4] == lane;
    ++branches_seen;
  }
  on_branch = branch;
  int16_t error = position - 2000;
  if (on_branch && turning_off) error = 1500;   // follow the branch's line to the left
  const int16_t turn = error / 4 + 6 * (error - last_error);
  last_error = error;
  const int16_t base = static_cast<int16_t>(400.0f * speed / kMaxSpeedMps);
  motors.setSpeeds(base > 0 ? constrain(base + turn, 0, 400) : 0,
                   base > 0 ? constrain(base - turn, 0, 400) : 0);
  if (turning_off && !on_branch) {  // into the RoI of the routed lane
    lane_exited = core.next_lane();
    branches_seen = 0;
    turning_off = false;
  }
  if (now - last_state_ms >= 50) {  // the robot's state, 20 times a second
    last_state_ms = now;
    const size_t n = core.StateFrame(now, reply, sizeof(reply));
    if (n > 0) Send(reply, n);
  }
}
