#pragma once
// A world added from outside intman, to show what adding one takes: this
// folder and one registry entry (worlds.Add(ReplayWorld(dir))). It plays back
// the trajectories.csv of a recorded run: every robot the run admits is
// reported, step by step, in the states the recording holds for it, until the
// recording has it no more (it left the RoI). A run that admits a robot at a
// time the recording does not have it is refused as a WorldError.
#include <fmt/format.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "run/prepared_run.hpp"
#include "run/world_registry.hpp"
#include "util/input_error.hpp"
#include "world/backend.hpp"

namespace intman::testing {

// The states of a trajectories.csv by (step, robot), step = t / step_s.
using Recording = std::map<std::pair<long long, int>, RobotState>;

inline Recording ReadRecording(const std::filesystem::path& file, double step_s) {
  std::ifstream in(file);
  std::string line;
  if (!std::getline(in, line) || line.rfind("t,robot,lane,x,v", 0) != 0)
    throw InputError(file.string() + ": not a trajectories.csv");
  Recording recording;
  while (std::getline(in, line)) {
    std::stringstream row(line);
    std::string t, robot, lane, x, v;
    std::getline(row, t, ',');
    std::getline(row, robot, ',');
    std::getline(row, lane, ',');
    std::getline(row, x, ',');
    std::getline(row, v, ',');
    recording[{std::llround(std::stod(t) / step_s), std::stoi(robot)}] = {std::stod(x),
                                                                          std::stod(v)};
  }
  return recording;
}

class ReplayBackend final : public Backend {
 public:
  ReplayBackend(std::shared_ptr<const Recording> recording, double step_s)
      : recording_(std::move(recording)), step_s_(step_s) {}
  std::string name() const override { return "replay"; }
  WorldSample Start(const RunClock&) override { return Sample(); }
  RobotReport Admit(const RobotParams& params, RobotState, const std::vector<RouteLeg>&) override {
    const auto it = recording_->find({step_, params.id});
    if (it == recording_->end())
      throw WorldError(fmt::format("replay: robot {} at t = {} s is not in the recording",
                                   params.id, static_cast<double>(step_) * step_s_));
    robots_.emplace_back(params.id, params.lane);
    return {params.id, params.lane, it->second, std::nullopt};
  }
  WorldSample Step(const PlanTable&, double) override {
    ++step_;
    std::erase_if(robots_, [&](const auto& r) { return !recording_->count({step_, r.first}); });
    return Sample();
  }

 private:
  WorldSample Sample() const {
    WorldSample s;
    s.t_s = static_cast<double>(step_) * step_s_;
    for (const auto& [id, lane] : robots_)
      s.robots.push_back({id, lane, recording_->at({step_, id}), std::nullopt});
    return s;
  }
  std::shared_ptr<const Recording> recording_;
  double step_s_;
  long long step_ = 0;
  std::vector<std::pair<int, int>> robots_;  // id, lane, in admission order
};

// The world of one run: the recording of its policy and seed.
class Replay final : public World {
 public:
  explicit Replay(std::filesystem::path file) : file_(std::move(file)) {}
  std::unique_ptr<Backend> Start(const PreparedRun& run, const WorldContext&) const override {
    const double step_s = run.spec.sim_step_s;
    return std::make_unique<ReplayBackend>(
        std::make_shared<const Recording>(ReadRecording(file_, step_s)), step_s);
  }

 private:
  std::filesystem::path file_;
};

// The recording of a run of policy P with seed S is DIR/P-S/trajectories.csv.
inline std::filesystem::path RecordingOf(const std::filesystem::path& dir,
                                         const ScenarioConfig& sc) {
  return dir / fmt::format("{}-{}", sc.policy, sc.seed) / "trajectories.csv";
}

inline WorldEntry ReplayWorld(std::filesystem::path dir) {
  WorldEntry e;
  e.name = "replay";
  e.description = "plays back recorded trajectories.csv files (a test world)";
  e.batch = true;
  e.prepare = [dir = std::move(dir)](const RunConfig&, ScenarioConfig& sc) {
    const std::filesystem::path file = RecordingOf(dir, sc);
    if (!std::filesystem::is_regular_file(file))
      throw InputError(file.string() + ": no recording of policy " + sc.policy);
    return std::make_unique<Replay>(file);
  };
  return e;
}

}  // namespace intman::testing
