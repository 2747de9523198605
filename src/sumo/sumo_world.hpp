#pragma once
// The SUMO backend's logic, written once for both of SUMO's C++ client APIs:
// libsumo (in-process) and libtraci (TraCI over a socket) have the same
// classes and functions in different namespaces, and their headers cannot
// both be included in one translation unit. sumo_backend_libsumo.cpp and
// sumo_backend_traci.cpp each include their API and instantiate SumoWorld
// with it. Internal to src/sumo; include only after a libsumo/libtraci
// header.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <map>
#include <memory>
#include <set>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "network/lane_path_shape.hpp"
#include "network/network.hpp"
#include "sumo/sumo_backend.hpp"
#include "sumo/sumo_messages.hpp"
#include "util/input_error.hpp"

namespace intman::sumo_detail {

// Shortest text that SUMO parses back to the same double (departPos and
// departSpeed of Vehicle.add are strings).
inline std::string Exact(double v) { return fmt::format("{}", v == 0.0 ? 0.0 : v); }

inline std::string EdgeOfLane(const std::string& lane_id) {
  const auto cut = lane_id.rfind('_');
  return cut == std::string::npos ? lane_id : lane_id.substr(0, cut);
}
inline int IndexOfLane(const std::string& lane_id) {
  const auto cut = lane_id.rfind('_');
  return cut == std::string::npos ? 0 : std::stoi(lane_id.substr(cut + 1));
}

// (fmt, not "r" + to_string: GCC 12 warns falsely on the latter with -Wrestrict.)
inline std::string VehicleId(int robot) { return fmt::format("r{}", robot); }
inline int RobotOfVehicle(const std::string& vehicle) {
  if (vehicle.size() < 2 || vehicle[0] != 'r') return 0;
  try {
    return std::stoi(vehicle.substr(1));
  } catch (const std::exception&) {
    return 0;
  }
}

// The robot a SUMO message names ("... vehicle 'r7' ..."), or 0.
inline int RobotNamedIn(std::string_view text) {
  for (size_t p = text.find("'r"); p != std::string_view::npos; p = text.find("'r", p + 1)) {
    const size_t end = text.find('\'', p + 1);
    if (end == std::string_view::npos) break;
    const int robot = RobotOfVehicle(std::string(text.substr(p + 1, end - p - 1)));
    if (robot > 0 && fmt::format("r{}", robot) == text.substr(p + 1, end - p - 1)) return robot;
  }
  return 0;
}

// Api: a struct naming libsumo's or libtraci's classes (Simulation, Vehicle,
// VehicleType, Route, Lane).
template <class Api>
class SumoWorld final : public Backend {
 public:
  // `start` starts or connects to SUMO; `close` ends it.
  SumoWorld(Network network, const SumoBackendOptions& options, std::string name)
      : network_(std::move(network)),
        options_(options),
        name_(std::move(name)),
        dt_(options.step_s),
        links_(options.links) {}

  ~SumoWorld() override { Shutdown(); }

  // Called once SUMO runs: checks the contract and defines routes.
  void Setup() {
    running_ = true;
    Call(0, [&] { SetupRoutes(); });
  }

  std::string name() const override { return name_; }
  bool reports_world_state() const override { return true; }

  WorldSample Start(const RunClock&) override {
    WorldSample out;
    out.t_s = Now();
    return out;
  }

  // A robot of one leg takes its lane's route; one of several legs, the
  // route of its edges (RouteEdges), added once per distinct edge list.
  RobotReport Admit(const RobotParams& params, RobotState state,
                    const std::vector<RouteLeg>& route) override {
    // No junction named (a stream drawn on a bare geometry): the first one's.
    const std::string junction = route.empty() || route.front().junction.empty()
                                     ? network_.junctions.front().junction_id
                                     : route.front().junction;
    auto it = lanes_.find({junction, params.lane});
    if (it == lanes_.end())
      throw std::logic_error(fmt::format("SUMO backend: robot {} on unknown lane {} of '{}'",
                                         params.id, params.lane, junction));
    const LaneInfo& lane = it->second;
    const std::string type = Call(params.id, [&] { return VehicleTypeFor(params, *lane.path); });
    std::string sumo_route = lane.route;
    std::vector<RouteLeg> legs{{junction, params.lane}};
    if (route.size() > 1) {
      sumo_route = Call(params.id, [&] { return RouteOf(route); });
      legs = route;
    }
    pending_.push_back({params, state, type, &lane, std::move(sumo_route), std::move(legs)});
    // sumo-native: SUMO inserts it when its own rules allow, and a later
    // sample brings it as an arrival; this report is where it is asked to go.
    // In SUMO from the end of the step on: until then where SUMO will put it,
    // at the RoI entry (in the path's own coordinate, x - a).
    RobotReport rep;
    rep.id = params.id;
    rep.lane = params.lane;
    rep.state = state;
    rep.pose = lane.shape->PoseAt(state.x - lane.zone_entry_offset_m, params.length_m);
    rep.junction = junction;
    return rep;
  }

