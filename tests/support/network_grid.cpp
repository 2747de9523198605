#include "network_grid.hpp"

#include <algorithm>
#include <cmath>
#include <random>

#include "intman/policy_registry.hpp"

namespace intman::testing {

Geometry GridJunction(const GridShape& grid, int c, int r, double link_m) {
  const double chained_approach = link_m - kLength, chained_exit = kLength;
  auto lane = [&](int id, bool approach_chained, bool exit_chained) {
    LaneGeometry g;
    g.id = id;
    g.approach_length_m = approach_chained ? chained_approach : kBoundary;
    g.intersection_length_m = kW;
    g.exit_length_m = exit_chained ? chained_exit : kBoundary;
    g.width_m = 0.7;
    for (int other : {kEast, kNorth, kWest, kSouth})
      if (Crosses(id, other)) g.conflicts.push_back(other);
    return g;
  };
  const bool west = c == 0, east = c == grid.cols - 1, south = r == 0, north = r == grid.rows - 1;
  return Geometry({lane(kEast, !west, !east), lane(kNorth, !south, !north),
                   lane(kWest, !east, !west), lane(kSouth, !north, !south)});
}

std::vector<NetworkLink> GridLinks(const GridShape& grid, double link_m) {
  std::vector<NetworkLink> links;
  const double offset = kW + link_m, split = kW + kLength;
  for (int r = 0; r < grid.rows; ++r)
    for (int c = 0; c + 1 < grid.cols; ++c) {
      links.push_back({grid.index(c, r), kEast, grid.index(c + 1, r), kEast, offset, split});
      links.push_back({grid.index(c + 1, r), kWest, grid.index(c, r), kWest, offset, split});
    }
  for (int c = 0; c < grid.cols; ++c)
    for (int r = 0; r + 1 < grid.rows; ++r) {
      links.push_back({grid.index(c, r), kNorth, grid.index(c, r + 1), kNorth, offset, split});
      links.push_back({grid.index(c, r + 1), kSouth, grid.index(c, r), kSouth, offset, split});
    }
  return links;
}

std::vector<Arrival> Arrivals(const GridShape& grid, const Demand& d, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::vector<Arrival> out;
  int id = 0;
  auto stream = [&](double rate, const std::vector<JunctionPath>& route) {
    if (rate <= 0) return;
    std::exponential_distribution<double> gap(rate);
    std::uniform_real_distribution<double> vmax(1.0, 1.5), length(0.6, kLength);
    for (double t = gap(rng); t < d.until_s; t += gap(rng)) {
      Arrival a;
      a.params.id = ++id;
      a.params.length_m = length(rng);
      a.params.vmax_mps = vmax(rng);
      a.route = route;
      a.t = t;
      out.push_back(a);
    }
  };
  for (int r = 0; r < grid.rows; ++r) {
    std::vector<JunctionPath> east, west;
    for (int c = 0; c < grid.cols; ++c) east.push_back({grid.index(c, r), kEast});
    for (int c = grid.cols - 1; c >= 0; --c) west.push_back({grid.index(c, r), kWest});
    stream(d.east_per_s, east);
    stream(d.west_per_s, west);
  }
  for (int c = 0; c < grid.cols; ++c) {
    std::vector<JunctionPath> north, south;
    for (int r = 0; r < grid.rows; ++r) north.push_back({grid.index(c, r), kNorth});
    for (int r = grid.rows - 1; r >= 0; --r) south.push_back({grid.index(c, r), kSouth});
    stream(c < static_cast<int>(d.north_per_s_at.size()) ? d.north_per_s_at[c] : d.north_per_s,
           north);
    stream(d.south_per_s, south);
  }
  std::stable_sort(out.begin(), out.end(),
                   [](const Arrival& a, const Arrival& b) { return a.t < b.t; });
  return out;
}

Grid::Grid(GridShape shape, const std::string& policy, double link_m, bool staggered)
    : link_m_(link_m) {
  config_.plan_step_s = 1.0;
  config_.coordination_period_s = 6.0;
  config_.horizon_s = 30.0;
  config_.rear_end_check_interval_s = 0.1;
  solver_ = MakeSolver("ipm");
  ipopt_ = MakeSolver("ipopt");
  std::vector<IntersectionController*> controllers;
  for (int j = 0; j < shape.junctions(); ++j) {
    geometries_.push_back(
        std::make_unique<Geometry>(GridJunction(shape, j % shape.cols, j / shape.cols, link_m)));
    strategies_.push_back(MakeStrategy(policy, 7));
    ControllerConfig config = config_;
    if (staggered) config.coordination_offset_s = (5 * j) % 6 * config.plan_step_s;
    controllers_.push_back(std::make_unique<IntersectionController>(*geometries_.back(), config,
                                                                    *solver_, *strategies_.back()));
    controllers_.back()->SetFallbackSolver(ipopt_.get());
    controllers.push_back(controllers_.back().get());
  }
  network_ = std::make_unique<NetworkCoordinator>(controllers, GridLinks(shape, link_m));
}

RunResult Grid::Run(std::vector<Arrival> arrivals, double end_s, bool keep_samples) {
  RunResult out;
  std::map<std::pair<int, int>, std::deque<Arrival>> queues;  // (junction, lane) -> waiting
  size_t next = 0;
  const int steps = static_cast<int>(std::lround(end_s / kDt));
  for (int n = 0; n <= steps; ++n) {
    const double t = n * kDt;
    network_->HandOver(t);
    network_->Coordinate(t);
    for (; next < arrivals.size() && arrivals[next].t <= t; ++next) {
      const JunctionPath& first = arrivals[next].route.front();
      queues[{first.junction, first.lane}].push_back(arrivals[next]);
    }
    for (auto& [entry, queue] : queues)
      if (!queue.empty() && AdmitFront(entry.first, entry.second, queue.front(), t, out))
        queue.pop_front();
    Record(t, keep_samples, out);
  }
  for (const auto& [entry, queue] : queues) out.still_in += static_cast<int>(queue.size());
  out.still_in += static_cast<int>(in_network_.size());
  for (int j = 0; j < network_->num_junctions(); ++j)
    out.max_deferrals =
        std::max(out.max_deferrals, network_->junction(j).counters().max_deferral_streak);
  return out;
}

bool Grid::AdmitFront(int j, int lane, const Arrival& a, double t, RunResult& out) {
  const IntersectionController& c = network_->junction(j);
  const double d = c.geometry().lane(lane).approach_length_m;
  RobotParams params = a.params;
  params.lane = lane;
  const RobotState entry{-d, params.vmax_mps};
  if (const auto leader = network_->LastOnLane(j, lane)) {
    const RobotState l = network_->StateOnLeg(*leader, 0, t);
    const RobotParams& lp = network_->record(*leader).params;
    if (c.AdmissionSlack(params, t, entry, l, lp) < 0) return false;
  }
  network_->Admit(params, a.route, a.t, t, entry);
  out.routes[params.id] = a.route;
  in_network_.push_back(params.id);
  out.entered[params.id] = t;
  out.longest_wait_s = std::max(out.longest_wait_s, t - a.t);
  double origin = 0.0;
  for (size_t i = 0; i < a.route.size(); ++i) {
    out.leg_origin[{params.id, static_cast<int>(i)}] = origin;
    origin += kW + link_m_;
  }
  return true;
}

void Grid::Record(double t, bool keep_samples, RunResult& out) {
  std::erase_if(in_network_, [&](int id) {
    const std::vector<JunctionPath>& route = out.routes.at(id);
    const int leg = network_->current_leg(id);
    const RobotRecord& r = network_->record(id);
    const RobotState s = r.plan.At(t);
    if (keep_samples) out.samples[id].push_back({t, leg, s.x, s.v, r.plan.AccelAt(t)});
    const LaneGeometry& g = geometry(route[leg].junction).lane(route[leg].lane);
    if (leg + 1 < static_cast<int>(route.size()) || s.x < g.intersection_length_m + g.exit_length_m)
      return false;
    out.left[id] = t;
    return true;
  });
  out.max_in_network = std::max(out.max_in_network, static_cast<int>(in_network_.size()));
}

}  // namespace intman::testing
