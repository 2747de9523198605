#include "demand/stream_generator.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "fixtures.hpp"
#include "statistics.hpp"
#include "util/input_error.hpp"

namespace intman {
namespace {

using testing::KsStatisticExponential;

// The paper's warehouse intersection (docs/design.md §2.4), built without the network loader.
Geometry WarehouseGeometry() { return testing::PaperGeometry(); }

Geometry FourLaneGeometry() {  // lanes 1, 3, 5, 7 of the warehouse, no conflicts needed
  std::vector<LaneGeometry> lanes;
  for (int id : {1, 3, 5, 7}) {
    LaneGeometry l;
    l.id = id;
    l.approach_length_m = 7.0;
    l.intersection_length_m = 2.8;
    l.exit_length_m = 7.0;
    lanes.push_back(l);
  }
  return Geometry(lanes);
}

ScenarioConfig Homogeneous(double rate, double duration_s) {
  ScenarioConfig c;
  c.traffic.mode = TrafficMode::kHomogeneous;
  c.traffic.rate_per_lane = rate;
  c.timing.duration_s = duration_s;
  c.timing.warmup_s = 0.0;
  return c;
}

std::map<int, std::vector<double>> TimesByLane(const std::vector<TentativeRobot>& stream) {
  std::map<int, std::vector<double>> by_lane;
  for (const auto& r : stream) by_lane[r.params.lane].push_back(r.t_tentative);
  return by_lane;
}

// Inter-arrival times on a lane, the first measured from t = 0.
std::vector<double> Gaps(const std::vector<double>& times) {
  std::vector<double> gaps;
  double prev = 0.0;
  for (double t : times) {
    gaps.push_back(t - prev);
    prev = t;
  }
  return gaps;
}

TEST(StreamGenerator, SameSeedSameStreamDifferentSeedDiffers) {
  const Geometry g = WarehouseGeometry();
  ScenarioConfig c = Homogeneous(0.15, 300);
  c.parameter_mode = ParameterMode::kHeterogeneous;
  const auto a = GenerateStream(c, g, 7);
  const auto b = GenerateStream(c, g, 7);
  const auto d = GenerateStream(c, g, 8);
  ASSERT_EQ(a.size(), b.size());
  ASSERT_FALSE(a.empty());
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].params.id, b[i].params.id);
    EXPECT_EQ(a[i].params.lane, b[i].params.lane);
    EXPECT_EQ(a[i].params.priority, b[i].params.priority);
    EXPECT_EQ(a[i].t_tentative, b[i].t_tentative);
    EXPECT_EQ(a[i].v_initial, b[i].v_initial);
  }
  bool differs = a.size() != d.size();
  for (size_t i = 0; !differs && i < a.size(); ++i) differs = a[i].t_tentative != d[i].t_tentative;
  EXPECT_TRUE(differs);
}

// Pins the generator's output: std::mt19937_64 and std::seed_seq are fully
// specified, and the conversion to doubles is our own, so these values hold on
// every standard library (to libm rounding of log1p).
TEST(StreamGenerator, GoldenValuesArePortable) {
  std::mt19937_64 e = SubStream(1, 1, StreamPurpose::kArrivals);
  const double u = UniformUnit(e);
  EXPECT_GE(u, 0.0);
  EXPECT_LT(u, 1.0);
  const auto stream = GenerateStream(Homogeneous(0.1, 100), WarehouseGeometry(), 1);
  ASSERT_GE(stream.size(), 3u);
  // Regenerate the first arrival of the first robot's lane by hand.
  const int lane = stream.front().params.lane;
  std::mt19937_64 arrivals = SubStream(1, lane, StreamPurpose::kArrivals);
  std::mt19937_64 speeds = SubStream(1, lane, StreamPurpose::kInitialSpeed);
  EXPECT_DOUBLE_EQ(stream.front().t_tentative, -std::log1p(-UniformUnit(arrivals)) / 0.1);
  EXPECT_DOUBLE_EQ(stream.front().v_initial, UniformUnit(speeds) * 1.5);
  EXPECT_EQ(stream.front().params.id, 1);
}

TEST(StreamGenerator, IdsFollowTentativeTimeAndParamsComeFromConfig) {
  ScenarioConfig c = Homogeneous(0.2, 500);
  c.robots.length_m = 0.5;
  c.robots.umin_mps2 = -3.0;
  c.robots.umax_mps2 = 1.0;
  const auto s = GenerateStream(c, WarehouseGeometry(), 3);
  for (size_t i = 0; i < s.size(); ++i) {
    EXPECT_EQ(s[i].params.id, static_cast<int>(i + 1));
    if (i > 0) {
      EXPECT_LE(s[i - 1].t_tentative, s[i].t_tentative);
    }
    EXPECT_GE(s[i].t_tentative, 0.0);
    EXPECT_LT(s[i].t_tentative, 500.0);
    EXPECT_EQ(s[i].params.length_m, 0.5);
    EXPECT_EQ(s[i].params.umin_mps2, -3.0);
    EXPECT_EQ(s[i].params.umax_mps2, 1.0);
    EXPECT_EQ(s[i].params.vmax_mps, 1.5);
    EXPECT_EQ(s[i].params.priority, 1.0);  // homogeneous parameters
  }
}

