#include "fleet/fleet_transport.hpp"

#include <stdexcept>

namespace intman::fleet {

FleetTransport::FleetTransport(const lab::LabConfig& config,
                               std::shared_ptr<const LabCircuit> circuit_ptr, double length_m,
                               uint64_t run_seed)
    : circuit_(std::move(circuit_ptr)) {
  const LabCircuit& circuit = *circuit_;
  if (!config.emulator) throw std::invalid_argument("fleet transport: no [emulator] settings");
  emulator_ = *config.emulator;
  std::vector<RobotSpec> specs;
  for (const lab::LabRobotConfig& rc : config.robots) {
    const LabCircuit::RingPlace place = circuit.BeforeEntry(rc.next_lane, rc.before_entry_m);
    RobotSpec s;
    s.id = rc.id;
    s.length_m = length_m;
    s.x0_m = place.x;
    s.circuit = &circuit;
    s.lane = place.lane;
    s.next_lane = rc.next_lane;
    specs.push_back(s);
  }
  RobotModel model;
  model.motor_lag_s = emulator_.motor_lag_s;
  model.saturation_mps = emulator_.saturation_mps;
  model.mocap_noise_m = emulator_.mocap_noise_m;
  LinkModel link{emulator_.delay_s, emulator_.jitter_s, emulator_.loss, emulator_.duplication};
  fleet_ = std::make_unique<Fleet>(specs, model, link, emulator_.seed.value_or(run_seed));
  // The mocap's rigid bodies are the robots' ids in the emulator.
  for (const lab::LabRobotConfig& rc : config.robots)
    if (rc.rigid_body != rc.id)
      throw std::invalid_argument("fleet transport: the emulator's rigid bodies are the robot ids");
}

void FleetTransport::AdvanceTo(double t_s) {
  while (fleet_->now_s() < t_s - 1e-9) {
    if (!cut_ && emulator_.cut_robot != 0 && fleet_->now_s() >= emulator_.cut_at_s - 1e-9) {
      LinkModel dead;
      dead.loss = 1.0;
      fleet_->SetLink(emulator_.cut_robot, dead, dead);
      cut_ = true;
    }
    fleet_->Step(emulator_.step_s);
    const std::vector<uint8_t> bytes = fleet_->MocapFrame();
    natnet::Packet p = natnet::Decode(bytes, {3, 0, 0, 0});
    if (auto* f = std::get_if<natnet::FrameOfData>(&p.message)) frames_.push_back(std::move(*f));
  }
}

void FleetTransport::SendToRobot(int robot, const std::vector<uint8_t>& datagram) {
  fleet_->SendToRobot(robot, datagram);
}

std::vector<lab::LinkDatagram> FleetTransport::ReceiveFromRobots() {
  std::vector<lab::LinkDatagram> out;
  for (auto& d : fleet_->ReceiveFromRobots()) out.push_back({d.robot, std::move(d.datagram)});
  return out;
}

std::vector<natnet::FrameOfData> FleetTransport::ReceiveFrames() {
  std::vector<natnet::FrameOfData> out;
  out.swap(frames_);
  return out;
}

}  // namespace intman::fleet
