#pragma once
// The run loop on a network of junctions (docs/design.md §18.4): the steps of
// RunLoop, with one controller per managed junction under a
// NetworkCoordinator. Robots are admitted at the network's entries by (6)
// behind the last robot of their lane, handed from junction to junction where
// their plans reach a link's split (N3), and each follows its current
// junction's plan; every junction's monitor judges its robots and, on each
// link into it, the robots of the junction behind on that link, so that (6)
// is judged along every physical lane across the hand-over.
#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "demand/stream_generator.hpp"
#include "intman/network_coordinator.hpp"
#include "network/network.hpp"
#include "run/network_links.hpp"
#include "run/network_watch.hpp"
#include "run/run_frame.hpp"
#include "run/run_loop.hpp"
#include "run/run_spec.hpp"
#include "world/backend.hpp"

namespace intman {

class NetworkRunLoop final : private LoopSteps {
 public:
  // `chained`: the network as ChainedRegions gives it; `links`: its
  // ChainedLinks. The stream's routes name its junctions. Throws
  // std::invalid_argument for what a network run does not do: faults, robots
  // that enter on their own or ask to (the lab), a coordination lead.
  NetworkRunLoop(const Network& chained, const std::vector<ChainedLink>& links, Backend& backend,
                 const TrajectorySolver& solver, CoordinationStrategy& strategy,
                 const std::vector<TentativeRobot>& stream, const RunSpec& spec,
                 const std::vector<RunObserver*>& observers);
  RunResult Run();  // once

 private:
  bool Step(double t, WorldSample& sample) override;
  const PlanTable& plans() const override { return plans_; }

  void Sample(double t, WorldSample& sample);
  void Coordinate(double t);
  void AdmitFromQueues(double t);
  void Command(double t);
  int LegOfReport(const RobotReport& report) const;
  void Monitor(double t);
  nlohmann::json Liveness() const;
  bool Complete(double t) const;
  RunResult Finish(long long steps);
  int IndexOf(const std::string& junction) const;

  const Network& network_;
  const std::vector<ChainedLink>& links_;
  RunFrame frame_;
  const bool world_state_;
  const double period_s_;
  std::unique_ptr<TrajectorySolver> fallback_solver_;
  std::vector<std::unique_ptr<JunctionControl>> controls_;  // by junction index
  std::map<std::string, int> index_of_;                     // junction id -> index
  NetworkCoordinator coordinator_;
  std::vector<RobotReport> in_network_;
  PlanTable plans_;
  std::map<int, Trajectory> shifted_;  // plans given in the world's leg where it differs
  std::vector<StepRobot> step_robots_;
  NetworkMonitor monitor_;
  NetworkLiveness liveness_;  // summary.json "liveness"
};

// Runs the stream on a network of several junctions (RunStream's network case).
RunResult RunNetworkStream(const Network& chained, const std::vector<ChainedLink>& links,
                           Backend& backend, const TrajectorySolver& solver,
                           CoordinationStrategy& strategy,
                           const std::vector<TentativeRobot>& stream, const RunSpec& spec,
                           const std::vector<RunObserver*>& observers);

}  // namespace intman
