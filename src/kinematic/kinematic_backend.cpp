#include "kinematic/kinematic_backend.hpp"

#include <cmath>
#include <map>
#include <stdexcept>
#include <string>
#include <utility>

namespace intman {
namespace {

// Integrates a robot's state over one step of dt with the plan's acceleration.
void Integrate(RobotState& s, const Trajectory& plan, double t, double dt) {
  const double u = plan.AccelAt(t);
  s.x += s.v * dt + 0.5 * u * dt * dt;
  s.v += u * dt;
}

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
      Integrate(r.state, *plan, t, dt_);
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

class KinematicNetworkBackend final : public Backend {
 public:
  KinematicNetworkBackend(const Network& network, std::vector<KinematicLink> links, double step_s)
      : network_(network), dt_(step_s) {
    if (!(dt_ > 0)) throw std::invalid_argument("kinematic backend: step must be positive");
    for (KinematicLink& l : links) {
      if (!Has(l.from) || !Has(l.to))
        throw std::invalid_argument("kinematic backend: a link from " + l.from.junction +
                                    " lane path " + std::to_string(l.from.lane) +
                                    " names a lane path the network lacks");
      const RouteLeg from = l.from;
      if (!links_.emplace(Key(from), std::move(l)).second)
        throw std::invalid_argument("kinematic backend: two links out of " + from.junction +
                                    " lane path " + std::to_string(from.lane));
    }
  }
  std::string name() const override { return "kinematic"; }

  WorldSample Start(const RunClock&) override { return Sample(); }

  RobotReport Admit(const RobotParams& params, RobotState state,
                    const std::vector<RouteLeg>& route) override {
    if (route.empty() || !Has(route.front()))
      throw std::invalid_argument("kinematic backend: robot " + std::to_string(params.id) +
                                  " needs a route through the network's lane paths");
    for (size_t i = 0; i + 1 < route.size(); ++i) {
      const auto link = links_.find(Key(route[i]));
      if (link == links_.end() || !(link->second.to == route[i + 1]))
        throw std::invalid_argument("kinematic backend: legs " + std::to_string(i) + " and " +
                                    std::to_string(i + 1) + " of robot " +
                                    std::to_string(params.id) + "'s route are not linked");
    }
    Robot r{params, {-Lane(route.front()).approach_length_m, state.v}, route, 0};
    robots_.push_back(std::move(r));
    return Report(robots_.back());
  }

  WorldSample Step(const PlanTable& plans, double) override {
    const double t = static_cast<double>(steps_) * dt_;
    for (Robot& r : robots_) {
      const Trajectory* plan = plans.Find(r.params.id);
      if (plan == nullptr) throw std::logic_error("kinematic backend: robot without a plan");
      Integrate(r.state, *plan, t, dt_);
      // On to the next leg where its region ends (docs/design.md §18.2).
      while (r.leg + 1 < r.route.size()) {
        const KinematicLink& link = links_.at(Key(r.route[r.leg]));
        if (r.state.x < link.split_m) break;
        r.state.x -= link.offset_m;
        ++r.leg;
      }
    }
    ++steps_;
    std::erase_if(robots_, [&](const Robot& r) {
      if (r.leg + 1 < r.route.size()) return false;
      const LaneGeometry& lane = Lane(r.route[r.leg]);
      return r.state.x >= lane.intersection_length_m + lane.exit_length_m;
    });
    return Sample();
  }

 private:
  struct Robot {
    RobotParams params;
    RobotState state;  // in its current leg's junction's coordinate
    std::vector<RouteLeg> route;
    size_t leg = 0;
  };
  static std::pair<std::string, int> Key(const RouteLeg& leg) { return {leg.junction, leg.lane}; }
  bool Has(const RouteLeg& leg) const {
    const SumoIntersection* j = network_.Find(leg.junction);
    return j != nullptr && j->geometry.has_lane(leg.lane);
  }
  const LaneGeometry& Lane(const RouteLeg& leg) const {
    return network_.Find(leg.junction)->geometry.lane(leg.lane);
  }
  static RobotReport Report(const Robot& r) {
    const RouteLeg& leg = r.route[r.leg];
    return {r.params.id, leg.lane, r.state, std::nullopt, leg.junction, std::nullopt};
  }
  WorldSample Sample() const {
    WorldSample out;
    out.t_s = static_cast<double>(steps_) * dt_;
    out.robots.reserve(robots_.size());
    for (const Robot& r : robots_) out.robots.push_back(Report(r));
    return out;
  }

  const Network& network_;
  std::map<std::pair<std::string, int>, KinematicLink> links_;
  double dt_;
  long long steps_ = 0;
  std::vector<Robot> robots_;
};

}  // namespace

std::unique_ptr<Backend> MakeKinematicNetworkBackend(const Network& network,
                                                     std::vector<KinematicLink> links,
                                                     double step_s) {
  return std::make_unique<KinematicNetworkBackend>(network, std::move(links), step_s);
}

std::unique_ptr<Backend> MakeKinematicBackend(const Geometry& geometry, double step_s) {
  return std::make_unique<KinematicBackend>(geometry, step_s);
}

}  // namespace intman
