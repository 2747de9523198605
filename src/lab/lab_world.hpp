#pragma once
// The lab's entry in the world registry (run/world_registry.hpp): the lab
// robots over their links and the mocap, or the fleet emulator in lock step,
// or a recorded session played back, as --lab-config and --replay-session say.
// The lab chooses its own transport; the emulator's comes from the caller
// (src/fleet builds on src/lab, so the composition root hands it in).
#include <cstdint>
#include <functional>
#include <memory>

#include "lab/lab_backend.hpp"
#include "lab/lab_config.hpp"
#include "lab/lab_transport.hpp"
#include "network/lab_circuit.hpp"
#include "run/prepared_run.hpp"
#include "run/world_registry.hpp"

namespace intman {

// The fleet emulator's transport for `config` (config.emulator is set) on
// `circuit`; std::invalid_argument when the emulator cannot be built.
using EmulatorTransportMaker = std::function<std::unique_ptr<lab::LabTransport>(
    const lab::LabConfig& config, std::shared_ptr<const LabCircuit> circuit, double length_m,
    uint64_t run_seed)>;

// "lab". A configuration with an [emulator] table runs on `make_emulator`.
WorldEntry LabWorld(EmulatorTransportMaker make_emulator);

// The lab's pieces, for harnesses that keep a hand on the transport (the
// tests reach the emulated robots' true states), of a run prepared in the lab
// world: its configuration, the circuit of the run's network, and the backend
// on it over `transport` (null: the configuration's).
const lab::LabConfig& LabConfigOf(const PreparedRun& run);
std::shared_ptr<const LabCircuit> MakeLabCircuit(const PreparedRun& run);
std::unique_ptr<lab::LabBackend> MakeLabBackend(const PreparedRun& run,
                                                std::shared_ptr<const LabCircuit> circuit,
                                                std::unique_ptr<lab::LabTransport> transport);

}  // namespace intman
