#include <cmath>
#include <stdexcept>

#include "kinematic/kinematic_backend.hpp"

namespace intman {
namespace {

class KinematicBackend final : public Backend {
 public:
  KinematicBackend(const Geometry& geometry, double step_s) : geometry_(geometry), dt_(step_s) {
    if (!(dt_ > 0)) throw std::invalid_argument("kinematic backend: step must be positive");
  }
  std::string name() const override { return "kinematic"; }

  WorldSample Start(const RunClock&) override { return Sample(); }

  // One junction's world: a robot leaves the RoI at the end of its first leg.
  RobotReport Admit(const RobotParams& params, RobotState state,
                    const std::vector<RouteLeg>& route) override {
    const auto& lane = geometry_.lane(params.lane);
    robots_.push_back({params,
                       {-lane.approach_length_m, state.v},
                       lane.intersection_length_m + lane.exit_length_m,
                       route.empty() ? std::string() : route.front().junction});
    return Report(robots_.back());
  }

  WorldSample Step(const PlanTable& plans, double) override {
    const double t = static_cast<double>(steps_) * dt_;
    for (auto& r : robots_) {
      const Trajectory* plan = plans.Find(r.params.id);
      if (plan == nullptr) throw std::logic_error("kinematic backend: robot without a plan");
      const double u = plan->AccelAt(t);
      r.state.x += r.state.v * dt_ + 0.5 * u * dt_ * dt_;
      r.state.v += u * dt_;
    }
    ++steps_;
    std::erase_if(robots_, [](const Robot& r) { return r.state.x >= r.roi_end_m; });
    return Sample();
  }

 private:
  struct Robot {
    RobotParams params;
    RobotState state;
    double roi_end_m;  // w + e: the front leaves the RoI here
    std::string junction;
  };
  static RobotReport Report(const Robot& r) {
    return {r.params.id, r.params.lane, r.state, std::nullopt, r.junction, std::nullopt};
  }
  WorldSample Sample() const {
    WorldSample out;
    out.t_s = static_cast<double>(steps_) * dt_;
    out.robots.reserve(robots_.size());
    for (const auto& r : robots_) out.robots.push_back(Report(r));
    return out;
  }

  const Geometry& geometry_;
  double dt_;
  long long steps_ = 0;
  std::vector<Robot> robots_;
};

}  // namespace

std::unique_ptr<Backend> MakeKinematicBackend(const Geometry& geometry, double step_s) {
  return std::make_unique<KinematicBackend>(geometry, step_s);
}

}  // namespace intman
