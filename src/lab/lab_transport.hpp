#pragma once
// What the lab backend exchanges with the lab: robot-link datagrams (to and
// from each robot's XBee) and motion-capture frames. Two implementations:
// UDP to real robots or to `intman-fleet` in another process, on the wall
// clock (lab/udp_transport.hpp), and the fleet emulator in this process in
// lock step (fleet/fleet_transport.hpp), whose time passes only when the run
// advances it. A recording wraps either, and a replay stands in for both
// (lab/lab_session.hpp).
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "mocap/natnet.hpp"
#include "world/backend.hpp"

namespace intman::lab {

struct LinkDatagram {
  int robot = 0;
  std::vector<uint8_t> bytes;
};

class LabTransport {
 public:
  virtual ~LabTransport() = default;
  virtual std::string name() const = 0;
  virtual ClockKind clock() const = 0;
  // The transport's own time [s] (monotonic; its zero is its own).
  virtual double Now() const = 0;
  // Lock step: the emulated lab runs until `t_s`; steady: waits for it,
  // receiving meanwhile.
  virtual void AdvanceTo(double t_s) = 0;
  virtual void SendToRobot(int robot, const std::vector<uint8_t>& datagram) = 0;
  // What arrived since the last call, in arrival order.
  virtual std::vector<LinkDatagram> ReceiveFromRobots() = 0;
  virtual std::vector<natnet::FrameOfData> ReceiveFrames() = 0;
  // The operator's e-stop as this session has it (`asked`: the backend's
  // flag, signal or file): passed on live, the recorded one in a replay.
  virtual bool OperatorEStop(bool asked) { return asked; }
  // The run ends early here (LabBackend::EndEarly; `reason` in one line): a
  // recording marks the session there.
  virtual void MarkEndedEarly(const std::string& /*reason*/) {}
  // A replay whose session ended early here: the reason it recorded (the
  // mark is played). Nothing otherwise, and for a live transport.
  virtual std::optional<std::string> EndedEarly() { return std::nullopt; }
  // The session is over (the backend has shut down): a recording is written
  // out, a replay checks that it was played to its end.
  virtual void Close() {}
};

}  // namespace intman::lab
