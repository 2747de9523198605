#pragma once
// The fleet emulator as the lab backend's transport, in lock step: the lab's
// time is the emulator's, which passes only when the run advances it, so a
// run on it is deterministic from its seeds. Every datagram goes through the
// emulated links to the robots' firmware cores, and the mocap frames are
// NatNet datagrams of the robots' poses, decoded as a real client decodes them.
#include <memory>
#include <string>
#include <vector>

#include "fleet/fleet.hpp"
#include "lab/lab_config.hpp"
#include "lab/lab_transport.hpp"
#include "network/lab_circuit.hpp"

namespace intman::fleet {

class FleetTransport : public lab::LabTransport {
 public:
  // The robots of `config` where it puts them on `circuit`, with the
  // emulator's settings (config.emulator must be set).
  // `run_seed` seeds the emulator when the configuration gives no seed.
  FleetTransport(const lab::LabConfig& config, std::shared_ptr<const LabCircuit> circuit,
                 double length_m, uint64_t run_seed = 1);

  std::string name() const override { return "fleet emulator, lock step"; }
  ClockKind clock() const override { return ClockKind::kSimulated; }
  double Now() const override { return fleet_->now_s(); }
  void AdvanceTo(double t_s) override;
  void SendToRobot(int robot, const std::vector<uint8_t>& datagram) override;
  std::vector<lab::LinkDatagram> ReceiveFromRobots() override;
  std::vector<natnet::FrameOfData> ReceiveFrames() override;

  const Fleet& fleet() const { return *fleet_; }
  Fleet& fleet() { return *fleet_; }

 private:
  lab::EmulatorConfig emulator_;
  std::shared_ptr<const LabCircuit> circuit_;
  std::unique_ptr<Fleet> fleet_;
  std::vector<natnet::FrameOfData> frames_;
  bool cut_ = false;
};

}  // namespace intman::fleet