TEST(StreamGenerator, HomogeneousInterArrivalsAreExponential) {
  const double rate = 0.1;
  const auto by_lane =
      TimesByLane(GenerateStream(Homogeneous(rate, 10000), WarehouseGeometry(), 1));
  ASSERT_EQ(by_lane.size(), 8u);
  for (const auto& [lane, times] : by_lane) {
    SCOPED_TRACE("lane " + std::to_string(lane));
    const std::vector<double> gaps = Gaps(times);
    const double n = static_cast<double>(gaps.size());
    EXPECT_NEAR(n, rate * 10000, 4 * std::sqrt(rate * 10000));  // Poisson count, 4 sigma
    const double d = KsStatisticExponential(gaps, rate);
    EXPECT_LT(d, 1.358 / std::sqrt(n)) << "KS rejects Exp(" << rate << ") at 5 %";
  }
}

// At the 5 % level the KS test rejects a correct generator about 5 % of the
// time: over many seeds and lanes, the rejection frequency stays near 5 %.
TEST(StreamGenerator, KsRejectionRateIsNominal) {
  const double rate = 0.1;
  int tests = 0;
  int rejections = 0;
  for (uint64_t seed = 100; seed < 125; ++seed) {
    for (const auto& [lane, times] :
         TimesByLane(GenerateStream(Homogeneous(rate, 5000), WarehouseGeometry(), seed))) {
      const auto gaps = Gaps(times);
      ++tests;
      if (KsStatisticExponential(gaps, rate) >= 1.358 / std::sqrt(static_cast<double>(gaps.size())))
        ++rejections;
    }
  }
  EXPECT_EQ(tests, 200);
  EXPECT_LE(rejections, 20);  // Binomial(200, 0.05): mean 10, P(>20) < 0.2 %
}

TEST(StreamGenerator, HeterogeneousTrafficRatesPerLane) {
  ScenarioConfig c = Homogeneous(0.0, 20000);
  c.traffic.mode = TrafficMode::kHeterogeneous;  // paper lane rates
  const auto by_lane = TimesByLane(GenerateStream(c, WarehouseGeometry(), 5));
  for (const auto& [lane, rate] : c.traffic.lane_rates) {
    SCOPED_TRACE("lane " + std::to_string(lane));
    const double count = static_cast<double>(by_lane.at(lane).size());
    EXPECT_NEAR(count / 20000, rate, 0.05 * rate);
    EXPECT_EQ(MeanRate(c.traffic, lane, 0, 20000), rate);
  }
}

TEST(StreamGenerator, BurstModeFollowsProfileAndMeanRate) {
  ScenarioConfig c = Homogeneous(0.0, 30000);
  c.traffic.mode = TrafficMode::kBurst;  // 0.15 for 10 s, 0.05 for 20 s, every 30 s
  const double mean = MeanRate(c.traffic, 1, 0, 30000);
  EXPECT_NEAR(mean, (0.15 * 10 + 0.05 * 20) / 30, 1e-12);
  EXPECT_EQ(MeanRate(c.traffic, 1, 35, 35), 0.15);
  EXPECT_EQ(MeanRate(c.traffic, 1, 45, 45), 0.05);
  EXPECT_NEAR(MeanRate(c.traffic, 1, 0, 10), 0.15, 1e-12);
  EXPECT_NEAR(MeanRate(c.traffic, 1, 5, 15), 0.10, 1e-12);

  const auto stream = GenerateStream(c, WarehouseGeometry(), 11);
  double high = 0;
  double low = 0;
  for (const auto& r : stream) (std::fmod(r.t_tentative, 30.0) < 10.0 ? high : low) += 1;
  const double lanes = 8;
  EXPECT_NEAR((high + low) / (lanes * 30000), mean, 0.05 * mean);
  EXPECT_NEAR(high / (lanes * 10000), 0.15, 0.05 * 0.15);  // 1/3 of the time at 0.15
  EXPECT_NEAR(low / (lanes * 20000), 0.05, 0.05 * 0.05);   // 2/3 of the time at 0.05
}

