// The SUMO backend in-process, through libsumo.
#include <libsumo/libsumo.h>

#include <atomic>
#include <iostream>
#include <optional>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include "sumo/sumo_backend_factories.hpp"
#include "sumo/sumo_messages.hpp"
#include "sumo/sumo_world.hpp"

namespace intman {
namespace {

struct LibsumoApi {
  using Simulation = libsumo::Simulation;
  using Vehicle = libsumo::Vehicle;
  using VehicleType = libsumo::VehicleType;
  using Route = libsumo::Route;
  using Lane = libsumo::Lane;
};

// libsumo is a process-wide singleton: one simulation at a time.
std::atomic<bool> g_libsumo_running{false};

// SUMO writes its messages to std::cerr. While loading they are held back:
// a load that fails becomes one line, and one that succeeds passes them on.
class HeldBackCerr {
 public:
  HeldBackCerr() : original_(std::cerr.rdbuf(held_.rdbuf())) {}
  ~HeldBackCerr() { Restore(); }
  HeldBackCerr(const HeldBackCerr&) = delete;
  HeldBackCerr& operator=(const HeldBackCerr&) = delete;
  // Puts std::cerr back and returns what SUMO wrote meanwhile.
  std::string Restore() {
    if (original_ != nullptr) std::cerr.rdbuf(original_);
    original_ = nullptr;
    return held_.str();
  }

 private:
  std::ostringstream held_;
  std::streambuf* original_;
};

// While a libsumo simulation runs, std::cerr leaves out SUMO's meaningless
// "Suspicious right_before_left junction" warning (sumo_messages.hpp).
std::optional<sumo_detail::SumoWarningFilter> g_cerr_filter;

void StopFilteringCerr() {
  if (!g_cerr_filter) return;
  if (std::cerr.rdbuf() == &*g_cerr_filter) std::cerr.rdbuf(g_cerr_filter->out());
  g_cerr_filter->Flush();
  g_cerr_filter.reset();
}

}  // namespace

std::unique_ptr<Backend> MakeLibsumoBackend(const Network& net, const SumoBackendOptions& options) {
  if (g_libsumo_running.exchange(true))
    throw std::logic_error(
        "libsumo runs one simulation per process and one is running; shut it down first, or "
        "run over TraCI (--traci / --gui)");
  auto world = std::make_unique<sumo_detail::SumoWorld<LibsumoApi>>(net, options, "sumo (libsumo)");
  world->set_on_close([] {
    StopFilteringCerr();
    g_libsumo_running = false;
  });
  HeldBackCerr held;
  try {
    std::vector<std::string> args = SumoCommandLine(options);
    args.erase(args.begin());  // load() takes the options without the program name
    libsumo::Simulation::load(args);
  } catch (const std::exception& e) {
    g_libsumo_running = false;
    const std::string printed = held.Restore();
    throw InputError(sumo_detail::SumoLoadFailure(printed, e.what()));
  }
  std::cerr << held.Restore() << std::flush;
  g_cerr_filter.emplace(std::cerr.rdbuf());
  std::cerr.rdbuf(&*g_cerr_filter);
  world->Setup();
  return world;
}

}  // namespace intman
