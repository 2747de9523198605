#include "demand/stream_generator.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <string>
#include <utility>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "util/input_error.hpp"

namespace intman {

std::mt19937_64 SubStream(uint64_t seed, int lane, StreamPurpose purpose) {
  std::seed_seq seq{static_cast<uint32_t>(seed & 0xffffffffu), static_cast<uint32_t>(seed >> 32),
                    static_cast<uint32_t>(lane), static_cast<uint32_t>(purpose)};
  return std::mt19937_64(seq);
}

double UniformUnit(std::mt19937_64& engine) {
  return static_cast<double>(engine() >> 11) * 0x1.0p-53;
}

namespace {

// Unit-rate exponential, > 0 except with probability 2^-53.
double UnitExponential(std::mt19937_64& engine) { return -std::log1p(-UniformUnit(engine)); }

double LaneRate(const TrafficConfig& traffic, int lane) {
  if (traffic.mode == TrafficMode::kHeterogeneous) {
    auto it = traffic.lane_rates.find(lane);
    if (it != traffic.lane_rates.end()) return it->second;
  }
  return traffic.rate_per_lane;
}

// Cumulative burst rate ∫_0^t λ(s) ds for the periodic burst profile.
double BurstCumulative(const BurstConfig& b, double t) {
  const double periods = std::floor(t / b.period_s);
  const double phase = t - periods * b.period_s;
  const double per_period =
      b.high_rate * b.high_duration_s + b.low_rate * (b.period_s - b.high_duration_s);
  return periods * per_period + b.high_rate * std::min(phase, b.high_duration_s) +
         b.low_rate * std::max(0.0, phase - b.high_duration_s);
}

double Mean(const std::vector<double>& v) {
  return v.empty() ? 0.0 : std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
}

void CheckLanesExist(const std::map<int, double>& m, const std::string& field,
                     const Geometry& geometry, const std::string& source) {
  for (const auto& [lane, value] : m) {
    (void)value;
    if (geometry.has_lane(lane)) continue;
    std::vector<int> ids;
    for (const auto& l : geometry.lanes()) ids.push_back(l.id);
    ThrowInputError(source.empty() ? std::string("scenario") : source,
                    fmt::format("{}.{}: lane {} is not in the network (its lanes: {})", field, lane,
                                lane, fmt::join(ids, ", ")));
  }
}

double DrawPriority(const RobotConfig& robots, std::mt19937_64& engine) {
  const double total = std::accumulate(robots.priority_probabilities.begin(),
                                       robots.priority_probabilities.end(), 0.0);
  const double u = UniformUnit(engine) * total;
  double cumulative = 0.0;
  size_t last_possible = 0;
  for (size_t i = 0; i < robots.priorities.size(); ++i) {
    if (robots.priority_probabilities[i] <= 0) continue;
    last_possible = i;
    cumulative += robots.priority_probabilities[i];
    if (u < cumulative) return robots.priorities[i];
  }
  return robots.priorities[last_possible];  // u rounded up to the total
}

}  // namespace

std::vector<RateSegment> LaneRateSchedule(const TrafficConfig& traffic, int lane, double duration_s,
                                          uint64_t seed) {
  std::vector<RateSegment> segments;
  if (!(duration_s > 0)) return segments;
  auto add = [&](double t0, double t1, double rate) {
    t1 = std::min(t1, duration_s);
    if (t1 > t0) segments.push_back({t0, t1, rate});
  };
  switch (traffic.mode) {
    case TrafficMode::kHomogeneous:
    case TrafficMode::kHeterogeneous:
      add(0.0, duration_s, LaneRate(traffic, lane));
      break;
    case TrafficMode::kBurst: {
      const BurstConfig& b = traffic.burst;
      for (double k = 0; k * b.period_s < duration_s; k += 1) {
        const double start = k * b.period_s;
        add(start, start + b.high_duration_s, b.high_rate);
        add(start + b.high_duration_s, (k + 1) * b.period_s, b.low_rate);
      }
      break;
    }
    case TrafficMode::kRandomTimeVarying: {
      const RandomRateConfig& r = traffic.random;
      std::mt19937_64 engine = SubStream(seed, lane, StreamPurpose::kRateSchedule);
      const size_t n = r.rate_choices.size();
      for (double k = 0; k * r.resample_period_s < duration_s; k += 1) {
        const auto pick = static_cast<size_t>(UniformUnit(engine) * static_cast<double>(n));
        add(k * r.resample_period_s, (k + 1) * r.resample_period_s,
            r.rate_choices[std::min(pick, n - 1)]);
      }
      break;
    }
  }
  return segments;
}

double MeanRate(const TrafficConfig& traffic, int lane, double t0, double t1) {
  switch (traffic.mode) {
    case TrafficMode::kHomogeneous:
    case TrafficMode::kHeterogeneous:
      return LaneRate(traffic, lane);
    case TrafficMode::kBurst: {
      const BurstConfig& b = traffic.burst;
      if (t1 <= t0) {
        const double phase = t0 - std::floor(t0 / b.period_s) * b.period_s;
        return phase < b.high_duration_s ? b.high_rate : b.low_rate;
      }
      return (BurstCumulative(b, t1) - BurstCumulative(b, t0)) / (t1 - t0);
    }
    case TrafficMode::kRandomTimeVarying:
      return Mean(traffic.random.rate_choices);
  }
  return 0.0;
}

double EffectiveVmax(const ScenarioConfig& config, const LaneGeometry& lane) {
  return std::min(config.VmaxForLane(lane.id), lane.speed_limit_mps);
}

void CheckScenarioLanes(const ScenarioConfig& config, const Geometry& geometry) {
  // A map is checked when its mode uses it or when the scenario gave it (it
  // differs from the paper's default table, which names the warehouse's lanes).
  const ScenarioConfig defaults;
  if (config.traffic.mode == TrafficMode::kHeterogeneous ||
      config.traffic.lane_rates != defaults.traffic.lane_rates)
    CheckLanesExist(config.traffic.lane_rates, "traffic.lane_rates", geometry, config.source_path);
  if (config.parameter_mode == ParameterMode::kHeterogeneous ||
      config.robots.lane_vmax_mps != defaults.robots.lane_vmax_mps)
    CheckLanesExist(config.robots.lane_vmax_mps, "robots.lane_vmax_mps", geometry,
                    config.source_path);
}

double ExpectedRobots(const ScenarioConfig& config, const Geometry& geometry, uint64_t seed) {
  double total = 0.0;
  for (const LaneGeometry& lane : geometry.lanes())
    for (const RateSegment& s :
         LaneRateSchedule(config.traffic, lane.id, config.timing.duration_s, seed))
      total += s.rate * (s.t1 - s.t0);
  return total;
}

void CheckStreamSize(const ScenarioConfig& config, const Geometry& geometry, uint64_t seed) {
  const double expected = ExpectedRobots(config, geometry, seed);
  if (expected > limits::kMaxExpectedRobots)
    ThrowInputError(config.source_path.empty() ? std::string("scenario") : config.source_path,
                    fmt::format("timing.duration_s = {} s at these rates on {} lanes asks for "
                                "{:.3g} robots; at most {:.0f} in one stream (a shorter duration "
                                "or lower rates)",
                                config.timing.duration_s, geometry.lanes().size(), expected,
                                limits::kMaxExpectedRobots));
}

std::vector<TentativeRobot> GenerateStream(const ScenarioConfig& config, const Geometry& geometry,
                                           uint64_t seed, const std::string& junction_id) {
  config.Validate();
  CheckScenarioLanes(config, geometry);
  CheckStreamSize(config, geometry, seed);

  const RobotConfig& rc = config.robots;
  const bool heterogeneous = config.parameter_mode == ParameterMode::kHeterogeneous;
  std::vector<TentativeRobot> stream;
  for (const LaneGeometry& lane : geometry.lanes()) {
    std::mt19937_64 arrivals = SubStream(seed, lane.id, StreamPurpose::kArrivals);
    std::mt19937_64 speeds = SubStream(seed, lane.id, StreamPurpose::kInitialSpeed);
    std::mt19937_64 priorities = SubStream(seed, lane.id, StreamPurpose::kPriority);
    const double vmax = EffectiveVmax(config, lane);

    // Time change: the k-th arrival is where the cumulative rate Λ reaches E_1 + ... + E_k.
    double target = UnitExponential(arrivals);
    double cumulative_at_start = 0.0;
    for (const RateSegment& seg :
         LaneRateSchedule(config.traffic, lane.id, config.timing.duration_s, seed)) {
      const double mass = seg.rate * (seg.t1 - seg.t0);
      if (seg.rate > 0) {
        while (target < cumulative_at_start + mass) {
          double t = seg.t0 + (target - cumulative_at_start) / seg.rate;
          t = std::clamp(t, seg.t0, std::nextafter(seg.t1, seg.t0));
          TentativeRobot robot{};
          robot.params.lane = lane.id;
          robot.params.length_m = rc.length_m;
          robot.params.vmax_mps = vmax;
          robot.params.umin_mps2 = rc.umin_mps2;
          robot.params.umax_mps2 = rc.umax_mps2;
          robot.params.priority = heterogeneous ? DrawPriority(rc, priorities) : 1.0;
          robot.t_tentative = t;
          robot.v_initial = UniformUnit(speeds) * vmax;
          robot.route = {{junction_id, lane.id}};
          stream.push_back(std::move(robot));
          target += UnitExponential(arrivals);
        }
      }
      cumulative_at_start += mass;
    }
  }
  std::stable_sort(stream.begin(), stream.end(),
                   [](const TentativeRobot& a, const TentativeRobot& b) {
                     if (a.t_tentative != b.t_tentative) return a.t_tentative < b.t_tentative;
                     return a.params.lane < b.params.lane;
                   });
  for (size_t i = 0; i < stream.size(); ++i) stream[i].params.id = static_cast<int>(i + 1);
  return stream;
}

}  // namespace intman
