// NetworkCoordinator (docs/design.md §18.2, §18.3) on grids of junctions (a row
// of three, and 3 x 3): robots that cross a whole row or column in each of the
// four directions, followed exactly (each robot executes its plan; the grid
// is tests/support/network_grid.hpp). Every run is checked here, without the controller's
// constraint code: no two robots of conflicting lane paths inside a junction's padded zone at once,
// no overlap and the braking form of (6) between consecutive robots of every physical lane (across
// the links too), the bounds (3), nobody standing inside a zone, and everybody out of the network
// in time (no gridlock).
#include "intman/network_coordinator.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <iostream>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "intman/policy_registry.hpp"
#include "intman/sequential_optimizer.hpp"
#include "intman/trajectory_solver.hpp"
#include "network_grid.hpp"

namespace intman {
namespace {

using namespace intman::testing;  // the grid harness (network_grid.hpp)

// The physical lane a robot is on at a sample, and its front's position along
// it: every route runs along one row or column in one direction, its own
// corridor of lanes chained by the links.
struct Place {
  std::string lane;
  double x;
};
Place PlaceOf(const RunResult& run, int id, const Sample& s) {
  const std::vector<JunctionPath>& route = run.routes.at(id);
  return {std::to_string(route[s.leg].lane) + "@" + std::to_string(route.front().junction),
          s.x + run.leg_origin.at({id, s.leg})};
}

struct Violations {
  int zone = 0, overlap = 0, braking = 0, bounds = 0, standing_in_zone = 0, jump = 0;
  std::string first;
  int total() const { return zone + overlap + braking + bounds + standing_in_zone + jump; }
};

Violations Check(const RunResult& run, const std::vector<Arrival>& arrivals) {
  Violations v;
  std::map<int, RobotParams> params;
  for (const Arrival& a : arrivals) params[a.params.id] = a.params;
  auto note = [&](int& count, const std::string& what) {
    if (count++ == 0 && v.first.empty()) v.first = what;
  };
  // Each robot moves by the double integrator from sample to sample, along
  // its route (across hand-overs too): no plan replaced from another state,
  // no hand-over that moves it.
  for (const auto& [id, samples] : run.samples)
    for (size_t i = 0; i + 1 < samples.size(); ++i) {
      const Sample& a = samples[i];
      const Sample& b = samples[i + 1];
      const double dt = b.t - a.t;
      const double xa = PlaceOf(run, id, a).x, xb = PlaceOf(run, id, b).x;
      if (std::abs(xb - (xa + a.v * dt + 0.5 * a.u * dt * dt)) > 1e-9 ||
          std::abs(b.v - (a.v + a.u * dt)) > 1e-9)
        note(v.jump, "robot " + std::to_string(id) + " jumps at t = " + std::to_string(b.t));
    }
  // By sample index (all robots are sampled on one clock).
  std::map<long, std::vector<std::pair<int, const Sample*>>> at;
  for (const auto& [id, samples] : run.samples)
    for (const Sample& s : samples) at[std::lround(s.t / kDt)].push_back({id, &s});
  for (const auto& [n, here] : at) {
    std::map<std::string, std::vector<std::pair<double, int>>> lanes;
    std::map<int, std::vector<std::pair<int, int>>> in_zone;  // junction -> (lane, robot)
    for (const auto& [id, s] : here) {
      const RobotParams& p = params.at(id);
      if (s->v < -1e-9 || s->v > p.vmax_mps + 1e-9 || s->u < p.umin_mps2 - 1e-9 ||
          s->u > p.umax_mps2 + 1e-9)
        note(v.bounds, "bounds: robot " + std::to_string(id) + " at t = " + std::to_string(s->t));
      const Place place = PlaceOf(run, id, *s);
      lanes[place.lane].push_back({place.x, id});
      const JunctionPath& leg = run.routes.at(id)[s->leg];
      if (s->x > 1e-9 && s->x < kW + p.length_m - 1e-9) {
        in_zone[leg.junction].push_back({leg.lane, id});
        // (a robot may wait on the zone's edges, within the solver's
        // precision: its plan creeps the micrometres at the edge)
        if (s->v < 1e-6 && s->x > 1e-4 && s->x < kW + p.length_m - 1e-4)
          note(v.standing_in_zone, "robot " + std::to_string(id) + " stands in junction " +
                                       std::to_string(leg.junction) +
                                       " at t = " + std::to_string(s->t));
      }
    }
    for (auto& [j, robots] : in_zone)
      for (size_t a = 0; a < robots.size(); ++a)
        for (size_t b = a + 1; b < robots.size(); ++b) {
          const int la = robots[a].first, lb = robots[b].first;
          if (Crosses(la, lb))
            note(v.zone, "robots " + std::to_string(robots[a].second) + " and " +
                             std::to_string(robots[b].second) + " in junction " +
                             std::to_string(j) + " at t = " + std::to_string(n * kDt));
        }
    for (auto& [lane, robots] : lanes) {
      std::sort(robots.begin(), robots.end());
      for (size_t i = 0; i + 1 < robots.size(); ++i) {
        const auto [xf, f] = robots[i];
        const auto [xl, l] = robots[i + 1];
        const RobotParams& pl = params.at(l);
        const RobotParams& pf = params.at(f);
        const double gap = xl - xf - pl.length_m;
        const Sample* sf = nullptr;
        const Sample* sl = nullptr;
        for (const auto& [id, s] : here) {
          if (id == f) sf = s;
          if (id == l) sl = s;
        }
        if (gap < -1e-6)
          note(v.overlap, lane + ": robots " + std::to_string(f) + " and " + std::to_string(l) +
                              " overlap at t = " + std::to_string(n * kDt));
        const double braking =
            gap + sl->v * sl->v / (-2 * pl.umin_mps2) - sf->v * sf->v / (-2 * pf.umin_mps2);
        if (braking < -1e-6)
          note(v.braking, lane + ": robot " + std::to_string(f) + " cannot stop behind " +
                              std::to_string(l) + " at t = " + std::to_string(n * kDt) + " by " +
                              std::to_string(-braking) + " m");
      }
    }
  }
  return v;
}

TEST(NetworkCoordinator, RefusesLinksThatDoNotFit) {
  ControllerConfig config;
  config.coordination_period_s = 6.0;
  config.horizon_s = 30.0;
  auto solver = MakeSolver("ipm");
  auto strategy = MakeStrategy("ttr");
  const GridShape two{2, 1};
  const Geometry a = GridJunction(two, 0, 0, kLink), b = GridJunction(two, 1, 0, kLink);
  IntersectionController ca(a, config, *solver, *strategy), cb(b, config, *solver, *strategy);
  const NetworkLink good{0, kEast, 1, kEast, kW + kLink, kW + kLength};
  EXPECT_NO_THROW(NetworkCoordinator({&ca, &cb}, {good}));
  NetworkLink bad = good;
  bad.to_junction = 2;
  EXPECT_THROW(NetworkCoordinator({&ca, &cb}, {bad}), std::invalid_argument);
  bad = good;
  bad.split_m = kW;  // inside the zone
  EXPECT_THROW(NetworkCoordinator({&ca, &cb}, {bad}), std::invalid_argument);
  EXPECT_THROW(NetworkCoordinator({&ca, &cb}, {good, good}), std::invalid_argument);
  ControllerConfig slower = config;
  slower.coordination_period_s = 12.0;
  IntersectionController cc(b, slower, *solver, *strategy);
  EXPECT_THROW(NetworkCoordinator({&ca, &cc}, {good}), std::invalid_argument);

  NetworkCoordinator network({&ca, &cb}, {good});
  EXPECT_EQ(network.coordination_order(), (std::vector<int>{1, 0}));  // downstream first
  RobotParams p;
  p.id = 1;
  // Not linked, and ending on a lane that goes on.
  EXPECT_THROW(network.Admit(p, {{0, kEast}, {1, kWest}}, 0, 0, {-7, 1}), std::invalid_argument);
  EXPECT_THROW(network.Admit(p, {{0, kEast}}, 0, 0, {-7, 1}), std::invalid_argument);
  // Starting where a link leads on: robots would meet there unplanned.
  EXPECT_THROW(network.Admit(p, {{1, kEast}}, 0, 0, {-7, 1}), std::invalid_argument);
  EXPECT_NO_THROW(network.Admit(p, {{0, kEast}, {1, kEast}}, 0, 0, {-7, 1}));

  // A link back to its own junction, two links into one lane path, and a
  // route that crosses a junction twice.
  EXPECT_THROW(NetworkCoordinator({&ca, &cb}, {{0, kEast, 0, kWest, kW + kLink, kW + kLength}}),
               std::invalid_argument);
  const NetworkLink west{1, kWest, 0, kWest, kW + kLink, kW + kLength};
  NetworkLink merge = west;
  merge.from_lane = kNorth;
  EXPECT_THROW(NetworkCoordinator({&ca, &cb}, {good, west, merge}), std::invalid_argument);
  NetworkCoordinator both_ways({&ca, &cb}, {good, west});
  RobotParams q;
  q.id = 2;
  EXPECT_THROW(both_ways.Admit(q, {{1, kWest}, {0, kWest}, {0, kEast}, {1, kEast}}, 0, 0, {-7, 1}),
               std::invalid_argument);
  ControllerConfig finer = config;
  finer.plan_step_s = 0.5;
  IntersectionController cf(b, finer, *solver, *strategy);
  EXPECT_THROW(NetworkCoordinator({&ca, &cf}, {good}), std::invalid_argument);
}

// Staggered instants (docs/design.md §18.2): each junction coordinates at its
// own offset + kT_c, in time order; a robot's provisional plan ends at its
// junction's next instant, and an onward link names the next junction's offset.
TEST(NetworkCoordinator, EachJunctionCoordinatesAtItsOwnOffset) {
  Grid grid(GridShape{3, 1}, "ttr", kLink, /*staggered=*/true);  // offsets 0, 5, 4 s
  NetworkCoordinator& network = grid.network();
  EXPECT_DOUBLE_EQ(network.NextCoordinationInstant(), 4.0);
  RobotParams p;
  p.id = 1;
  p.length_m = 0.7;
  network.Admit(p, {{2, kWest}, {1, kWest}, {0, kWest}}, 0.5, 0.5, {-7, 1});
  EXPECT_DOUBLE_EQ(network.PlanOf(1).end_time(), 4.0);  // junction 2's phase 0
  ASSERT_TRUE(network.record(1).onward);
  EXPECT_DOUBLE_EQ(network.record(1).onward->next_offset_s, 5.0);  // junction 1's
  std::vector<std::pair<double, std::string>> seen;
  for (const CoordinationStats& s : network.Coordinate(12.5)) seen.emplace_back(s.t, s.junction);
  EXPECT_EQ(seen.size(), 6u);
  const std::vector<double> instants{4.0, 5.0, 6.0, 10.0, 11.0, 12.0};
  for (size_t i = 0; i < seen.size() && i < instants.size(); ++i)
    EXPECT_DOUBLE_EQ(seen[i].first, instants[i]);
  EXPECT_DOUBLE_EQ(network.NextCoordinationInstant(), 16.0);
  EXPECT_TRUE(network.Coordinate(15.9).empty());
  // Coordinated by junction 2 at 4 s, handed over, and by junction 1 at 11 s.
  EXPECT_EQ(network.current_leg(1), 1);
  EXPECT_EQ(network.record(1).phase, Phase::kCoordinated);
  EXPECT_DOUBLE_EQ(*network.record(1).t_coord, 11.0);

  ControllerConfig config;
  config.coordination_offset_s = 6.0;  // not below T_c
  EXPECT_THROW(config.Validate(), std::invalid_argument);
  config.coordination_offset_s = 0.5;  // not on the plan grid
  EXPECT_THROW(config.Validate(), std::invalid_argument);
  config.coordination_offset_s = 2.0;
  EXPECT_NO_THROW(config.Validate());
}

TEST(NetworkCoordinator, LeaderMotionFollowsThePlanUntilTheNextJunctionMayReplanIt) {
  RobotRecord leader;
  leader.params.umin_mps2 = -2.0;
  // At 1 m/s from x = 0: reaches the split at 3.55 m at t = 3.55 s.
  const Trajectory plan = Trajectory::FromControls({0.0, 10.0}, {0.0, 1.0}, {0.0});
  Trajectory floored;
  EXPECT_EQ(&LeaderMotion(leader, plan, 0.0, floored), &plan);  // stays: its plan
  leader.onward = OnwardLink{kW + kLink, kW + kLength, 6.0, 0.0};
  EXPECT_DOUBLE_EQ(OnwardReplanInstant(plan, *leader.onward, 0.0), 6.0);
  EXPECT_DOUBLE_EQ(OnwardReplanInstant(plan, *leader.onward, 7.0), 7.0);  // not before t0
  const Trajectory& motion = LeaderMotion(leader, plan, 0.0, floored);
  EXPECT_DOUBLE_EQ(motion.At(6.0).x, 6.0);
  EXPECT_DOUBLE_EQ(motion.At(20.0).x, 6.25);  // then it brakes at u_min: 1 / 4 m
  EXPECT_DOUBLE_EQ(motion.At(20.0).v, 0.0);
  // A hand-over within 1e-9 s after an instant counts as before it; later, not.
  auto reaching_at = [](double t) {
    return Trajectory::FromControls({0.0, 10.0}, {kW + kLength - t, 1.0}, {0.0});
  };
  EXPECT_DOUBLE_EQ(OnwardReplanInstant(reaching_at(6.0 + 0.5e-9), *leader.onward, 0.0), 6.0);
  EXPECT_DOUBLE_EQ(OnwardReplanInstant(reaching_at(6.0 + 2e-9), *leader.onward, 0.0), 12.0);
  leader.handed_over_s = 3.0;
  leader.assumed_motion = Trajectory::ConstantSpeed(3.0, {9.0, 0.0});
  EXPECT_EQ(&LeaderMotion(leader, plan, 3.0, floored), &leader.assumed_motion);
}

struct NetworkCase {
  std::string policy;
  uint64_t seed;
  double link_m = kLink;
  GridShape shape;
  bool staggered = false;  // each junction at its own coordination offset
};

class NetworkGrid : public ::testing::TestWithParam<NetworkCase> {};

TEST_P(NetworkGrid, RunsSafelyAndEveryoneLeaves) {
  const NetworkCase c = GetParam();
  Grid grid(c.shape, c.policy, c.link_m, c.staggered);
  Demand demand;
  if (c.shape.rows == 1) {
    demand.east_per_s = demand.west_per_s = 0.12;
    demand.north_per_s = demand.south_per_s = 0.06;
  } else {
    demand.east_per_s = demand.west_per_s = demand.north_per_s = demand.south_per_s = 0.08;
  }
  demand.until_s = 180.0;
  const std::vector<Arrival> arrivals = Arrivals(c.shape, demand, c.seed);
  const RunResult run = grid.Run(arrivals, demand.until_s + 240.0);
  const Violations v = Check(run, arrivals);
  EXPECT_EQ(v.total(), 0) << v.first;
  EXPECT_EQ(run.still_in, 0) << "robots still in the network at the end";
  EXPECT_EQ(run.entered.size(), arrivals.size());
  // Robots crossed three junctions, handed over twice each.
  int through = 0;
  for (const auto& [id, route] : run.routes)
    if (route.size() == 3 && run.left.count(id)) ++through;
  EXPECT_GT(through, 20);
  if (std::getenv("INTMAN_NETWORK_DIAG")) {
    for (int j = 0; j < c.shape.junctions(); ++j) {
      const SolverCounters& k = grid.network().junction(j).counters();
      std::cout << "junction " << j << ": max streak " << k.max_deferral_streak << " robot "
                << k.max_deferral_streak_robot;
      for (const auto& [cause, n] : k.max_deferral_streak_causes)
        std::cout << " " << cause << "=" << n;
      std::cout << "\n";
    }
    for (const auto& [id, route] : run.routes)
      if (!run.left.count(id)) {
        const Sample& s = run.samples.at(id).back();
        const auto& all = run.samples.at(id);
        for (size_t i = 0; i < all.size(); i += 20)
          std::cout << "  t " << all[i].t << " leg " << all[i].leg << " x " << all[i].x << " v "
                    << all[i].v << "\n";
        const RobotRecord& r = grid.network().record(id);
        std::cout << "  phase " << to_string(r.phase) << " plan " << r.plan.start_time() << ".."
                  << r.plan.end_time() << " arrival " << r.t_arrival << "\n";
        std::cout << "stuck robot " << id << " leg " << s.leg << " junction "
                  << route[s.leg].junction << " lane " << route[s.leg].lane << " x " << s.x << " v "
                  << s.v << "\n";
      }
  }
  std::cout << c.policy << " seed " << c.seed << ": " << arrivals.size() << " robots, " << through
            << " through three junctions, longest wait " << run.longest_wait_s
            << " s, most deferrals in a row " << run.max_deferrals << "\n";
}

// Every policy that orders robots one at a time, on links of the paper's
// length and on links shorter than a robot covers in T_c (where N1 binds), on
// a row (its junctions coordinate downstream first for one direction of
// travel, not the other) and on a 3 x 3 grid. (The combined optimization
// runs too, but its joint solves take minutes here.)
std::vector<NetworkCase> NetworkCases() {
  std::vector<NetworkCase> cases;
  for (const GridShape shape : {GridShape{3, 1}, GridShape{3, 3}})
    for (uint64_t seed = 1; seed <= (shape.rows == 1 ? 6u : 2u); ++seed)
      for (const char* policy : {"fcfs", "cfifo", "ttr", "pdt", "cdt", "ocp", "bestseq", "random"})
        for (double link : {kLink, kShortLink}) cases.push_back({policy, seed, link, shape});
  // Each junction at its own offset (docs/design.md §18.2): a row for 3 seeds
  // and the grid for 1.
  for (const GridShape shape : {GridShape{3, 1}, GridShape{3, 3}})
    for (uint64_t seed = 1; seed <= (shape.rows == 1 ? 3u : 1u); ++seed)
      for (const char* policy : {"fcfs", "cfifo", "ttr", "pdt", "cdt", "ocp", "bestseq", "random"})
        for (double link : {kLink, kShortLink}) cases.push_back({policy, seed, link, shape, true});
  return cases;
}

INSTANTIATE_TEST_SUITE_P(Policies, NetworkGrid, ::testing::ValuesIn(NetworkCases()),
                         [](const auto& info) {
                           const NetworkCase& c = info.param;
                           return std::string(c.shape.rows == 1 ? "row_" : "grid_") + c.policy +
                                  "_seed" + std::to_string(c.seed) +
                                  (c.link_m == kShortLink ? "_short_link" : "") +
                                  (c.staggered ? "_staggered" : "");
                         });

// Spill-back: the last junction's cross traffic saturates it, so eastbound
// robots queue before it and back along the link into the junction behind;
// they wait before that junction's stop line, never in its zone, its other
// lanes go on, and the queue drains when the demand stops.
TEST(NetworkCoordinator, ASaturatedJunctionHoldsTheRobotsBehindSafely) {
  const GridShape row{3, 1};
  Grid grid(row, "ttr");
  Demand demand;
  demand.east_per_s = 0.25;
  demand.west_per_s = 0.0;
  demand.north_per_s = 0.05;
  demand.south_per_s = 0.0;
  demand.north_per_s_at = {0.05, 0.15, 0.6};
  demand.until_s = 150.0;
  const std::vector<Arrival> arrivals = Arrivals(row, demand, 11);
  const RunResult run = grid.Run(arrivals, demand.until_s + 400.0);
  const Violations v = Check(run, arrivals);
  EXPECT_EQ(v.total(), 0) << v.first;
  EXPECT_EQ(run.still_in, 0);
  // The queue reached back over the link to the junction behind: some
  // eastbound robot stood on junction 1's approach (leg 1, x < 0) while
  // another stood on the link before junction 2.
  std::map<long, std::pair<bool, bool>> standing;  // sample -> (before 1, before 2)
  for (const auto& [id, samples] : run.samples) {
    if (run.routes.at(id).size() != 3) continue;
    for (const Sample& s : samples) {
      if (s.v > 1e-6) continue;
      auto& st = standing[std::lround(s.t / kDt)];
      if (s.leg == 1 && s.x < 0) st.first = true;
      if (s.leg == 2 && s.x < 0) st.second = true;
    }
  }
  std::set<long> spill;
  for (const auto& [n, st] : standing)
    if (st.first && st.second) spill.insert(n);
  EXPECT_FALSE(spill.empty()) << "the queue before junction 2 never reached junction 1";
  // Junction 1's cross traffic crossed while the queue stood before it.
  int crossing = 0;
  for (const auto& [id, samples] : run.samples)
    for (const Sample& s : samples)
      if (run.routes.at(id).front().junction == 1 && run.routes.at(id).front().lane == kNorth &&
          s.x > 0 && s.x < kW && s.v > 0.1 && spill.count(std::lround(s.t / kDt)))
        ++crossing;
  EXPECT_GT(crossing, 0) << "junction 1's other lanes stopped with the queue (" << spill.size()
                         << " samples)";
  std::cout << arrivals.size() << " robots, longest wait " << run.longest_wait_s
            << " s, most deferrals in a row " << run.max_deferrals << "; the queue reached back "
            << spill.size() * kDt << " s, junction 1's cross traffic crossed meanwhile in "
            << crossing << " samples\n";
}

}  // namespace
}  // namespace intman