TEST(StreamGenerator, RandomTimeVaryingReachesMeanRate) {
  ScenarioConfig c = Homogeneous(0.0, 50000);
  c.traffic.mode = TrafficMode::kRandomTimeVarying;
  const double mean = MeanRate(c.traffic, 1, 0, 50000);
  EXPECT_NEAR(mean, 0.10, 1e-12);

  // The schedule: 100 s pieces, each rate one of the choices, lanes independent.
  const auto s1 = LaneRateSchedule(c.traffic, 1, 50000, 2);
  const auto s2 = LaneRateSchedule(c.traffic, 2, 50000, 2);
  ASSERT_EQ(s1.size(), 500u);
  int same = 0;
  double schedule_mean = 0;
  for (size_t k = 0; k < s1.size(); ++k) {
    EXPECT_DOUBLE_EQ(s1[k].t0, 100.0 * static_cast<double>(k));
    EXPECT_DOUBLE_EQ(s1[k].t1, 100.0 * static_cast<double>(k + 1));
    const auto& choices = c.traffic.random.rate_choices;
    EXPECT_NE(std::find(choices.begin(), choices.end(), s1[k].rate), choices.end());
    same += s1[k].rate == s2[k].rate;
    schedule_mean += s1[k].rate / 500;
  }
  EXPECT_LT(same, 150);  // independent lanes agree about 1 time in 11
  EXPECT_NEAR(schedule_mean, mean, 0.05 * mean);

  const auto stream = GenerateStream(c, WarehouseGeometry(), 2);
  const double realized = static_cast<double>(stream.size()) / (8 * 50000.0);
  EXPECT_NEAR(realized, mean, 0.05 * mean);
}

TEST(StreamGenerator, HeterogeneousParameters) {
  ScenarioConfig c = Homogeneous(0.2, 20000);
  c.parameter_mode = ParameterMode::kHeterogeneous;
  const auto stream = GenerateStream(c, WarehouseGeometry(), 9);
  std::map<double, double> freq;
  for (const auto& r : stream) {
    freq[r.params.priority] += 1.0 / static_cast<double>(stream.size());
    EXPECT_EQ(r.params.vmax_mps, c.robots.lane_vmax_mps.at(r.params.lane));
    EXPECT_EQ(r.params.vmax_mps,
              (r.params.lane == 1 || r.params.lane == 4 || r.params.lane == 5 || r.params.lane == 8)
                  ? 1.5
                  : 1.0);
  }
  ASSERT_EQ(freq.size(), 4u);
  const std::map<double, double> expected = {{1, 0.5}, {2, 0.3}, {4, 0.15}, {5, 0.05}};
  const double n = static_cast<double>(stream.size());  // about 32 000
  for (const auto& [priority, p] : expected) {
    SCOPED_TRACE("priority " + std::to_string(priority));
    EXPECT_NEAR(freq.at(priority), p, 4 * std::sqrt(p * (1 - p) / n));
  }
}

TEST(StreamGenerator, LanesMissingFromVmaxMapUseVmax) {
  ScenarioConfig c = Homogeneous(0.2, 200);
  c.parameter_mode = ParameterMode::kHeterogeneous;
  c.robots.vmax_mps = 1.2;
  c.robots.lane_vmax_mps = {{1, 0.8}};
  for (const auto& r : GenerateStream(c, WarehouseGeometry(), 4))
    EXPECT_EQ(r.params.vmax_mps, r.params.lane == 1 ? 0.8 : 1.2);
}

TEST(StreamGenerator, TheLanesSpeedLimitCapsVmaxAndTheInitialSpeeds) {
  ScenarioConfig c = Homogeneous(0.2, 300);
  c.parameter_mode = ParameterMode::kHeterogeneous;  // 1.0 or 1.5 m/s by lane
  const Geometry open = WarehouseGeometry();
  // Lanes 1-4 allow 1.2 m/s, lanes 5-8 the robots' own 1.5 m/s.
  std::vector<LaneGeometry> lanes = open.lanes();
  for (auto& l : lanes) l.speed_limit_mps = l.id <= 4 ? 1.2 : 1.5;
  const Geometry limited(lanes);
  for (const auto& l : limited.lanes())
    EXPECT_EQ(EffectiveVmax(c, l), std::min(c.VmaxForLane(l.id), l.id <= 4 ? 1.2 : 1.5));
  const auto a = GenerateStream(c, open, 6);
  const auto b = GenerateStream(c, limited, 6);
  ASSERT_EQ(a.size(), b.size());
  int capped = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(a[i].params.lane, b[i].params.lane);
    EXPECT_EQ(a[i].t_tentative, b[i].t_tentative);
    const double vmax = std::min(a[i].params.vmax_mps, b[i].params.lane <= 4 ? 1.2 : 1.5);
    EXPECT_EQ(b[i].params.vmax_mps, vmax);
    EXPECT_LE(b[i].v_initial, vmax);
    if (vmax == a[i].params.vmax_mps) {
      // Not capped: the same robot to the bit.
      EXPECT_EQ(b[i].v_initial, a[i].v_initial);
    } else {
      // Capped: the same draw on [0, the limit].
      EXPECT_NEAR(b[i].v_initial / vmax, a[i].v_initial / a[i].params.vmax_mps, 1e-15);
      ++capped;
    }
  }
  EXPECT_GT(capped, 10);
}

