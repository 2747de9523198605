#include "run/fault_injection.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <set>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "util/input_error.hpp"

namespace intman {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

[[noreturn]] void Bad(const FaultSpec& f, std::string_view key, const std::string& problem) {
  ThrowInputError(f.source, fmt::format("{}: {}", f.Field(key), problem));
}

void CheckLane(const FaultSpec& f, std::string_view key, int lane, const Geometry& g) {
  if (!g.has_lane(lane))
    Bad(f, key, fmt::format("no lane {} in the network (lanes {})", lane, g.lanes().size()));
}

// x on `lane` lies in its RoI [-d, w + e].
void CheckPlace(const FaultSpec& f, std::string_view key, int lane, double x, const Geometry& g) {
  const LaneGeometry& l = g.lane(lane);
  const double end = l.intersection_length_m + l.exit_length_m;
  if (x < -l.approach_length_m || x > end)
    Bad(f, key,
        fmt::format("{} m is outside lane {}'s region of interest [{}, {}] m", x, lane,
                    -l.approach_length_m, end));
}

// x lies in some lane's RoI: a robot whose lane is not known before the run
// (the lab's) is checked against the longest.
void CheckAnyPlace(const FaultSpec& f, double x, const Geometry& g) {
  double lo = 0.0, hi = 0.0;
  for (const LaneGeometry& l : g.lanes()) {
    lo = std::min(lo, -l.approach_length_m);
    hi = std::max(hi, l.intersection_length_m + l.exit_length_m);
  }
  if (x < lo || x > hi)
    Bad(f, "at_m",
        fmt::format("{} m is outside every lane's region of interest [{}, {}] m", x, lo, hi));
}

// The region of a closure: each lane's stretch (a lane's conflict zone: [0, w]).
std::vector<LaneStretch> Region(const FaultSpec& f, const Geometry& g) {
  std::vector<LaneStretch> region;
  for (int lane : f.lanes) region.push_back({lane, 0.0, g.lane(lane).intersection_length_m});
  if (f.lane) region.push_back({*f.lane, f.from_m, f.to_m});
  return region;
}

std::string Origin(const FaultSpec& f) { return fmt::format("{} faults[{}]", f.source, f.index); }

double Uniform(std::mt19937_64& e, const std::vector<double>& range) {
  return range[0] + UniformUnit(e) * (range[1] - range[0]);
}
double Gap(std::mt19937_64& e, double rate) {
  return rate > 0 ? -std::log1p(-UniformUnit(e)) / rate : kInf;
}

}  // namespace

void CheckFaults(const FaultList& faults, const Geometry& g,
                 const std::vector<TentativeRobot>* stream, const std::vector<int>& bodies) {
  std::map<int, int> lane_of;  // each robot's lane (its first leg's)
  if (stream)
    for (const TentativeRobot& r : *stream) lane_of[r.params.id] = r.params.lane;
  for (const FaultSpec& f : faults.faults) {
    if (f.kind == FaultKind::kClosure) {
      for (int lane : f.lanes) CheckLane(f, "lanes", lane, g);
      if (f.lane) {
        CheckLane(f, "lane", *f.lane, g);
        CheckPlace(f, "from_m", *f.lane, f.from_m, g);
        CheckPlace(f, "to_m", *f.lane, f.to_m, g);
      }
    } else if (f.kind != FaultKind::kRandom) {
      const auto robot = f.target.robot ? lane_of.find(*f.target.robot) : lane_of.end();
      if (f.target.robot && stream && robot == lane_of.end())
        Bad(f, "robot",
            fmt::format("no robot {} in the run's stream ({} robots)", *f.target.robot,
                        lane_of.size()));
      if (f.target.lane) CheckLane(f, "lane", *f.target.lane, g);
      if (f.target.lab_robot && bodies.empty())
        Bad(f, "lab_robot", "only the lab world (--backend lab) has lab robots");
      if (f.target.lab_robot &&
          std::find(bodies.begin(), bodies.end(), *f.target.lab_robot) == bodies.end())
        Bad(f, "lab_robot",
            fmt::format("no robot {} in the lab configuration (robots {})", *f.target.lab_robot,
                        fmt::join(bodies, ", ")));
      // The place on the robot's lane: the given lane, or the robot's own.
      const std::optional<int> lane =
          f.target.lane
              ? f.target.lane
              : (robot != lane_of.end() ? std::optional<int>(robot->second) : std::nullopt);
      if (f.at_m && lane) CheckPlace(f, "at_m", *lane, *f.at_m, g);
      if (f.at_m && !lane) CheckAnyPlace(f, *f.at_m, g);
    }
  }
}

