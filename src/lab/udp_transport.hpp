#pragma once
// The lab over the network, on the wall clock: each robot's XBee at its
// UDP address (it writes each datagram to the robot's UART and sends what the
// robot writes back), and Motive through the NatNet client. The same
// transport drives `intman-fleet` running in another process.
#include <memory>

#include "lab/lab_config.hpp"
#include "lab/lab_transport.hpp"

namespace intman::lab {

// Opens a socket per robot and connects to the NatNet server. Throws
// InputError for a bad address, WorldError when the mocap does not answer.
std::unique_ptr<LabTransport> MakeUdpTransport(const LabConfig& config);

}  // namespace intman::lab
