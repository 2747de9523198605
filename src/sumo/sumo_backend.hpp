#pragma once
// The SUMO world (docs/design.md §9.5): SUMO moves the robots, the controller
// commands them. Every step the backend reads each robot's lane coordinate
// (SUMO's odometer) and speed, and imposes the plan's speed at the end of the
// step with setSpeed. With SUMO's ballistic update, speed mode 32 (no SUMO
// safety, acceleration or right-of-way limits) and plans that switch
// acceleration only on step boundaries, this reproduces the double integrator
// exactly: x' = x + dt (v + v')/2 = x + v dt + u dt^2/2.
//
// Admission stays with the run loop's rule (6) (docs/design.md §3.2; the grid form of
// the follower's stopping distance, see README): when the run loop admits a
// robot at time t, the backend adds it to SUMO before the step t -> t+dt at
// the state its plan has at t+dt, because SUMO inserts vehicles at the end of
// a step without moving them in it. SUMO's own insertion check is made more
// lenient than (6) (zero gap, zero headway, large deceleration), so it never
// delays a robot that (6) admits; if it ever refused one, the run stops with
// an error rather than continue with a world that differs from the plan.
//
// SUMO runs in-process through libsumo (one simulation per process: libsumo
// is a singleton), or over TraCI (libtracicpp) against a sumo or sumo-gui
// started by the backend or by the user.
#include <csignal>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "network/network.hpp"
#include "network/sumo_network.hpp"
#include "world/backend.hpp"

namespace intman {

enum class SumoConnection {
  kLibsumo,      // in-process (default)
  kTraciLaunch,  // start a sumo or sumo-gui child process and talk TraCI to it
  kTraciAttach,  // connect to a sumo the user started with --remote-port
};

// The vehicle types of the sumo-native baseline: safe under SUMO's own model,
// as a SUMO user would set them for these robots. Krauss brakes at most
// decel = |umin| (emergencyDecel too, so that no robot brakes harder than it
// can), reacts within tau, and keeps minGap. Of tau 0.001/0.1/0.5/1 s and
// minGap 0/0.1/0.3 m on Sim-2 at 0.1 robots/lane/s (seed 3), tau 1 s and
// minGap 0.3 m gave SUMO the fewest collisions on every junction type.
struct SumoNativeVehicles {
  double tau_s = 1.0;      // at least the step (raised to it)
  double min_gap_m = 0.3;  // [m]
};

struct SumoBackendOptions {
  std::string net_file;        // the .net.xml the geometry was loaded from
  double step_s = 0.1;         // SUMO step length; divides the plan step [s]
  uint64_t seed = 0;           // SUMO's --seed
  double robot_width_m = 0.0;  // SUMO vehicle width; 0: the lane's width [m]
  SumoConnection connection = SumoConnection::kLibsumo;
  std::string sumo_binary = "sumo";      // for kTraciLaunch: "sumo" or "sumo-gui"
  std::string traci_host = "localhost";  // for kTraciAttach
  int traci_port = 8813;                 // for kTraciAttach
  // For kTraciAttach: how long to wait for a SUMO to listen at the port [s].
  double traci_wait_s = 60.0;
  // Polled while waiting for SUMO; when set, the start throws Interrupted.
  const volatile std::sig_atomic_t* interrupted = nullptr;
  // Further SUMO options, passed through verbatim (e.g. --fcd-output f.xml).
  std::vector<std::string> extra_args;
  // When set, SUMO's own junction logic and car following drive the robots
  // (the sumo-native baseline), with these vehicle types: Admit asks SUMO to
  // insert the robot at the RoI entry, which SUMO does when its own insertion
  // rules allow (the robot then comes in a later sample's arrivals, at the
  // state SUMO gave it); Step imposes no speed. SUMO's insertion is not made
  // lenient (no --emergency-insert).
  std::optional<SumoNativeVehicles> native;
  // On a network of several junctions: where each lane path goes on as the
  // next junction's, so that a robot is reported on its current leg in that
  // junction's coordinate, as the kinematic world reports it.
  std::vector<LegLink> links;
};

// Starts SUMO. Throws InputError for options SUMO rejects (one line, SUMO's
// message: "SUMO option --no-such-option: ...") and for the options intman
// sets itself (CheckUserSumoOptions), std::logic_error when a libsumo
// simulation is already running in this process. Once it runs, whatever SUMO
// throws at a command or a step is a WorldError "SUMO: t = 12.0 s, robot 7:
// <what SUMO said>".
// The world has its own copy of the network: every managed junction's lanes
// (a robot's route of several legs is a SUMO route of several edges).
std::unique_ptr<Backend> MakeSumoBackend(const Network& net, const SumoBackendOptions& options);
// The network of one intersection (NetworkOf).
std::unique_ptr<Backend> MakeSumoBackend(const SumoIntersection& net,
                                         const SumoBackendOptions& options);

// Throws InputError "SUMO option --step-length: intman sets it itself; use
// intman's --sim-step" when options.extra_args holds an option that
// SumoCommandLine sets (under any of SUMO's names for it), pointing to
// intman's own option where there is one.
void CheckUserSumoOptions(const SumoBackendOptions& options);

// The options IntMan itself gives SUMO (the run's contract with SUMO: step,
// ballistic update, no teleports, collisions registered on junctions too).
std::vector<std::string> SumoCommandLine(const SumoBackendOptions& options);

}  // namespace intman