FaultInjection::FaultInjection(const FaultList& faults, uint64_t seed, const Geometry& geometry)
    : specs_(faults.faults), seed_(seed) {
  for (size_t i = 0; i < specs_.size(); ++i) {
    const FaultSpec& f = specs_[i];
    if (f.kind == FaultKind::kRandom) continue;
    FaultRecord r;
    r.fault = static_cast<int>(records_.size()) + 1;
    r.kind = f.kind;
    r.origin = Origin(f);
    if (f.kind == FaultKind::kClosure) {
      r.region = Region(f, geometry);
      if (f.lane) r.lane = f.lane;
      closure_start_s_[records_.size()] = f.start_s;  // begins once the clock is there
      r.end_s = f.end_s;
      r.announced = f.announce_s.has_value();
      if (f.announce_s) r.known_s = std::max(0.0, f.start_s - *f.announce_s);
    } else {
      r.robot = f.target.robot;
      r.lane = f.target.lane;
      r.lab_robot = f.target.lab_robot;
      r.fraction = f.fraction;
      listed_.push_back({i, records_.size(), f.target.robot, false});
    }
    records_.push_back(std::move(r));
  }
}

void FaultInjection::Admitted(const RobotParams& params) { params_[params.id] = params; }

void FaultInjection::Begin(FaultRecord record, double t) {
  record.begin_s = t;
  Active a{records_.size(), record.kind, *record.robot, std::nullopt, record.fraction};
  if (record.end_s) a.end_s = record.end_s;
  records_.push_back(std::move(record));
  active_.push_back(a);
}

// A listed stall or lag whose robot is at its place and time begins.
void FaultInjection::Trigger(const RobotReport& r, double t) {
  const bool first_seen = !last_state_.count(r.id);
  if (first_seen) ++lane_count_[r.lane];
  for (size_t i = 0; i < listed_.size(); ++i) {
    Listed& l = listed_[i];
    if (l.begun) continue;
    const FaultSpec& f = specs_[l.spec];
    if (f.target.lab_robot) {  // wherever it is at at_s: here, in the RoI
      if (r.body != f.target.lab_robot || t < *f.at_s - 1e-9) continue;
      l.robot = r.id;
    }
    if (!l.robot && f.target.lane == r.lane) {
      if (f.at_m) {  // the nth robot to pass at_m on the lane
        const auto it = last_x_.find(r.id);
        const bool passes = r.state.x >= *f.at_m && (it == last_x_.end() || it->second < *f.at_m);
        if (passes && ++place_count_[i] == f.target.nth) l.robot = r.id;
      } else if (first_seen && lane_count_[r.lane] == f.target.nth) {
        l.robot = r.id;
      }
    }
    if (l.robot != r.id) continue;
    if ((f.at_s && t < *f.at_s - 1e-9) || (f.at_m && r.state.x < *f.at_m)) continue;
    l.begun = true;
    FaultRecord& rec = records_[l.record];
    rec.robot = r.id;
    rec.lane = r.lane;
    rec.begin_s = t;
    if (f.duration_s) rec.end_s = t + *f.duration_s;
    active_.push_back({l.record, f.kind, r.id, rec.end_s, f.fraction});
  }
}

// The random faults of robot r: its exposure since the last sample, and the
// faults whose drawn robot-second it reached.
void FaultInjection::Draw(const RobotReport& r, double t, double dt) {
  for (size_t i = 0; i < specs_.size(); ++i) {
    const FaultSpec& f = specs_[i];
    if (f.kind != FaultKind::kRandom) continue;
    auto [it, fresh] = drawn_.try_emplace({static_cast<int>(i), r.id});
    Drawn& d = it->second;
    if (fresh) {
      // Its own stream per random fault and robot: the same faults whatever
      // the other robots do, under every world.
      std::seed_seq seq{static_cast<uint32_t>(seed_), static_cast<uint32_t>(seed_ >> 32),
                        static_cast<uint32_t>(i), static_cast<uint32_t>(r.id)};
      d.engine.seed(seq);
      d.next_stall = Gap(d.engine, f.stall_rate);
      d.next_lag = Gap(d.engine, f.lag_rate);
    }
    if (t < f.start_s || (f.end_s && t >= *f.end_s)) continue;
    if (!fresh) d.exposure_s += dt;
    for (FaultKind kind : {FaultKind::kStall, FaultKind::kLag}) {
      double& next = kind == FaultKind::kStall ? d.next_stall : d.next_lag;
      if (d.exposure_s < next) continue;
      FaultRecord rec;
      rec.fault = static_cast<int>(records_.size()) + 1;
      rec.kind = kind;
      rec.robot = r.id;
      rec.lane = r.lane;
      rec.origin = "drawn from " + Origin(f);
      const double duration =
          Uniform(d.engine, kind == FaultKind::kStall ? f.stall_duration_s : f.lag_duration_s);
      if (kind == FaultKind::kLag) rec.fraction = Uniform(d.engine, f.lag_fraction);
      rec.end_s = t + duration;
      next = d.exposure_s + duration +
             Gap(d.engine, kind == FaultKind::kStall ? f.stall_rate : f.lag_rate);
      Begin(std::move(rec), t);
    }
  }
}