  WorldSample Step(const PlanTable& plans, double) override {
    const double t = Now();
    auto plan_of = [&](int robot) -> const Trajectory& {
      const Trajectory* plan = plans.Find(robot);
      if (plan == nullptr)
        throw std::logic_error(fmt::format("SUMO backend: robot {} without a plan", robot));
      return *plan;
    };
    if (options_.native) return StepNative();
    // v(t+dt) = v(t) + u dt, imposed at the end of this step (v(t) as last read).
    for (size_t i = 0; i < in_world_.size(); ++i) {
      const InWorld& r = in_world_[i];
      const double u = plan_of(r.params.id).AccelAt(t);
      const double v_next = std::max(0.0, last_[i].state.v + u * dt_);
      Call(r.params.id, [&] { Api::Vehicle::setSpeed(r.vehicle, v_next); });
    }
    // Robots admitted at t: SUMO inserts at the end of the step without moving
    // them in it, so they go in at the state their plan has at t + dt.
    std::vector<InWorld> inserting;
    for (const Pending& r : pending_) {
      const LaneInfo& lane = *r.lane;
      const Trajectory& plan = plan_of(r.params.id);
      const double u = plan.AccelAt(t);
      const double x1 = r.state.x + r.state.v * dt_ + 0.5 * u * dt_ * dt_;
      const double v1 = std::max(0.0, r.state.v + u * dt_);
      const double depart_pos = x1 + lane.approach_length_m;
      Call(r.params.id, [&] {
        Api::Vehicle::add(VehicleId(r.params.id), r.route, r.type, "now",
                          std::to_string(lane.lane_index), Exact(depart_pos), Exact(v1));
      });
      inserting.push_back({r.params, x1, VehicleId(r.params.id), r.legs});
    }
    pending_.clear();

    WorldSample out;
    const std::set<std::string> departed = StepSumo(out);
    for (const InWorld& r : inserting) {
      const std::string id = VehicleId(r.params.id);
      if (!departed.count(id))
        throw WorldError(Describe(
            t, r.params.id,
            fmt::format("refused to insert the robot although (6) admits it; SUMO's insertion "
                        "check must be more lenient than (6) (vehicle type '{}')",
                        Call(r.params.id, [&] { return Api::Vehicle::getTypeID(id); }))));
      // No SUMO safety, acceleration or right-of-way limits, no lane changes:
      // the controller alone decides, and the checker verifies.
      Call(r.params.id, [&] {
        Api::Vehicle::setSpeedMode(id, 32);
        Api::Vehicle::setLaneChangeMode(id, 0);
      });
      in_world_.push_back(r);
    }
    ReadAfterStep(out);
    return out;
  }

  // sumo-native: SUMO moves the robots by its own rules and inserts each
  // asked-for robot when its insertion check allows.
  WorldSample StepNative() {
    for (const Pending& r : pending_) {
      const LaneInfo& lane = *r.lane;
      const std::string id = VehicleId(r.params.id);
      Call(r.params.id, [&] {
        Api::Vehicle::add(id, r.route, r.type, "now", std::to_string(lane.lane_index),
                          Exact(r.state.x + lane.approach_length_m), Exact(r.state.v));
        Api::Vehicle::setLaneChangeMode(id, 0);  // one lane path per route
      });
      waiting_.push_back({r.params, r.state.x, id, r.legs});
    }
    pending_.clear();
    WorldSample out;
    const std::set<std::string> departed = StepSumo(out);
    std::map<int, RobotParams> inserted;
    std::erase_if(waiting_, [&](const InWorld& r) {
      if (!departed.count(r.vehicle)) return false;
      in_world_.push_back(r);
      inserted[r.params.id] = r.params;
      return true;
    });
    ReadAfterStep(out);
    for (const RobotReport& rep : out.robots)
      if (const auto it = inserted.find(rep.id); it != inserted.end())
        out.arrivals.push_back({it->second, rep.state});
    return out;
  }

