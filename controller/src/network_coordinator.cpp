#include "intman/network_coordinator.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <utility>

#include "intman/guaranteed_motion.hpp"
#include "intman/sequential_optimizer.hpp"

namespace intman {
namespace {

std::string LinkName(const NetworkLink& l) {
  return "link from junction " + std::to_string(l.from_junction) + " lane " +
         std::to_string(l.from_lane) + " to junction " + std::to_string(l.to_junction) + " lane " +
         std::to_string(l.to_lane);
}

}  // namespace

NetworkCoordinator::NetworkCoordinator(std::vector<IntersectionController*> junctions,
                                       std::vector<NetworkLink> links)
    : junctions_(std::move(junctions)), gone_on_(junctions_.size()) {
  if (junctions_.empty()) throw std::invalid_argument("a network needs a junction");
  for (const IntersectionController* c : junctions_)
    if (!c) throw std::invalid_argument("a network junction without a controller");
  period_s_ = junctions_.front()->config().coordination_period_s;
  const double h = junctions_.front()->config().plan_step_s;
  // N1's plans keep J's grid braking; the next junction's first (10) from them
  // is feasible on the same grid.
  for (const IntersectionController* c : junctions_)
    if (std::abs(c->config().coordination_period_s - period_s_) > 1e-12 ||
        std::abs(c->config().plan_step_s - h) > 1e-12)
      throw std::invalid_argument("the junctions of a network must share T_c and the plan step");
  // Each junction's first instant after 0 (phase 0 where it has an offset).
  for (const IntersectionController* c : junctions_)
    next_k_.push_back(c->config().coordination_offset_s > 1e-9 ? 0 : 1);
  const int n = num_junctions();
  for (const NetworkLink& l : links) {
    if (l.from_junction < 0 || l.from_junction >= n || l.to_junction < 0 || l.to_junction >= n)
      throw std::invalid_argument(LinkName(l) + ": no such junction");
    const Geometry& from = junctions_[l.from_junction]->geometry();
    if (!from.has_lane(l.from_lane) || !junctions_[l.to_junction]->geometry().has_lane(l.to_lane))
      throw std::invalid_argument(LinkName(l) + ": no such lane");
    const double w = from.lane(l.from_lane).intersection_length_m;
    if (!(l.split_m > w && l.split_m <= l.offset_m))
      throw std::invalid_argument(LinkName(l) + ": the split must lie in (w, Δ]");
    if (l.from_junction == l.to_junction)
      throw std::invalid_argument(LinkName(l) + ": a link back to its own junction");
    if (!links_.emplace(std::make_pair(l.from_junction, l.from_lane), l).second)
      throw std::invalid_argument(LinkName(l) + ": a second link out of one lane path");
    // Robots from two lane paths onto one would meet on it unplanned.
    if (!linked_into_.insert({l.to_junction, l.to_lane}).second)
      throw std::invalid_argument(LinkName(l) + ": a second link into one lane path");
  }
  order_ = OrderDownstreamFirst();
}

// Junctions whose every next junction is ordered already come next; where the
// links close a cycle, the lowest remaining index breaks it.
std::vector<int> NetworkCoordinator::OrderDownstreamFirst() const {
  const int n = num_junctions();
  std::vector<std::set<int>> next(n);
  for (const auto& [from, l] : links_)
    if (l.to_junction != l.from_junction) next[l.from_junction].insert(l.to_junction);
  std::vector<int> order;
  std::vector<bool> placed(n, false);
  while (static_cast<int>(order.size()) < n) {
    int pick = -1;
    for (int j = 0; j < n && pick < 0; ++j) {
      if (placed[j]) continue;
      const bool ready =
          std::all_of(next[j].begin(), next[j].end(), [&](int k) { return placed[k]; });
      if (ready) pick = j;
    }
    for (int j = 0; j < n && pick < 0; ++j)
      if (!placed[j]) pick = j;
    placed[pick] = true;
    order.push_back(pick);
  }
  return order;
}

const NetworkLink& NetworkCoordinator::LinkOf(const JunctionPath& leg) const {
  return links_.at({leg.junction, leg.lane});
}

std::optional<OnwardLink> NetworkCoordinator::OnwardOf(const Travel& travel, size_t leg) const {
  if (leg + 1 >= travel.route.size()) return std::nullopt;
  const NetworkLink& l = LinkOf(travel.route[leg]);
  return OnwardLink{l.offset_m, l.split_m, period_s_,
                    junctions_[l.to_junction]->config().coordination_offset_s};
}

void NetworkCoordinator::Admit(RobotParams params, std::vector<JunctionPath> route,
                               double t_tentative, double t, RobotState state) {
  const std::string who = "robot " + std::to_string(params.id);
  if (route.empty()) throw std::invalid_argument(who + ": an empty route");
  if (travels_.count(params.id)) throw std::invalid_argument(who + ": admitted twice");
  if (linked_into_.count({route.front().junction, route.front().lane}))
    throw std::invalid_argument(who + ": its route starts on a lane path that a link leads onto");
  Travel travel;
  travel.origin_m.push_back(0.0);
  std::set<int> crossed;
  for (size_t i = 0; i < route.size(); ++i) {
    const JunctionPath& leg = route[i];
    if (leg.junction < 0 || leg.junction >= num_junctions() ||
        !junctions_[leg.junction]->geometry().has_lane(leg.lane))
      throw std::invalid_argument(who + ": leg " + std::to_string(i) + " names no lane path");
    if (!crossed.insert(leg.junction).second)
      throw std::invalid_argument(who + ": its route crosses junction " +
                                  std::to_string(leg.junction) + " twice");
    const auto link = links_.find({leg.junction, leg.lane});
    if (i + 1 == route.size()) {
      if (link != links_.end())
        throw std::invalid_argument(who + ": its route ends on a lane that goes on to junction " +
                                    std::to_string(link->second.to_junction));
      break;
    }
    if (link == links_.end() || link->second.to_junction != route[i + 1].junction ||
        link->second.to_lane != route[i + 1].lane)
      throw std::invalid_argument(who + ": legs " + std::to_string(i) + " and " +
                                  std::to_string(i + 1) + " of its route are not linked");
    travel.origin_m.push_back(travel.origin_m.back() + link->second.offset_m);
  }
  travel.route = std::move(route);
  params.lane = travel.route.front().lane;
  const std::optional<OnwardLink> onward = OnwardOf(travel, 0);
  junctions_[travel.route.front().junction]->Admit(params, t_tentative, t, state, onward);
  if (onward) going_on_.insert(params.id);
  travels_.emplace(params.id, std::move(travel));
}

const RobotRecord& NetworkCoordinator::record(int id) const {
  const Travel& travel = travels_.at(id);
  return junctions_[travel.route[travel.leg].junction]->robot(id);
}

RobotState NetworkCoordinator::StateOnLeg(int id, int leg, double t) const {
  const Travel& travel = travels_.at(id);
  if (leg < 0 || leg > static_cast<int>(travel.leg))
    throw std::out_of_range("a leg the robot has not reached");
  RobotState s = record(id).plan.At(t);
  s.x += travel.origin_m[travel.leg] - travel.origin_m[leg];
  return s;
}

std::optional<int> NetworkCoordinator::LastOnLane(int j, int lane) const {
  return junctions_.at(j)->LastOnLane(lane);
}

std::vector<int> NetworkCoordinator::HandOver(double t) {
  // Who reaches a split by t, in the order they reach it (a lane's robots
  // front first, so that each enters the next region behind its leader).
  std::vector<std::pair<double, int>> due;
  for (int id : going_on_) {
    const Travel& travel = travels_.at(id);
    const JunctionPath& leg = travel.route[travel.leg];
    const RobotRecord& r = junctions_[leg.junction]->robot(id);
    const std::optional<double> at = r.plan.FirstTimeAtOrBeyond(LinkOf(leg).split_m);
    if (at && *at <= t + 1e-12) due.emplace_back(std::max(*at, r.plan.start_time()), id);
  }
  std::sort(due.begin(), due.end());
  std::vector<int> handed;
  for (const auto& [t_hand, id] : due) {
    Travel& travel = travels_.at(id);
    const JunctionPath from = travel.route[travel.leg];
    const NetworkLink& link = LinkOf(from);
    IntersectionController& j = *junctions_[from.junction];
    const RobotRecord& r = j.robot(id);
    RobotParams params = r.params;
    params.lane = link.to_lane;
    RobotState state = r.plan.At(t_hand);
    state.x -= link.offset_m;
    junctions_[link.to_junction]->AdmitHandedOver(params, r.t_tentative, t_hand, state,
                                                  r.plan.ShiftedBy(-link.offset_m),
                                                  OnwardOf(travel, travel.leg + 1));
    // Its leader gone on before it is no one's leader here any more.
    if (r.leader && j.robot(*r.leader).handed_over_s) gone_on_[from.junction].erase(*r.leader);
    if (++travel.leg + 1 == travel.route.size()) going_on_.erase(id);
    j.HandOut(id, t_hand, AssumedMotion(id, from.junction, t));
    gone_on_[from.junction].insert(id);
    // Where it was a leader gone on already, its motion there has a new source.
    for (int k = 0; k < num_junctions(); ++k)
      if (k != from.junction && gone_on_[k].count(id))
        junctions_[k]->UpdateAssumedMotion(id, AssumedMotion(id, k, t));
    handed.push_back(id);
  }
  return handed;
}

Trajectory NetworkCoordinator::AssumedMotion(int id, int j, double t) const {
  const Travel& travel = travels_.at(id);
  const int now_at = travel.route[travel.leg].junction;
  const RobotRecord& r = junctions_[now_at]->robot(id);
  // Its leg at j (a route crosses a junction once).
  int leg = static_cast<int>(travel.leg) - 1;
  while (leg >= 0 && travel.route[leg].junction != j) --leg;
  if (leg < 0)
    throw std::logic_error("robot " + std::to_string(id) + " never left junction " +
                           std::to_string(j));
  const double shift = travel.origin_m[travel.leg] - travel.origin_m[leg];
  Trajectory floored;
  if (r.phase == Phase::kCoordinated) return LeaderMotion(r, r.plan, t, floored).ShiftedBy(shift);
  // In the V_p of its junction: re-planned at that junction's next instant
  // whose phase is not computed yet (N2).
  const double t_replan = std::max(t, InstantOf(now_at, next_k_[now_at]));
  return GuaranteedMotion(r.plan, t_replan, r.params.umin_mps2).ShiftedBy(shift);
}

void NetworkCoordinator::RefreshAssumedMotions(int j, double t) {
  for (int id : gone_on_[j]) junctions_[j]->UpdateAssumedMotion(id, AssumedMotion(id, j, t));
}

double NetworkCoordinator::InstantOf(int j, int k) const {
  return junctions_[j]->config().coordination_offset_s + k * period_s_;
}

double NetworkCoordinator::NextCoordinationInstant() const {
  double t = std::numeric_limits<double>::infinity();
  for (int j = 0; j < num_junctions(); ++j) t = std::min(t, InstantOf(j, next_k_[j]));
  return t;
}

std::vector<CoordinationStats> NetworkCoordinator::Coordinate(double t) {
  std::vector<CoordinationStats> stats;
  for (double t_c = NextCoordinationInstant(); t_c <= t + 1e-9; t_c = NextCoordinationInstant()) {
    // A robot that reached its split by t_c is in its next junction's records
    // before that junction's phase: its plan may end before the next instant.
    HandOver(t_c);
    std::map<int, CoordinationStats> at_instant;  // by junction index
    for (int j : order_) {
      if (std::abs(InstantOf(j, next_k_[j]) - t_c) > 1e-9) continue;
      RefreshAssumedMotions(j, t_c);
      at_instant.emplace(j, junctions_[j]->Coordinate(next_k_[j], t_c));
      ++next_k_[j];  // its robots' motions are floored at its next instant now (N2)
    }
    for (int j = 0; j < num_junctions(); ++j) RefreshAssumedMotions(j, t_c);
    for (auto& [j, s] : at_instant) stats.push_back(std::move(s));
  }
  return stats;
}

}  // namespace intman