// An unannounced closure is known from the first step a robot's body is in it.
// A closure takes effect once the run's clock reaches its start_s.
void FaultInjection::FindClosures(const WorldSample& sample) {
  const double t = sample.t_s;
  for (const auto& [i, start_s] : closure_start_s_)
    if (!records_[i].begin_s && t >= start_s - 1e-9) records_[i].begin_s = start_s;
  for (FaultRecord& rec : records_) {
    if (rec.kind != FaultKind::kClosure || rec.known_s || !rec.begin_s) continue;
    if (rec.end_s && t >= *rec.end_s) continue;
    for (const RobotReport& r : sample.robots) {
      const auto p = params_.find(r.id);
      const double length = p == params_.end() ? 0.0 : p->second.length_m;
      for (const LaneStretch& s : rec.region)
        if (r.lane == s.lane && r.state.x > s.from_m && r.state.x - length < s.to_m)
          rec.known_s = t;
    }
  }
}

void FaultInjection::Observe(WorldSample& sample) {
  const double t = sample.t_s, dt = t - last_t_;
  for (const RobotArrival& a : sample.arrivals) params_[a.params.id] = a.params;
  for (const EntryRequest& e : sample.entry_requests) params_[e.params.id] = e.params;
  std::erase_if(active_, [t](const Active& a) { return a.end_s && t >= *a.end_s - 1e-9; });
  std::map<int, RobotState> now;
  for (const RobotReport& r : sample.robots) {
    Trigger(r, t);
    Draw(r, t, dt);
    now[r.id] = r.state;
  }
  last_x_.clear();
  for (const auto& [id, s] : now) last_x_[id] = s.x;
  for (const auto& [id, s] : now) last_state_[id] = s;
  FindClosures(sample);
  for (const auto& [i, start_s] : closure_start_s_) {
    const FaultRecord& rec = records_[i];
    if (rec.known_s && t >= *rec.known_s - 1e-9 && !(rec.end_s && t >= *rec.end_s))
      sample.closures.push_back(
          {rec.fault, rec.region, start_s, rec.end_s, *rec.known_s, rec.announced});
  }
  last_t_ = t;
}

// The trajectory a faulty robot follows from its reported state s at t:
// stalled, braking at umin to a standstill and held there; lagging, a
// fraction of the commanded acceleration (u > 0) with its speed capped at
// that fraction of its bound (docs/design.md §17.2).
Trajectory FaultInjection::Faulty(const Active& a, const RobotParams& p, const RobotState& s,
                                  const Trajectory* plan, double t, double dt) const {
  std::vector<double> times{t}, controls;
  if (a.kind == FaultKind::kStall) {
    double v = std::max(0.0, s.v);
    do {
      const double u = std::max(p.umin_mps2, -v / dt);
      controls.push_back(u);
      times.push_back(times.back() + dt);
      v = std::max(0.0, v + u * dt);
    } while (v > 0.0 && controls.size() < 100000);
  } else {
    // A weak battery weakens the drive, not the brakes: only u > 0 is
    // scaled. Above its cap (a lag that begins faster), it slows at
    // fraction * u_min, or harder where its plan brakes harder.
    const double cap = a.fraction * p.vmax_mps;
    double u = plan ? plan->AccelAt(t) : 0.0;
    if (u > 0) u *= a.fraction;
    if (s.v > cap)
      u = std::min(u, std::max(a.fraction * p.umin_mps2, (cap - s.v) / dt));
    else if (s.v + u * dt > cap)
      u = (cap - s.v) / dt;
    if (s.v + u * dt < 0) u = -s.v / dt;
    controls.push_back(u);
    times.push_back(t + dt);
  }
  return Trajectory::FromControls(std::move(times), s, std::move(controls));
}

