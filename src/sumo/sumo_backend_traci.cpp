// The SUMO backend over TraCI (libtracicpp): a sumo or sumo-gui child process
// started here, or a SUMO the user started with --remote-port.
#define LIBTRACI 1
#include <libsumo/libtraci.h>

#include <chrono>
#include <thread>

#include "sumo/sumo_backend_factories.hpp"
#include "sumo/sumo_world.hpp"
#include "util/interrupt.hpp"

namespace intman {
namespace {

struct LibtraciApi {
  using Simulation = libtraci::Simulation;
  using Vehicle = libtraci::Vehicle;
  using VehicleType = libtraci::VehicleType;
  using Route = libtraci::Route;
  using Lane = libtraci::Lane;
};

// Connects to a SUMO started with --remote-port, trying every 0.1 s for
// options.traci_wait_s (a user may start SUMO after intman) and polling the
// interrupt between tries. libtraci's own retries sleep a second each and
// cannot be interrupted, so it is asked for one try at a time.
void AttachToSumo(const SumoBackendOptions& options) {
  using Clock = std::chrono::steady_clock;
  const auto deadline = Clock::now() + std::chrono::duration<double>(options.traci_wait_s);
  for (;;) {
    try {
      libtraci::Simulation::init(options.traci_port, /*numRetries=*/0, options.traci_host);
      return;
    } catch (const std::exception&) {
      if (Clock::now() >= deadline)
        throw InputError(fmt::format(
            "--traci {}:{}: no SUMO answered there within {} s (start sumo with --remote-port "
            "{} first, or give --traci-wait more time)",
            options.traci_host, options.traci_port, options.traci_wait_s, options.traci_port));
    }
    ThrowIfInterrupted(options.interrupted);
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    ThrowIfInterrupted(options.interrupted);
  }
}

}  // namespace

std::unique_ptr<Backend> MakeTraciBackend(const Network& net, const SumoBackendOptions& options) {
  std::string name;
  try {
    if (options.connection == SumoConnection::kTraciAttach) {
      name = fmt::format("sumo (TraCI {}:{})", options.traci_host, options.traci_port);
      AttachToSumo(options);
    } else {
      name = fmt::format("{} (TraCI)", options.sumo_binary);
      libtraci::Simulation::start(SumoCommandLine(options));
    }
  } catch (const InputError&) {
    throw;
  } catch (const Interrupted&) {
    throw;
  } catch (const std::exception& e) {
    throw InputError(fmt::format("SUMO over TraCI: {}", e.what()));
  }
  auto world = std::make_unique<sumo_detail::SumoWorld<LibtraciApi>>(net, options, name);
  world->Setup();
  return world;
}

}  // namespace intman
