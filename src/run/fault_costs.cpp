#include "run/fault_costs.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "run/fault_injection.hpp"

namespace intman {
namespace {

// Where a robot's front is at t within its lane's RoI: at its entry before
// it arrived, at the RoI's end once it has left.
double FrontAt(const RobotRecord* r, const Geometry& g, int lane, double t) {
  const auto& l = g.lane(lane);
  if (!r || t < r->t_arrival) return -l.approach_length_m;
  return std::min(r->StateAt(t).x, l.intersection_length_m + l.exit_length_m);
}

const RobotRecord* Find(const std::map<int, RobotRecord>& robots, int id) {
  const auto it = robots.find(id);
  return it == robots.end() ? nullptr : &it->second;
}

int ExitsIn(const std::map<int, RobotRecord>& robots, double from, double to) {
  return static_cast<int>(std::count_if(robots.begin(), robots.end(), [&](const auto& r) {
    return r.second.t_exit && *r.second.t_exit >= from && *r.second.t_exit <= to;
  }));
}

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

// Keeps the robots' records of the run it watches.
class RecordKeeper final : public RunObserver {
 public:
  void OnFinish(const std::map<int, RobotRecord>& robots, const RunResult&) override {
    robots_ = robots;
  }
  std::map<int, RobotRecord> robots_;
};

}  // namespace

FaultFreeRun RunWithoutFaults(const PreparedRun& run, const WorldRegistry& worlds,
                              NetworkCache& networks) {
  ScenarioConfig scenario = run.scenario;
  scenario.faults = {};
  RunConfig config = run.config;
  config.faults_file.clear();
  config.show_progress = false;
  config.save_problems = "none";
  config.video.clear();
  PreparedRun fault_free = PrepareRun(std::move(scenario), std::move(config), worlds, networks);
  RecordKeeper keeper;
  const RunResult result = Execute(fault_free, {&keeper});
  return {std::move(keeper.robots_), result.end_time_s, result.metrics};
}

FaultCosts::FaultCosts(FaultFreeRun fault_free, std::shared_ptr<const FaultInjection> faults,
                       const Geometry& geometry)
    : fault_free_(std::move(fault_free)), faults_(std::move(faults)), geometry_(geometry) {}

// The robots held or re-planned at t are the cost of the faults of the
// robots found off their plans then, or else of the closures known then.
void FaultCosts::OnSupervision(double t, const Supervision& s) {
  std::vector<int> moved = s.held;
  moved.insert(moved.end(), s.replanned.begin(), s.replanned.end());
  if (moved.empty()) return;
  const auto& records = faults_->records();
  const auto active = [t](const FaultRecord& f) {
    return f.begin_s && *f.begin_s <= t + 1e-9 && (!f.end_s || t <= *f.end_s + 1e-9);
  };
  bool attributed = false;
  for (size_t i = 0; i < records.size(); ++i) {
    const FaultRecord& f = records[i];
    if (f.kind == FaultKind::kClosure || !f.robot || !active(f)) continue;
    if (std::find(s.off_plan.begin(), s.off_plan.end(), *f.robot) == s.off_plan.end()) continue;
    delayed_[i].insert(moved.begin(), moved.end());
    attributed = true;
  }
  if (attributed || !s.off_plan.empty()) return;
  for (size_t i = 0; i < records.size(); ++i) {
    const FaultRecord& f = records[i];
    if (f.kind == FaultKind::kClosure && f.known_s && *f.known_s <= t + 1e-9 &&
        (!f.end_s || t < *f.end_s))
      delayed_[i].insert(moved.begin(), moved.end());
  }
}

void FaultCosts::Compute(const std::map<int, RobotRecord>& robots, double end_time_s) {
  costs_.clear();
  const auto& records = faults_->records();
  for (size_t i = 0; i < records.size(); ++i)
    if (records[i].begin_s) costs_[records[i].fault] = CostOf(i, robots, end_time_s);
}

FaultCost FaultCosts::CostOf(size_t record, const std::map<int, RobotRecord>& robots,
                             double end_time_s) const {
  const FaultRecord& f = faults_->records()[record];
  FaultCost c;
  const auto it = delayed_.find(record);
  if (it != delayed_.end()) c.delayed.assign(it->second.begin(), it->second.end());
  double last_exit = f.end_s.value_or(0.0);
  bool all_left = true;
  for (int id : c.delayed) {
    const RobotRecord* mine = Find(robots, id);
    const RobotRecord* free = Find(fault_free_.robots, id);
    if (!mine || !mine->t_exit || *mine->t_exit > end_time_s) {
      all_left = false;
      continue;
    }
    last_exit = std::max(last_exit, *mine->t_exit);
    if (free && free->t_exit) c.delay_s += std::max(0.0, *mine->t_exit - *free->t_exit);
  }
  if (f.end_s && all_left) c.recovery_s = std::max(0.0, last_exit - *f.end_s);
  const double from = *f.begin_s;
  const double to = c.recovery_s ? *f.end_s + *c.recovery_s : end_time_s;
  std::set<int> ids;
  for (const auto& [id, r] : robots) ids.insert(id);
  for (const auto& [id, r] : fault_free_.robots) ids.insert(id);
  for (int id : ids) {
    const RobotRecord* mine = Find(robots, id);
    const RobotRecord* free = Find(fault_free_.robots, id);
    const int lane = (mine ? mine : free)->params.lane;
    c.distance_lost_m +=
        (FrontAt(free, geometry_, lane, to) - FrontAt(free, geometry_, lane, from)) -
        (FrontAt(mine, geometry_, lane, to) - FrontAt(mine, geometry_, lane, from));
  }
  if (to > from)
    c.throughput_lost =
        (ExitsIn(fault_free_.robots, from, to) - ExitsIn(robots, from, to)) / (to - from);
  return c;
}

const FaultCost* FaultCosts::cost(int fault) const {
  const auto it = costs_.find(fault);
  return it == costs_.end() ? nullptr : &it->second;
}

nlohmann::json FaultCosts::Summary() const {
  nlohmann::json by_kind = nlohmann::json::object();
  for (FaultKind kind : {FaultKind::kStall, FaultKind::kLag, FaultKind::kClosure}) {
    std::vector<double> recovery;
    int n = 0, never = 0, delayed = 0;
    double distance = 0.0, throughput = 0.0;
    for (const FaultRecord& f : faults_->records()) {
      const FaultCost* c = f.kind == kind ? cost(f.fault) : nullptr;
      if (!c) continue;
      ++n;
      delayed += static_cast<int>(c->delayed.size());
      distance += c->distance_lost_m;
      throughput += c->throughput_lost;
      if (c->recovery_s)
        recovery.push_back(*c->recovery_s);
      else
        ++never;
    }
    if (n == 0) continue;
    nlohmann::json k = {{"faults", n},
                        {"robots_delayed", delayed},
                        {"never_recovered", never},
                        {"distance_lost_m", distance},
                        {"mean_throughput_lost", throughput / n}};
    k["median_recovery_s"] = recovery.empty() ? nlohmann::json() : nlohmann::json(Median(recovery));
    k["worst_recovery_s"] =
        recovery.empty() ? nlohmann::json()
                         : nlohmann::json(*std::max_element(recovery.begin(), recovery.end()));
    by_kind[std::string(to_string(kind))] = k;
  }
  return {{"by_kind", by_kind},
          {"fault_free",
           {{"J", fault_free_.metrics.objective},
            {"throughput", fault_free_.metrics.throughput},
            {"end_time_s", fault_free_.end_time_s}}}};
}

}  // namespace intman
