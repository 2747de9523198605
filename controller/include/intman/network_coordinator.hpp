#pragma once
// Coordination across a network of junctions (docs/design.md §18.2, §18.3): each
// junction's IntersectionController runs the paper's framework for the robots
// in its region; this class hands a robot from one junction to the next where
// their regions meet on a link (N3), keeps the motion that a junction's robots
// plan against for a leader that has gone on up to date (N2), and runs the
// junctions' coordinations at their shared instants, the next junction of a
// link first where it can; each junction at its own instants offset + kT_c
// (ControllerConfig::coordination_offset_s), in phase by default. The plans a robot goes on with
// keep (9) at the next junction's stop line and reach the split in time (N1: OnwardLink, set here
// from the links); a junction that cannot take a robot makes it wait before the junction behind
// (N4's spill-back).
//
// It knows nothing of the world: a run loop admits robots at the network's
// boundary, calls HandOver and Coordinate each sample, and
// makes each robot follow PlanOf(id) in its current junction's coordinate.
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "intman/coordination_state.hpp"
#include "intman/intersection_controller.hpp"
#include "intman/robot.hpp"
#include "intman/trajectory.hpp"

namespace intman {

// A link: lane path `from_lane` of junction `from_junction` goes on as lane
// path `to_lane` of `to_junction`. In the padded coordinates of
// docs/design.md §2.3, a point of the link is x_to = x_from − offset_m (Δ),
// and the regions meet at x_from = split_m (w + L of the longest robot).
struct NetworkLink {
  int from_junction = 0;  // index into the coordinator's junctions
  int from_lane = 0;
  int to_junction = 0;
  int to_lane = 0;
  double offset_m = 0.0;  // Δ = w_J + e_J − a_K [m]
  double split_m = 0.0;   // [m], in from_junction's coordinate
};

// One junction a robot's route crosses (by its index in the coordinator), on
// one of its lane paths. (The run's RouteLeg, network/network.hpp, names the
// junction by its SUMO id.)
struct JunctionPath {
  int junction = 0;
  int lane = 0;
};

class NetworkCoordinator {
 public:
  // The junctions' controllers (not owned; they must share T_c and the plan
  // step, and outlive this; each may have its own coordination offset) and
  // the links between them. Throws
  // std::invalid_argument for a link naming an unknown junction or lane, a
  // link back to its own junction, two links out of one lane path or into
  // one, a split outside (w, Δ], or controllers with different T_c or h.
  NetworkCoordinator(std::vector<IntersectionController*> junctions,
                     std::vector<NetworkLink> links);

  // A robot enters the network at t in `state` (its first junction's
  // coordinate) on `route`; params.lane is ignored (each leg names its lane).
  // Throws std::invalid_argument for a route whose consecutive legs are not
  // linked, that starts on a lane path a link leads onto, crosses a junction
  // twice, or ends on a lane path that goes on.
  void Admit(RobotParams params, std::vector<JunctionPath> route, double t_tentative, double t,
             RobotState state);

  // Hands every robot whose plan has reached its junction's split by t to
  // the next junction (N3), at the instant its plan reaches it. Returns them.
  std::vector<int> HandOver(double t);

  // Every coordinated phase due by t, in time order: at each instant
  // (HandOver there first), every junction whose instant it is, the next
  // junction of a link before the one behind it where the links allow (so
  // that the robots behind plan against the new plans). Their stats, by
  // instant and within one by junction index.
  std::vector<CoordinationStats> Coordinate(double t);
  // The earliest coordination instant of any junction not computed yet [s].
  double NextCoordinationInstant() const;

  int num_junctions() const { return static_cast<int>(junctions_.size()); }
  const IntersectionController& junction(int j) const { return *junctions_.at(j); }
  // The order in which Coordinate runs the junctions.
  const std::vector<int>& coordination_order() const { return order_; }

  // A robot's route, the leg it is on, and its record there.
  const std::vector<JunctionPath>& route(int id) const { return travels_.at(id).route; }
  int current_leg(int id) const { return static_cast<int>(travels_.at(id).leg); }
  const RobotRecord& record(int id) const;
  // The plan a robot follows, in its current junction's coordinate.
  const Trajectory& PlanOf(int id) const { return record(id).plan; }
  // Its planned state at t in the coordinate of its leg `leg` (an earlier leg
  // than the current one: a point past that junction's region).
  RobotState StateOnLeg(int id, int leg, double t) const;
  // Where leg `leg`'s x = 0 lies in the coordinate of the robot's first leg
  // (the sum of the offsets Δ of the links before it) [m].
  double LegOrigin(int id, int leg) const { return travels_.at(id).origin_m.at(leg); }
  // The robot last admitted to lane `lane` of junction j (handed over or
  // not): the leader of the next robot to enter there (StateOnLeg gives its
  // state in j's coordinate).
  std::optional<int> LastOnLane(int j, int lane) const;

 private:
  struct Travel {
    std::vector<JunctionPath> route;
    size_t leg = 0;
    std::vector<double> origin_m;  // leg i's x = 0 in leg 0's coordinate: Σ of Δ before it
  };
  std::optional<OnwardLink> OnwardOf(const Travel& travel, size_t leg) const;
  const NetworkLink& LinkOf(const JunctionPath& leg) const;
  // The motion of robot `id` that the robots of junction `j` behind it plan
  // against (N2), in j's coordinate.
  Trajectory AssumedMotion(int id, int j, double t) const;
  void RefreshAssumedMotions(int j, double t);
  // Junction j's coordination instant k: offset + kT_c [s].
  double InstantOf(int j, int k) const;
  std::vector<int> OrderDownstreamFirst() const;

  std::vector<IntersectionController*> junctions_;
  std::map<std::pair<int, int>, NetworkLink> links_;  // (junction, lane) -> the link out of it
  std::set<std::pair<int, int>> linked_into_;         // (junction, lane) a link leads onto
  std::map<int, Travel> travels_;                     // every robot admitted
  std::set<int> going_on_;                            // robots with a leg after the current one
  // Per junction, the robots handed out of it whose motion its robots may
  // still plan against (a leader gone on, or the last robot gone on from a lane).
  std::vector<std::set<int>> gone_on_;
  std::vector<int> order_;
  double period_s_ = 0.0;
  std::vector<int> next_k_;  // per junction, the next phase k to compute
};

}  // namespace intman
