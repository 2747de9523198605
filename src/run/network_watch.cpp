#include "run/network_watch.hpp"

namespace intman {

NetworkMonitor::NetworkMonitor(const Network& network, const std::vector<ChainedLink>& links,
                               double tracking_bound_m) {
  for (const SumoIntersection& j : network.junctions) {
    index_of_.emplace(j.junction_id, static_cast<int>(junction_ids_.size()));
    junction_ids_.push_back(j.junction_id);
    monitors_.push_back(std::make_unique<SafetyMonitor>(j.geometry));
    monitors_.back()->SetTrackingBound(tracking_bound_m);
  }
  for (const ChainedLink& l : links)
    link_out_.emplace(std::make_pair(index_of_.at(l.from_junction), l.from_path), l);
  monitored_.resize(monitors_.size());
}

void NetworkMonitor::Add(const std::string& junction, MonitoredRobot robot) {
  const int j = index_of_.at(junction);
  monitored_[j].push_back(robot);
  // The robot behind a link is behind every robot past its split.
  if (link_out_.count({j, robot.params.lane})) {
    const auto [front, added] = front_on_link_.try_emplace({j, robot.params.lane}, robot);
    if (!added && robot.state.x > front->second.state.x) front->second = robot;
  }
}

void NetworkMonitor::Check(double t) {
  for (const auto& [lane, front] : front_on_link_) {
    const ChainedLink& link = link_out_.at(lane);
    MonitoredRobot there = front;
    there.params.lane = link.to_path;
    there.state.x -= link.offset_m;
    monitored_[index_of_.at(link.to_junction)].push_back(there);
  }
  front_on_link_.clear();
  for (size_t j = 0; j < monitors_.size(); ++j) {
    SafetyMonitor& monitor = *monitors_[j];
    const bool clean = monitor.counts().total() == 0;
    monitor.Check(t, monitored_[j]);
    // The network's first violation: the earliest step's, by junction index,
    // naming its junction where there are several.
    if (clean && monitor.counts().total() > 0 && first_violation_.empty())
      first_violation_ = (monitors_.size() > 1 ? "junction " + junction_ids_[j] + ": " : "") +
                         monitor.counts().first_violation;
    monitored_[j].clear();
  }
}

SafetyCounts NetworkMonitor::counts() const {
  SafetyCounts safety;
  for (const auto& monitor : monitors_) {
    const SafetyCounts& m = monitor->counts();
    safety.overlap += m.overlap;
    safety.rear_end += m.rear_end;
    safety.intersection += m.intersection;
    safety.bounds += m.bounds;
  }
  safety.first_violation = first_violation_;
  return safety;
}

// A robot slower than this stands [m/s].
constexpr double kStanding_mps = 1e-6;

void NetworkLiveness::Note(double t, const std::vector<std::pair<int, double>>& robots) {
  if (robots.size() > max_in_network_) max_in_network_ = robots.size(), max_in_network_s_ = t;
  for (const auto& [id, v] : robots) {
    if (v > kStanding_mps) {
      standing_since_.erase(id);
      last_motion_s_ = t;
      continue;
    }
    const double since = standing_since_.try_emplace(id, t).first->second;
    if (t - since > longest_wait_s_) longest_wait_s_ = t - since, longest_wait_robot_ = id;
  }
}

// A gridlock: robots left at the end, none of which moved during the last
// kGridlock_s of the run.
nlohmann::json NetworkLiveness::Json(double end_time_s, size_t in_network, size_t waiting_to_enter,
                                     std::pair<double, int> longest_entry_wait,
                                     int max_deferrals) const {
  constexpr double kGridlock_s = 60.0;
  const bool gridlock = in_network > 0 && end_time_s - last_motion_s_ >= kGridlock_s;
  return {{"robots_in_network_at_end", in_network},
          {"max_robots_in_network", max_in_network_},
          {"max_robots_in_network_t_s", max_in_network_s_},
          {"robots_waiting_to_enter_at_end", waiting_to_enter},
          {"longest_entry_wait_s", longest_entry_wait.first},
          {"longest_entry_wait_robot", longest_entry_wait.second},
          {"longest_wait_s", longest_wait_s_},
          {"longest_wait_robot", longest_wait_robot_},
          {"max_consecutive_deferrals", max_deferrals},
          {"gridlock", gridlock}};
}

}  // namespace intman