TEST(StreamGenerator, InitialSpeedsUniformOnZeroToVmax) {
  ScenarioConfig c = Homogeneous(0.2, 20000);
  c.parameter_mode = ParameterMode::kHeterogeneous;
  const auto stream = GenerateStream(c, WarehouseGeometry(), 13);
  std::vector<double> scaled;  // v / vmax, uniform on [0, 1]
  for (const auto& r : stream) {
    EXPECT_GE(r.v_initial, 0.0);
    EXPECT_LE(r.v_initial, r.params.vmax_mps);
    scaled.push_back(r.v_initial / r.params.vmax_mps);
  }
  std::sort(scaled.begin(), scaled.end());
  const double n = static_cast<double>(scaled.size());
  double d = 0;
  for (size_t i = 0; i < scaled.size(); ++i)
    d = std::max(
        {d, static_cast<double>(i + 1) / n - scaled[i], scaled[i] - static_cast<double>(i) / n});
  EXPECT_LT(d, 1.358 / std::sqrt(n)) << "KS rejects U[0, 1] at 5 %";
  double mean = 0;
  for (double s : scaled) mean += s / n;
  EXPECT_NEAR(mean, 0.5, 0.01);
}

TEST(StreamGenerator, AddingALaneLeavesOtherLanesUnchanged) {
  ScenarioConfig c = Homogeneous(0.15, 1000);
  c.parameter_mode = ParameterMode::kHeterogeneous;
  c.traffic.mode = TrafficMode::kRandomTimeVarying;
  c.robots.lane_vmax_mps = {{1, 1.5}, {3, 1.0}, {5, 1.5}, {7, 1.0}};
  const auto small = GenerateStream(c, FourLaneGeometry(), 21);
  const auto full = GenerateStream(c, WarehouseGeometry(), 21);
  std::vector<TentativeRobot> full_on_small_lanes;
  for (const auto& r : full)
    if (r.params.lane % 2 == 1) full_on_small_lanes.push_back(r);
  ASSERT_EQ(small.size(), full_on_small_lanes.size());
  for (size_t i = 0; i < small.size(); ++i) {
    EXPECT_EQ(small[i].params.lane, full_on_small_lanes[i].params.lane);
    EXPECT_EQ(small[i].t_tentative, full_on_small_lanes[i].t_tentative);
    EXPECT_EQ(small[i].v_initial, full_on_small_lanes[i].v_initial);
    EXPECT_EQ(small[i].params.priority, full_on_small_lanes[i].params.priority);
  }
}

TEST(StreamGenerator, ZeroRateLaneHasNoRobots) {
  ScenarioConfig c = Homogeneous(0.1, 1000);
  c.traffic.mode = TrafficMode::kHeterogeneous;
  c.traffic.lane_rates = {{3, 0.0}};  // others use rate_per_lane
  const auto by_lane = TimesByLane(GenerateStream(c, WarehouseGeometry(), 1));
  EXPECT_EQ(by_lane.count(3), 0u);
  EXPECT_EQ(by_lane.size(), 7u);
}

TEST(StreamGenerator, UnknownLaneInMapsIsInputError) {
  ScenarioConfig c = Homogeneous(0.1, 100);
  c.source_path = "my.toml";
  c.traffic.mode = TrafficMode::kHeterogeneous;
  c.traffic.lane_rates[9] = 0.1;
  try {
    GenerateStream(c, WarehouseGeometry(), 1);
    FAIL() << "no error";
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("my.toml"), std::string::npos) << msg;
    EXPECT_NE(msg.find("traffic.lane_rates.9"), std::string::npos) << msg;
  }
  ScenarioConfig v = Homogeneous(0.1, 100);
  v.parameter_mode = ParameterMode::kHeterogeneous;  // default map names lanes 1..8
  EXPECT_THROW(GenerateStream(v, FourLaneGeometry(), 1), InputError);
  v.parameter_mode = ParameterMode::kHomogeneous;  // map unused: not checked
  EXPECT_NO_THROW(GenerateStream(v, FourLaneGeometry(), 1));
}

TEST(StreamGenerator, InvalidConfigIsInputError) {
  ScenarioConfig c = Homogeneous(-0.1, 100);
  EXPECT_THROW(GenerateStream(c, WarehouseGeometry(), 1), InputError);
}

}  // namespace
}  // namespace intman
