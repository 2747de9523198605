#pragma once
// Demand: the stream of robots with tentative arrival times (docs/design.md §3.1, paper
// §V.A.1). Per lane, tentative times form a Poisson process of rate λ_l(t)
// over [0, duration_s); λ_l is piecewise constant in every traffic mode, and
// arrivals are drawn exactly by the time change t = Λ_l^{-1}(E_1 + ... + E_k)
// with unit-rate exponential E_k and Λ_l the cumulative rate.
//
// Reproducible and portable: every random number comes from std::mt19937_64
// seeded through std::seed_seq (both fully specified by the standard) and is
// converted to a double by this file's own code, never by a std::*_distribution
// (whose output differs between standard libraries). Each lane and each purpose
// (arrivals, initial speeds, priorities, rate schedule) has its own sub-stream,
// so adding a lane or changing one lane's rate leaves the other lanes' robots
// unchanged.
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "intman/geometry.hpp"
#include "intman/robot.hpp"
#include "network/network.hpp"
#include "scenario/scenario.hpp"

namespace intman {

struct TentativeRobot {
  RobotParams params;  // id 1..n in order of t_tentative (ties: lane id), lane, bounds, priority
  double t_tentative;  // tentative arrival time at the RoI entry [s], in [0, duration_s)
  double v_initial;    // speed at arrival, uniform on [0, vmax_i] [m/s]
                       // (vmax_i = EffectiveVmax: the lane's speed limit caps it)
  // The junctions it crosses, in order, and its lane path through each
  // (network/network.hpp): the first leg's lane is params.lane. One leg on a
  // network of one junction.
  std::vector<RouteLeg> route;
};

// The stream of a scenario on a geometry. `seed` replaces config.seed (so that
// sweeps can run many streams of one scenario). Validates the config and
// throws InputError if lane_rates or lane_vmax_mps name a lane the geometry
// does not have (only the maps the scenario's modes use are checked). Each
// robot's route is one leg {junction_id, its lane}: the geometry is the
// intersection of junction `junction_id`.
std::vector<TentativeRobot> GenerateStream(const ScenarioConfig& config, const Geometry& geometry,
                                           uint64_t seed, const std::string& junction_id = {});

// The speed bound of a robot on `lane`: the scenario's (VmaxForLane) capped
// by the network's lowest speed limit along the lane's path [m/s].
double EffectiveVmax(const ScenarioConfig& config, const LaneGeometry& lane);

// Throws InputError "SOURCE: traffic.lane_rates.9: lane 9 is not in the
// network (its lanes: ...)" if lane_rates or lane_vmax_mps name a lane that
// `geometry` lacks; a map is checked when the scenario's modes use it or the
// scenario gave it (it is not the default table).
void CheckScenarioLanes(const ScenarioConfig& config, const Geometry& geometry);

// The expected number of robots of the stream of `seed`: Σ_l of λ_l's
// integral over the arrival window (LaneRateSchedule). GenerateStream refuses
// a stream that expects more than limits::kMaxExpectedRobots (InputError),
// before drawing: CheckStreamSize.
double ExpectedRobots(const ScenarioConfig& config, const Geometry& geometry, uint64_t seed);
void CheckStreamSize(const ScenarioConfig& config, const Geometry& geometry, uint64_t seed);

// One piece of a lane's piecewise-constant rate: λ(t) = rate on [t0, t1).
struct RateSegment {
  double t0 = 0.0;    // [s]
  double t1 = 0.0;    // [s]
  double rate = 0.0;  // [robots/lane/s]
};
// The rate λ_l(t) that GenerateStream uses on `lane` over [0, duration_s)
// (for random time-varying traffic, the rates drawn with `seed`).
std::vector<RateSegment> LaneRateSchedule(const TrafficConfig& traffic, int lane, double duration_s,
                                          uint64_t seed);

// The expected arrival rate on `lane` averaged over [t0, t1) [robots/lane/s]
// (for random time-varying traffic, the mean of rate_choices); the
// instantaneous expected rate at t0 when t1 <= t0.
double MeanRate(const TrafficConfig& traffic, int lane, double t0, double t1);

// --- the random numbers (exposed for tests and for other generators) --------

enum class StreamPurpose : uint32_t {
  kArrivals = 1,      // unit exponential gaps
  kInitialSpeed = 2,  // uniform initial speeds
  kPriority = 3,      // priority draws
  kRateSchedule = 4,  // random time-varying rate draws
  kJunctionSeed = 5,  // a network's junction's stream seed (its index in the "lane" slot)
};
// The sub-stream of `lane` for `purpose`: mt19937_64 seeded with
// std::seed_seq{seed low 32 bits, seed high 32 bits, lane, purpose}.
std::mt19937_64 SubStream(uint64_t seed, int lane, StreamPurpose purpose);
// Uniform on [0, 1): (bits >> 11) * 2^-53.
double UniformUnit(std::mt19937_64& engine);

}  // namespace intman