  // One SUMO step: the sample's time, and the vehicles SUMO inserted in it.
  // Errors of the step itself name the step's start time.
  std::set<std::string> StepSumo(WorldSample& out) {
    out.t_s = Call(0, [&] {
      Api::Simulation::step();
      return Api::Simulation::getTime() - t0_;
    });
    ++steps_;
    std::set<std::string> departed;
    Call(0, [&] {
      for (const auto& id : Api::Simulation::getDepartedIDList()) departed.insert(id);
    });
    return departed;
  }

  // The end of a step: robots that left, SUMO's collisions, and every robot's
  // state, read once (SUMO's state changes only in a step).
  void ReadAfterStep(WorldSample& out) {
    // SUMO lets a vehicle arrive within POSITION_EPS (0.1 m) of its route's
    // end; that robot has left the RoI.
    std::set<std::string> arrived;
    Call(0, [&] {
      for (const auto& id : Api::Simulation::getArrivedIDList()) arrived.insert(id);
      for (const auto& c : Api::Simulation::getCollisions())
        out.collisions.push_back(
            {Now(), RobotOfVehicle(c.collider), RobotOfVehicle(c.victim), c.type, c.lane});
    });
    std::erase_if(in_world_, [&](const InWorld& r) { return arrived.count(r.vehicle); });

    // SUMO's state changes only in a step: read it once, here.
    last_.clear();
    last_.reserve(in_world_.size());
    for (InWorld& r : in_world_) {
      RobotReport rep;
      rep.id = r.params.id;
      Call(r.params.id, [&] {
        // SUMO's odometer runs along the whole route; on to the leg whose
        // region the robot has reached (docs/design.md §18.2).
        double x = r.depart_x + Api::Vehicle::getDistance(r.vehicle) - r.leg_origin_m;
        r.leg_origin_m += links_.Advance(r.legs, r.leg, x);
        rep.state.x = x;
        rep.lane = r.legs[r.leg].lane;
        rep.junction = r.legs[r.leg].junction;
        rep.state.v = Api::Vehicle::getSpeed(r.vehicle);
        const auto p = Api::Vehicle::getPosition(r.vehicle);
        rep.pose = PlanePose{p.x, p.y, Api::Vehicle::getAngle(r.vehicle)};
      });
      last_.push_back(rep);
    }
    out.robots = last_;
  }

  void Shutdown() override {
    if (!running_) return;
    running_ = false;
    try {
      Api::Simulation::close();
    } catch (const std::exception&) {
      // SUMO already gone (e.g. the user closed sumo-gui): nothing to release.
    }
    if (on_close_) on_close_();
  }

  void set_on_close(std::function<void()> f) { on_close_ = std::move(f); }

 private:
  // Runs SUMO calls made for `robot` (0: for none in particular) at the
  // current time. Whatever SUMO throws (libsumo::TraCIException, an error of
  // its own passed on, a lost TraCI connection) becomes one WorldError line
  // naming the time and the robot, e.g. "SUMO: t = 12.0 s, robot 7: ...".
  // The run's time of the current step [s].
  double Now() const { return static_cast<double>(steps_) * dt_; }

  template <class F>
  decltype(auto) Call(int robot, F&& f) const {
    try {
      return f();
    } catch (const WorldError&) {
      throw;
    } catch (const InputError&) {
      throw;
    } catch (const std::exception& e) {
      throw WorldError(Describe(Now(), robot, e.what()));
    }
  }