void FaultInjection::StallBodies(double t, const std::function<bool(int, bool)>& stall) {
  std::erase_if(body_stalls_, [&](const BodyStall& b) {
    if (!b.end_s || t < *b.end_s - 1e-9) return false;
    stall(b.body, false);
    return true;
  });
  for (Listed& l : listed_) {
    const FaultSpec& f = specs_[l.spec];
    if (l.begun || !f.target.lab_robot || t < *f.at_s - 1e-9) continue;
    if (!stall(*f.target.lab_robot, true)) continue;  // not where it can stall yet
    l.begun = true;
    FaultRecord& rec = records_[l.record];
    rec.begin_s = t;
    if (f.duration_s) rec.end_s = t + *f.duration_s;
    body_stalls_.push_back({*f.target.lab_robot, rec.end_s});
  }
}

const PlanTable& FaultInjection::Rewrite(const PlanTable& plans, double t, double dt) {
  rewritten_.clear();
  rewritten_.reserve(plans.entries().size());
  table_.Clear();
  for (const auto& [robot, plan] : plans.entries()) {
    const Active* fault = nullptr;  // a stall wins over a lag
    for (const Active& a : active_)
      if (a.robot == robot && (!fault || a.kind == FaultKind::kStall)) fault = &a;
    const auto p = params_.find(robot);
    const auto s = last_state_.find(robot);
    // Once its faults are over a robot follows its plans again: the
    // controller re-plans a robot it found off its plan (docs/design.md §17.4).
    if (!fault || p == params_.end() || s == last_state_.end()) {
      table_.Add(robot, plan);
      continue;
    }
    rewritten_.push_back(Faulty(*fault, p->second, s->second, plan, t, dt));
    table_.Add(robot, &rewritten_.back());
  }
  return table_;
}

nlohmann::json FaultInjection::Summary() const {
  nlohmann::json j = {{"stall", 0}, {"lag", 0}, {"closure", 0}, {"never_began", 0}};
  for (const FaultRecord& r : records_) {
    // A closure takes effect once the clock reaches its start; a robot's
    // fault once its robot is there.
    const bool began = r.begin_s.has_value();
    auto& count = j[began ? std::string(to_string(r.kind)) : std::string("never_began")];
    count = count.get<int>() + 1;
  }
  return j;
}

namespace {

// The layer: the inner world does what the faults make of its plans.
class FaultyWorld final : public Backend {
 public:
  FaultyWorld(std::unique_ptr<Backend> world, std::shared_ptr<FaultInjection> faults)
      : world_(std::move(world)), faults_(std::move(faults)) {}
  std::string name() const override { return world_->name(); }
  ClockKind clock() const override { return world_->clock(); }
  bool reports_world_state() const override { return world_->reports_world_state(); }
  WorldSample Start(const RunClock& clock) override { return Seen(world_->Start(clock)); }
  RobotReport Admit(const RobotParams& params, RobotState state,
                    const std::vector<RouteLeg>& route) override {
    faults_->Admitted(params);
    return world_->Admit(params, state, route);
  }
  WorldSample Step(const PlanTable& plans, double until_s) override {
    faults_->StallBodies(
        t_, [this](int body, bool stalled) { return world_->StallBody(body, stalled); });
    return Seen(world_->Step(faults_->Rewrite(plans, t_, until_s - t_), until_s));
  }
  bool StallBody(int body, bool stalled) override { return world_->StallBody(body, stalled); }
  void AnswerEntry(int robot, bool granted) override { world_->AnswerEntry(robot, granted); }
  void EndEarly(const std::string& reason) override { world_->EndEarly(reason); }
  void Shutdown() override { world_->Shutdown(); }

 private:
  WorldSample Seen(WorldSample s) {
    faults_->Observe(s);
    t_ = s.t_s;
    return s;
  }
  std::unique_ptr<Backend> world_;
  std::shared_ptr<FaultInjection> faults_;
  double t_ = 0.0;
};

}  // namespace

std::unique_ptr<Backend> WithFaults(std::unique_ptr<Backend> world,
                                    std::shared_ptr<FaultInjection> faults) {
  return std::make_unique<FaultyWorld>(std::move(world), std::move(faults));
}

}  // namespace intman
