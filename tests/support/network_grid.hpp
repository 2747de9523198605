#pragma once
// A grid of junctions for the tests and benchmarks of NetworkCoordinator
// (docs/design.md §18.3): four-way junctions whose lanes go straight on,
// linked along rows and columns, Poisson demand straight across it, and a
// run in which every robot executes its plan (the kinematic world's
// tracking), sampled every 0.1 s.
#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "intman/coordination_strategy.hpp"
#include "intman/geometry.hpp"
#include "intman/intersection_controller.hpp"
#include "intman/network_coordinator.hpp"
#include "intman/trajectory_solver.hpp"

namespace intman::testing {

inline constexpr int kEast = 1, kNorth = 2, kWest = 3, kSouth = 4;
inline constexpr double kW = 2.8;          // zone length of every lane path [m]
inline constexpr double kLength = 0.75;    // the longest robot's length [m] (from 0.6)
inline constexpr double kLink = 14.0;      // zone end of one junction to zone start of the next [m]
inline constexpr double kShortLink = 3.0;  // shorter than a robot covers in T_c [m]
inline constexpr double kBoundary = 7.0;   // approach and exit at the network's boundary [m]
inline constexpr double kDt = 0.1;         // sample step: the rear-end check interval [s]
inline constexpr int kPerPeriod = 60;      // samples per T_c = 6 s

inline bool Crosses(int a, int b) {
  return (a == kEast || a == kWest) != (b == kEast || b == kWest);
}

// A grid of `cols` x `rows` four-way junctions, numbered row by row from the
// south-west; every lane goes straight on, east- and westbound along a row,
// north- and southbound along a column (their exits and approaches between two
// junctions are the links' halves), and each crosses the two of the other axis.
struct GridShape {
  int cols = 3, rows = 1;
  int junctions() const { return cols * rows; }
  int index(int c, int r) const { return r * cols + c; }
};

Geometry GridJunction(const GridShape& grid, int c, int r, double link_m);

std::vector<NetworkLink> GridLinks(const GridShape& grid, double link_m);

struct Demand {
  double east_per_s = 0.1, west_per_s = 0.1, north_per_s = 0.05, south_per_s = 0.05;
  std::vector<double> north_per_s_at;  // per column, overrides north_per_s where given
  double until_s = 120.0;
};

struct Arrival {
  RobotParams params;
  std::vector<JunctionPath> route;
  double t = 0.0;
};

// Poisson arrivals per entry lane from `seed`: straight across the grid,
// speed bounds from 1 to 1.5 m/s and lengths from 0.6 m to kLength.
std::vector<Arrival> Arrivals(const GridShape& grid, const Demand& d, uint64_t seed);

// A robot's samples: where it is on its route, as (leg, x in that leg's
// junction's coordinate, v, u).
struct Sample {
  double t;
  int leg;
  double x, v, u;
};

struct RunResult {
  std::map<int, std::vector<Sample>> samples;
  std::map<int, std::vector<JunctionPath>> routes;
  std::map<std::pair<int, int>, double> leg_origin;
  std::map<int, double> entered, left;  // network entry and exit times
  int still_in = 0;
  double longest_wait_s = 0.0;  // from tentative arrival to admission
  int max_deferrals = 0;
  int max_in_network = 0;  // the most robots in the network at one sample
};

class Grid {
 public:
  // One controller per junction with `policy`, ipm behind Ipopt, T_c = 6 s,
  // T_h = 30 s, h = 1 s; staggered: junction j coordinates at its own
  // offset (5j mod 6) s + kT_c, where in phase every junction's is 0.
  Grid(GridShape shape, const std::string& policy, double link_m = kLink, bool staggered = false);
  // Admits the arrivals at their entry lanes by (6), in order per lane, hands
  // over, coordinates each junction at its instants and samples every robot (when keep_samples)
  // until end_s.
  RunResult Run(std::vector<Arrival> arrivals, double end_s, bool keep_samples = true);
  NetworkCoordinator& network() { return *network_; }
  const Geometry& geometry(int j) const { return *geometries_[j]; }

 private:
  bool AdmitFront(int j, int lane, const Arrival& a, double t, RunResult& out);
  void Record(double t, bool keep_samples, RunResult& out);

  double link_m_;
  ControllerConfig config_;
  std::unique_ptr<TrajectorySolver> solver_, ipopt_;
  std::vector<std::unique_ptr<Geometry>> geometries_;
  std::vector<std::unique_ptr<CoordinationStrategy>> strategies_;
  std::vector<std::unique_ptr<IntersectionController>> controllers_;
  std::unique_ptr<NetworkCoordinator> network_;
  std::vector<int> in_network_;  // admitted, not out yet
};

}  // namespace intman::testing