  // "SUMO: t = 12.0 s, robot 7: WHAT" (the robot taken from WHAT when the
  // call was for none), on one line; t with the decimals of the step.
  std::string Describe(double t, int robot, std::string_view what) const {
    const std::string text = OneLine(what);
    if (robot == 0) robot = RobotNamedIn(text);
    int decimals = 1;
    while (decimals < 6 && std::abs(dt_ * std::pow(10.0, decimals) -
                                    std::round(dt_ * std::pow(10.0, decimals))) > 1e-6)
      ++decimals;
    const std::string who = robot > 0 ? fmt::format(", robot {}", robot) : std::string();
    return fmt::format("SUMO: t = {:.{}f} s{}: {}", t, decimals, who,
                       text.empty() ? std::string("(no message)") : text);
  }

  // Setup's work: the contract checks, one route per lane of every junction
  // (named by the lane alone on a network of one junction, as always).
  void SetupRoutes() {
    const double sumo_dt = Api::Simulation::getDeltaT();
    if (std::abs(sumo_dt - dt_) > 1e-9)
      throw InputError(fmt::format("SUMO: step length is {} s, the run needs {} s", sumo_dt, dt_));
    const std::string ballistic = Api::Simulation::getOption("step-method.ballistic");
    if (ballistic != "true" && ballistic != "1")
      throw InputError(
          "SUMO: the run needs --step-method.ballistic true (setSpeed is exact only "
          "with the ballistic update)");
    t0_ = Api::Simulation::getTime();
    const bool one_junction = network_.junctions.size() == 1;
    for (const SumoIntersection& net : network_.junctions)
      for (const SumoLanePath& path : net.paths) {
        const std::string route = one_junction
                                      ? fmt::format("intman_lane{}", path.id)
                                      : fmt::format("intman_{}_lane{}", net.junction_id, path.id);
        Api::Route::add(route, {EdgeOfLane(path.incoming_lane), EdgeOfLane(path.outgoing_lane)});
        LaneInfo info;
        info.path = &path;
        info.route = route;
        info.lane_index = IndexOfLane(path.incoming_lane);
        // The controller's x = 0 may sit before the junction (padded conflict
        // zone); its approach length is the distance from the lane's start.
        info.approach_length_m = net.geometry.lane(path.id).approach_length_m;
        info.zone_entry_offset_m = net.geometry.lane(path.id).zone_entry_offset_m;
        info.shape = std::make_shared<const LanePathShape>(path);
        lanes_[{net.junction_id, path.id}] = info;
      }
  }

  // The SUMO route of a robot of several legs: its edges (RouteEdges), added
  // the first time a robot takes them.
  std::string RouteOf(const std::vector<RouteLeg>& legs) {
    std::vector<std::string> edges;
    try {
      edges = RouteEdges(network_, legs);
    } catch (const std::exception& e) {
      throw std::logic_error(fmt::format("SUMO backend: {}", e.what()));
    }
    auto [it, added] = routes_.try_emplace(edges, fmt::format("intman_route{}", routes_.size()));
    if (added) Api::Route::add(it->second, edges);
    return it->second;
  }

  struct LaneInfo {
    const SumoLanePath* path = nullptr;
    std::string route;
    int lane_index = 0;
    double approach_length_m = 0.0;              // the controller's d: route position = x + d [m]
    double zone_entry_offset_m = 0.0;            // a: the controller's x minus the path's [m]
    std::shared_ptr<const LanePathShape> shape;  // the path in the plane
  };
  struct Pending {
    RobotParams params;
    RobotState state;
    std::string type;
    const LaneInfo* lane = nullptr;  // its first leg's
    std::string route;               // its SUMO route id
    std::vector<RouteLeg> legs;      // its route (one leg: the first leg's junction)
  };
  struct InWorld {
    RobotParams params;
    double depart_x = 0.0;  // first leg's coordinate where SUMO inserted it [m]
    std::string vehicle;    // its SUMO vehicle id
    std::vector<RouteLeg> legs;
    size_t leg = 0;             // the leg it is reported on
    double leg_origin_m = 0.0;  // that leg's x = 0 in the first leg's coordinate [m]
  };

