// A robot-side use of the firmware core (frames from the UART into the core,
// its pongs and state back, its speed command each step): what the AVR build
// links, so that avr-size reports the flash and RAM the link and the core
// cost on the ATmega32U4 (tests/firmware/avr_build.cmake). The 3pi+ sketch
// adds the encoders, the line follower and the motors.
#include <avr/io.h>

#include "link_protocol.h"
#include "robot_core.h"

using namespace intman_link;

static intman_robot::CoreConfig Config() {
  intman_robot::CoreConfig c;
  c.robot_id = 1;
  return c;
}
// Static, so that avr-size counts the core's state in RAM.
static intman_robot::RobotCore core(Config());
static intman_link::FrameReader reader;
static uint8_t reply[kMaxFrameSize];
static volatile float speed_command;
static volatile uint32_t clock_ms;  // the sketch's millis()

static void SendFrame(size_t n) {
  for (size_t i = 0; i < n; ++i) {
    while (!(UCSR1A & (1 << UDRE1))) {
    }
    UDR1 = reply[i];
  }
}

int main() {
  UCSR1B = (1 << RXEN1) | (1 << TXEN1);
  float s = 0.0f;
  for (;;) {
    if (UCSR1A & (1 << RXC1)) {
      if (reader.Push(UDR1) && reader.size() > 0)
        SendFrame(core.OnFrame(reader.frame(), reader.size(), clock_ms, reply, sizeof(reply)));
    }
    speed_command = core.Step(clock_ms, s, 0.01f);
    s += speed_command * 0.01f;
    if ((clock_ms & 0x3f) == 0) SendFrame(core.StateFrame(clock_ms, reply, sizeof(reply)));
  }
}
