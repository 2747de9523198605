// A robot-side use of the link (read frames from the UART, decode them,
// answer pings): what the AVR build links, so that avr-size reports the
// flash and RAM the link costs on the ATmega32U4 (tests/firmware/avr_build.cmake).
#include <avr/io.h>

#include "link_protocol.h"

using namespace intman_link;

static FrameReader reader;
static uint8_t reply[kMaxFrameSize];

int main() {
  UCSR1B = (1 << RXEN1) | (1 << TXEN1);
  for (;;) {
    while (!(UCSR1A & (1 << RXC1))) {
    }
    if (!reader.Push(UDR1) || reader.size() == 0) continue;
    Message m;
    if (Decode(reader.frame(), reader.size(), &m) != kOk || m.type != kPing) continue;
    Message pong;
    pong.type = kPong;
    pong.robot = m.robot;
    pong.sequence = m.sequence;
    pong.pong.nonce = m.ping.nonce;
    pong.pong.t_host_ms = m.ping.t_host_ms;
    pong.pong.t_robot_ms = 0;
    const size_t n = Encode(pong, reply, sizeof(reply));
    for (size_t i = 0; i < n; ++i) {
      while (!(UCSR1A & (1 << UDRE1))) {
      }
      UDR1 = reply[i];
    }
  }
}
