// The demand as a backend sees it: streams written to an explicit-vehicles
// route file and read back (ReadVehicleRouteFile) have the statistics of
// docs/design.md §3.1. Homogeneous traffic: Poisson, so the inter-arrival times pass a
// Kolmogorov–Smirnov test against Exp(λ) at the 5 % level; burst and random
// time-varying traffic reach their specified mean rates within 5 %.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include "demand/route_file.hpp"
#include "demand/stream_generator.hpp"
#include "network/sumo_network.hpp"
#include "run_helpers.hpp"
#include "statistics.hpp"

namespace intman {
namespace {

using testing::KsCritical5Percent;
using testing::KsStatisticExponential;

namespace fs = std::filesystem;

const SumoIntersection& Net() {
  static const SumoIntersection net =
      LoadSumoIntersection(intman::testing::WarehouseNetwork().string());
  return net;
}

ScenarioConfig Scenario(TrafficMode mode, double duration_s) {
  ScenarioConfig c;
  c.name = "demand_statistics";
  c.traffic.mode = mode;
  c.parameter_mode = ParameterMode::kHeterogeneous;
  c.timing.duration_s = duration_s;
  c.timing.warmup_s = 0.0;
  return c;
}

// The stream of `c` with `seed`, through a written route file and back.
std::vector<TentativeRobot> StreamFromFile(const ScenarioConfig& c, uint64_t seed,
                                           const std::string& name) {
  const fs::path file = intman::testing::FreshTempDir("demand_stats_" + name) / "robots.rou.xml";
  std::ofstream(file) << VehicleRouteFileText(c, Net(), GenerateStream(c, Net().geometry, seed));
  return ReadVehicleRouteFile(file.string(), Net(), c);
}

// Inter-arrival times per lane, the first measured from t = 0.
std::map<int, std::vector<double>> GapsByLane(const std::vector<TentativeRobot>& stream) {
  std::map<int, std::vector<double>> gaps;
  std::map<int, double> last;
  for (const auto& r : stream) {
    const int lane = r.params.lane;
    gaps[lane].push_back(r.t_tentative - last[lane]);  // last[lane] starts at 0
    last[lane] = r.t_tentative;
  }
  return gaps;
}

TEST(DemandStatistics, HomogeneousInterArrivalsPassKsAgainstExponential) {
  const double rate = 0.1;  // robots/lane/s
  ScenarioConfig c = Scenario(TrafficMode::kHomogeneous, 10000);
  c.traffic.rate_per_lane = rate;
  const auto gaps = GapsByLane(StreamFromFile(c, 1, "ks"));
  ASSERT_EQ(gaps.size(), 8u);
  std::vector<double> pooled;
  for (const auto& [lane, g] : gaps) {
    const double d = KsStatisticExponential(g, rate);
    const double critical = KsCritical5Percent(g.size());
    std::printf("KS lane %d: n = %zu, D = %.4f, 5 %% critical value %.4f\n", lane, g.size(), d,
                critical);
    EXPECT_LT(d, critical) << "lane " << lane << ": KS rejects Exp(" << rate << ") at 5 %";
    // About 1000 arrivals per lane (Poisson, sd 32): 4 sd either way.
    EXPECT_NEAR(static_cast<double>(g.size()), rate * 10000, 4 * std::sqrt(rate * 10000));
    pooled.insert(pooled.end(), g.begin(), g.end());
  }
  // The lanes are independent Poisson processes of the same rate, so their
  // gaps pooled are one sample of Exp(rate).
  const double d = KsStatisticExponential(pooled, rate);
  const double critical = KsCritical5Percent(pooled.size());
  std::printf("KS pooled: n = %zu, D = %.4f, 5 %% critical value %.4f\n", pooled.size(), d,
              critical);
  EXPECT_LT(d, critical) << "pooled: KS rejects Exp(" << rate << ") at 5 %";
  // The test has power: the same gaps against a 10 % wrong rate are rejected.
  EXPECT_GT(KsStatisticExponential(pooled, 1.1 * rate), critical);
}

// The count N over [0, T) on 8 lanes is Poisson with mean 8 λ̄ T, λ̄ =
// MeanRate = (0.15·10 + 0.05·20) / 30 = 1/12 robots/lane/s. With T = 30 000 s
// that is 20 000 robots: relative sd 1/sqrt(20 000) = 0.71 %, so 5 % is 7 sd.
TEST(DemandStatistics, BurstModeReachesItsMeanRate) {
  const double duration = 30000;
  ScenarioConfig c = Scenario(TrafficMode::kBurst, duration);
  const auto stream = StreamFromFile(c, 11, "burst");
  const double specified = MeanRate(c.traffic, 1, 0, duration);
  const double measured = static_cast<double>(stream.size()) / (8 * duration);
  std::printf("burst: specified mean %.5f, measured %.5f robots/lane/s (%+.2f %%)\n", specified,
              measured, 100 * (measured / specified - 1));
  EXPECT_NEAR(measured, specified, 0.05 * specified);
  // And per lane (2 500 robots each: relative sd 2 %, 5 % is 2.5 sd, so
  // per lane the tolerance is 4 sd = 8 %).
  std::map<int, double> per_lane;
  for (const auto& r : stream) per_lane[r.params.lane] += 1.0 / duration;
  for (const auto& [lane, m] : per_lane)
    EXPECT_NEAR(m, specified, 4 * std::sqrt(specified / duration)) << "lane " << lane;
}

// Random time-varying traffic: 100 s pieces, each lane's rate drawn uniformly
// from {0.05, 0.06, ..., 0.15} (mean 0.1, variance 0.001). A piece's count has
// variance Var(λ)·100² + E[λ]·100 = 10 + 10 = 20 and mean 10; over T = 50 000 s
// on 8 lanes (4 000 pieces) the total has mean 40 000 and relative sd
// sqrt(4000·20) / 40 000 = 0.71 %, so 5 % is 7 sd.
TEST(DemandStatistics, RandomTimeVaryingReachesItsMeanRate) {
  const double duration = 50000;
  ScenarioConfig c = Scenario(TrafficMode::kRandomTimeVarying, duration);
  const auto stream = StreamFromFile(c, 2, "random");
  const double specified = MeanRate(c.traffic, 1, 0, duration);
  EXPECT_NEAR(specified, 0.1, 1e-12);
  const double measured = static_cast<double>(stream.size()) / (8 * duration);
  std::printf("random: specified mean %.5f, measured %.5f robots/lane/s (%+.2f %%)\n", specified,
              measured, 100 * (measured / specified - 1));
  EXPECT_NEAR(measured, specified, 0.05 * specified);
}

}  // namespace
}  // namespace intman
