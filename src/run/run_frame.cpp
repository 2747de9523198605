#include "run/run_frame.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include <fmt/format.h>

#include <nlohmann/json.hpp>

#include "util/input_error.hpp"
#include "util/valid_utf8.hpp"

namespace intman {
namespace {

// Adds the wall time of its scope to a total: a world call's cost.
class ScopedTimer {
 public:
  explicit ScopedTimer(double& total_s) : total_s_(total_s) {}
  ScopedTimer(const ScopedTimer&) = delete;
  ScopedTimer& operator=(const ScopedTimer&) = delete;
  ~ScopedTimer() {
    total_s_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
  }

 private:
  double& total_s_;
  std::chrono::steady_clock::time_point t0_ = std::chrono::steady_clock::now();
};

}  // namespace

const SumoIntersection& OnlyJunction(const Network& network) {
  if (network.junctions.size() != 1)
    throw std::invalid_argument(
        "the run loop manages one junction (issue 32 lifts it); the network has " +
        std::to_string(network.junctions.size()));
  return network.junctions.front();
}

LoopSettings::LoopSettings(const RunSpec& source)
    : step_s(source.sim_step_s),
      duration_s(source.duration_s),
      warmup_s(source.warmup_s),
      last_step(std::llround((source.duration_s + source.drain_limit_s) / source.sim_step_s)),
      controller(source.controller),
      coordination_offsets_s(source.coordination_offsets_s),
      fallback_solver(source.fallback_solver),
      plan_from_predictions(source.plan_from_predictions),
      coordination_lead_s(source.coordination_lead_s),
      judged_tracking_bound_m(source.judged_tracking_bound_m),
      interrupted(source.interrupted),
      record_ended_early(source.record_ended_early),
      spec(&source) {}

void ObserverList::OnStart(const RunStart& s) {
  for (RunObserver* o : observers_) o->OnStart(s);
}
void ObserverList::OnSolve(const TrajectoryProblem& p, const SolveResult& r) {
  for (RunObserver* o : observers_) o->OnSolve(p, r);
}
void ObserverList::OnCoordination(double t, const CoordinationStats& stats) {
  for (RunObserver* o : observers_) o->OnCoordination(t, stats);
}
void ObserverList::OnSupervision(double t, const Supervision& s) {
  for (RunObserver* o : observers_) o->OnSupervision(t, s);
}
void ObserverList::OnStep(const StepSample& s) {
  for (RunObserver* o : observers_) o->OnStep(s);
}
void ObserverList::OnCollision(const WorldCollision& c) {
  for (RunObserver* o : observers_) o->OnCollision(c);
}
void ObserverList::OnFinish(const std::map<int, RobotRecord>& robots, const RunResult& result) {
  for (RunObserver* o : observers_) o->OnFinish(robots, result);
}

StreamQueues::StreamQueues(const std::vector<TentativeRobot>& stream) {
  for (const auto& r : stream)
    lanes_[{r.route.empty() ? std::string() : r.route.front().junction, r.params.lane}].push_back(
        &r);
  for (auto& [lane, q] : lanes_)
    std::stable_sort(q.begin(), q.end(),
                     [](auto* a, auto* b) { return a->t_tentative < b->t_tentative; });
}

size_t StreamQueues::size() const {
  size_t n = 0;
  for (const auto& [entry, q] : lanes_) n += q.size();
  return n;
}

bool StreamQueues::empty() const {
  return std::all_of(lanes_.begin(), lanes_.end(),
                     [](const auto& lq) { return lq.second.empty(); });
}

WorldLink::WorldLink(Backend& backend, RunObserver& observers)
    : backend_(backend), observers_(observers), kind_(backend.clock()) {}

WorldSample WorldLink::Start() {
  clock_.emplace(kind_);
  const ScopedTimer timer(backend_s_);
  return backend_.Start(*clock_);
}

RobotReport WorldLink::Admit(const RobotParams& params, RobotState state,
                             const std::vector<RouteLeg>& route) {
  const ScopedTimer timer(backend_s_);
  return backend_.Admit(params, state, route);
}

void WorldLink::AnswerEntry(int robot, bool granted) {
  const ScopedTimer timer(backend_s_);
  backend_.AnswerEntry(robot, granted);
}

WorldSample WorldLink::Step(const PlanTable& plans, double t_next) {
  if (steady() && clock_->elapsed_s() > t_next) ++missed_deadlines_;
  WorldSample sample;
  {
    const ScopedTimer timer(backend_s_);
    sample = backend_.Step(plans, t_next);
  }
  for (const WorldCollision& c : sample.collisions) {
    ++collisions_;
    observers_.OnCollision(c);
  }
  return sample;
}

void WorldLink::CheckTime(const WorldSample& sample, double t) {
  if (!steady() && std::abs(sample.t_s - t) > 1e-6)
    throw WorldError(
        fmt::format("{}: the world is at t = {} s, the run at {} s (did something else step it?)",
                    backend_.name(), sample.t_s, t));
  if (steady()) {
    lateness_s_.push_back(clock_->elapsed_s() - t);
    max_lateness_s_ = std::max(max_lateness_s_, lateness_s_.back());
  }
}

RunFrame::RunFrame(Backend& backend, const std::vector<TentativeRobot>& stream, const RunSpec& spec,
                   const std::vector<RunObserver*>& callers)
    : wall_start(std::chrono::steady_clock::now()),
      settings(spec),
      summary(spec, stream),
      observers(callers),
      queues(stream),
      world(backend, observers) {
  observers.Add(&summary);
}

void RunFrame::Start(const Geometry& geometry, bool world_state, bool has_plans,
                     const Network* network, const std::vector<ChainedLink>* links) {
  observers.OnStart({&geometry, settings.spec, world_state, has_plans, network, links});
}

long long RunFrame::Drive(LoopSteps& steps) {
  long long n = 0;
  try {
    WorldSample sample = world.Start();
    for (;; ++n) {
      // Polled right after the world's sample, so that a replay of a session
      // that ended early here ends at the same place (WorldSample::ended_early).
      if (sample.ended_early) {
        EndEarly({*sample.ended_early, 0, nullptr});
        break;
      }
      if (settings.interrupted && *settings.interrupted)
        throw RunInterrupted(static_cast<int>(*settings.interrupted));
      const double t = static_cast<double>(n) * settings.step_s;
      world.CheckTime(sample, t);
      if (steps.Step(t, sample)) {
        result.completed = true;
        break;
      }
      if (n >= settings.last_step) break;
      steps.BeforeWorldStep(t);
      sample = world.Step(steps.plans(), static_cast<double>(n + 1) * settings.step_s);
      if (sample.ended) {
        result.ended_by_world = *sample.ended;
        ++n;  // the world is at t_next
        break;
      }
    }
  } catch (const RunInterrupted& e) {
    if (!settings.record_ended_early) throw;
    EndEarly({fmt::format("interrupted (signal {})", e.signal()), e.signal(), nullptr});
  } catch (const std::exception& e) {
    if (!settings.record_ended_early) throw;
    EndEarly({e.what(), 0, std::current_exception()});
  }
  return n;
}

void RunFrame::EndEarly(EarlyEnd end) {
  end.reason = ValidUtf8(end.reason);
  try {
    world.EndEarly(end.reason);
  } catch (const std::exception& e) {
    // The run is still written; the failure to stop is what the user hears of first.
    if (!end.failure) end.failure = std::current_exception();
    end.reason = ValidUtf8(end.reason + "; then stopping the world failed: " + e.what());
  }
  result.ended_early = std::move(end);
}

RunResult RunFrame::Finish(const std::map<int, RobotRecord>& robots, const SafetyCounts& safety,
                           const nlohmann::json& extra) {
  result.safety_violations = safety.total();
  result.world_collisions = world.collisions();
  result.first_violation = safety.first_violation;
  result.wall_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  result.summary = summary.Json(result, safety, world);
  result.summary.update(extra);
  if (result.legs.empty())  // a run of one junction: one leg per robot
    for (const auto& [id, r] : robots)
      result.legs.push_back(
          {id, r.junction, r.params.lane, r.t_arrival, r.t_enter, r.t_exit, r.t_coord});
  if (result.ended_early) result.summary["ended_early"] = result.ended_early->reason;
  observers.OnFinish(robots, result);
  return result;
}

}  // namespace intman