  // One SUMO vehicle type per robot class. Length, width and speed bound are
  // the robot's. The Krauss parameters only shape SUMO's insertion check
  // (speed mode 32 switches SUMO's own control off after insertion): no gap,
  // a vanishing headway and a deceleration far above |umin| make that check
  // strictly more lenient than (6), so SUMO inserts every robot that (6)
  // admits. The headway is tiny but not 0: where SUMO's safe speed refuses a
  // gap (it first takes 1 mm off every gap), --emergency-insert still inserts
  // when 0.5 v^2 / emergencyDecel <= v (tau + 0.5 v / decel), a tie at tau = 0
  // that rounding decided against a robot at 0.5 mm behind a standing leader
  // (Sim-2, fcfs, 0.14 robots/lane/s, seed 83, t = 320.9 s).
  std::string VehicleTypeFor(const RobotParams& p, const SumoLanePath& path) {
    const double width = options_.robot_width_m > 0 ? options_.robot_width_m : path.width_m;
    if (options_.native) return NativeVehicleTypeFor(p, width);
    const std::string key = fmt::format("intman_robot_L{}_W{}_v{}_a{}_b{}", p.length_m, width,
                                        p.vmax_mps, p.umax_mps2, -p.umin_mps2);
    if (types_.insert(key).second) {
      Api::VehicleType::copy("DEFAULT_VEHTYPE", key);
      Api::VehicleType::setLength(key, p.length_m);
      Api::VehicleType::setWidth(key, width);
      Api::VehicleType::setMinGap(key, 0.0);
      Api::VehicleType::setMaxSpeed(key, p.vmax_mps);
      Api::VehicleType::setSpeedFactor(key, 1.0);
      Api::VehicleType::setSpeedDeviation(key, 0.0);
      Api::VehicleType::setAccel(key, p.umax_mps2);
      Api::VehicleType::setDecel(key, kInsertionDecel);
      Api::VehicleType::setEmergencyDecel(key, kInsertionDecel);
      Api::VehicleType::setApparentDecel(key, kInsertionDecel);
      Api::VehicleType::setTau(key, kInsertionHeadway);
      Api::VehicleType::setImperfection(key, 0.0);
    }
    return key;
  }
  static constexpr double kInsertionDecel = 1000.0;  // [m/s^2], see VehicleTypeFor
  static constexpr double kInsertionHeadway = 1e-9;  // [s], see VehicleTypeFor

  // sumo-native: a type that SUMO's own model keeps safe (SumoNativeVehicles).
  std::string NativeVehicleTypeFor(const RobotParams& p, double width) {
    const SumoNativeVehicles& n = *options_.native;
    const double tau = std::max(n.tau_s, dt_);
    const std::string key =
        fmt::format("sumo_native_L{}_W{}_v{}_a{}_b{}_tau{}_gap{}", p.length_m, width, p.vmax_mps,
                    p.umax_mps2, -p.umin_mps2, tau, n.min_gap_m);
    if (types_.insert(key).second) {
      Api::VehicleType::copy("DEFAULT_VEHTYPE", key);
      Api::VehicleType::setLength(key, p.length_m);
      Api::VehicleType::setWidth(key, width);
      Api::VehicleType::setMinGap(key, n.min_gap_m);
      Api::VehicleType::setMaxSpeed(key, p.vmax_mps);
      Api::VehicleType::setSpeedFactor(key, 1.0);
      Api::VehicleType::setSpeedDeviation(key, 0.0);
      Api::VehicleType::setAccel(key, p.umax_mps2);
      Api::VehicleType::setDecel(key, -p.umin_mps2);
      Api::VehicleType::setEmergencyDecel(key, -p.umin_mps2);
      Api::VehicleType::setApparentDecel(key, -p.umin_mps2);
      Api::VehicleType::setTau(key, tau);
      Api::VehicleType::setImperfection(key, 0.0);
    }
    return key;
  }

  const Network network_;  // its own copy: lanes_ points into it
  SumoBackendOptions options_;
  std::string name_;
  double dt_;
  LegLinks links_;
  double t0_ = 0.0;
  long long steps_ = 0;
  bool running_ = false;
  std::map<std::pair<std::string, int>, LaneInfo> lanes_;   // by (junction, lane)
  std::map<std::vector<std::string>, std::string> routes_;  // of several legs, by edges
  std::set<std::string> types_;
  std::vector<Pending> pending_;
  std::vector<InWorld> waiting_;  // sumo-native: added, not yet inserted by SUMO
  std::vector<InWorld> in_world_;
  // What the last step read from SUMO, one per in_world_.
  std::vector<RobotReport> last_;
  std::function<void()> on_close_;
};

}  // namespace intman::sumo_detail
