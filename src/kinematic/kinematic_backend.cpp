#include "kinematic/kinematic_backend.hpp"

#include <cmath>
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

// One junction's world (`geometry`: a robot leaves at the end of its first
// leg, its lane path params.lane) or a network's (`network` and its links: a
// robot follows its route leg by leg).
class KinematicBackend final : public Backend {
 public:
  KinematicBackend(const Geometry& geometry, double step_s) : single_(&geometry), dt_(step_s) {
    CheckStep();
  }
  KinematicBackend(const Network& network, std::vector<LegLink> links, double step_s)
      : network_(&network), dt_(step_s) {
    CheckStep();
    for (const LegLink& l : links)
      if (!Has(l.from) || !Has(l.to))
        throw std::invalid_argument("kinematic backend: a link from " + l.from.junction +
                                    " lane path " + std::to_string(l.from.lane) +
                                    " names a lane path the network lacks");
    try {
      links_ = LegLinks(links);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(std::string("kinematic backend: ") + e.what());
    }
  }
  std::string name() const override { return "kinematic"; }

  WorldSample Start(const RunClock&) override { return Sample(); }

  RobotReport Admit(const RobotParams& params, RobotState state,
                    const std::vector<RouteLeg>& route) override {
    std::vector<RouteLeg> legs = route;
    if (single_) legs = {{route.empty() ? std::string() : route.front().junction, params.lane}};
    CheckRoute(params.id, legs);
    robots_.push_back({params, {-Lane(legs.front()).approach_length_m, state.v}, legs, 0});
    return Report(robots_.back());
  }

  WorldSample Step(const PlanTable& plans, double) override {
    const double t = static_cast<double>(steps_) * dt_;
    for (Robot& r : robots_) {
      const Trajectory* plan = plans.Find(r.params.id);
      if (plan == nullptr) throw std::logic_error("kinematic backend: robot without a plan");
      Integrate(r.state, *plan, t, dt_);
      // On to the next leg where its region ends (docs/design.md §18.2).
      links_.Advance(r.route, r.leg, r.state.x);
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
  void CheckStep() const {
    if (!(dt_ > 0)) throw std::invalid_argument("kinematic backend: step must be positive");
  }
  void CheckRoute(int id, const std::vector<RouteLeg>& legs) const {
    if (legs.empty() || !Has(legs.front()))
      throw std::invalid_argument("kinematic backend: robot " + std::to_string(id) +
                                  " needs a route through the network's lane paths");
    try {
      links_.CheckRoute(id, legs);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(std::string("kinematic backend: ") + e.what());
    }
  }
  bool Has(const RouteLeg& leg) const {
    if (single_) return single_->has_lane(leg.lane);
    const SumoIntersection* j = network_->Find(leg.junction);
    return j != nullptr && j->geometry.has_lane(leg.lane);
  }
  const LaneGeometry& Lane(const RouteLeg& leg) const {
    return single_ ? single_->lane(leg.lane)
                   : network_->Find(leg.junction)->geometry.lane(leg.lane);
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

  const Geometry* single_ = nullptr;
  const Network* network_ = nullptr;
  LegLinks links_;
  double dt_;
  long long steps_ = 0;
  std::vector<Robot> robots_;
};

}  // namespace

std::unique_ptr<Backend> MakeKinematicNetworkBackend(const Network& network,
                                                     std::vector<LegLink> links, double step_s) {
  return std::make_unique<KinematicBackend>(network, std::move(links), step_s);
}

std::unique_ptr<Backend> MakeKinematicBackend(const Geometry& geometry, double step_s) {
  return std::make_unique<KinematicBackend>(geometry, step_s);
}

}  // namespace intman
