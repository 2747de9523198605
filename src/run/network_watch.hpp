#pragma once
// What a run on a network of junctions watches, whichever loop drives it
// (the controller's, NetworkRunLoop, or SUMO's own, the sumo-native
// baseline): every junction's safety monitor, fed each step with the robots
// in its region and, on each link into it, the front-most robot of the
// junction behind, so that (6) is judged along every lane across the
// hand-over; and the network's liveness (docs/design.md §18.4).
#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "intman/safety_monitor.hpp"
#include "network/network.hpp"
#include "run/network_links.hpp"

namespace intman {

class NetworkMonitor {
 public:
  // One monitor per junction of `network` (the chained regions), each
  // judging measured states with the tracking bound b.
  NetworkMonitor(const Network& network, const std::vector<ChainedLink>& links,
                 double tracking_bound_m);
  // The robots of one step, each on the junction and lane path the world
  // reports, in order of admission (each lane's order of arrival).
  void Add(const std::string& junction, MonitoredRobot robot);
  void Check(double t);
  SafetyCounts counts() const;  // over the junctions; the earliest violation, named

 private:
  std::map<std::string, int> index_of_;
  std::vector<std::unique_ptr<SafetyMonitor>> monitors_;  // by junction index
  std::map<std::pair<int, int>, ChainedLink> link_out_;   // (junction, lane path) -> link
  std::vector<std::vector<MonitoredRobot>> monitored_;    // this step, by junction
  std::map<std::pair<int, int>, MonitoredRobot> front_on_link_;
  std::vector<std::string> junction_ids_;
  std::string first_violation_;
};

// Liveness over the network: the most robots in it at once, the longest a
// robot stood in it, and whether the run ends in a gridlock.
class NetworkLiveness {
 public:
  // Each step, the robots in the network: (id, speed).
  void Note(double t, const std::vector<std::pair<int, double>>& robots);
  // summary.json's "liveness" at the end (end_time_s), with what the loop
  // knows: the robots still in and waiting to enter, the longest entry wait
  // (t_arrival − t_tentative) and the most consecutive deferrals.
  nlohmann::json Json(double end_time_s, size_t in_network, size_t waiting_to_enter,
                      std::pair<double, int> longest_entry_wait, int max_deferrals) const;

 private:
  std::map<int, double> standing_since_;
  double longest_wait_s_ = 0.0;
  int longest_wait_robot_ = -1;
  double last_motion_s_ = 0.0;
  size_t max_in_network_ = 0;
  double max_in_network_s_ = 0.0;
};

}  // namespace intman
