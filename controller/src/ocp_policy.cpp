// OCP (paper §V (vii), after Pan et al. 2023, docs/design.md §7.2): the crossing order
// of the "virtual" entry and exit times that problem (11) gives when the
// intersection constraint (4) is dropped.
//
// Without (4) the robots of different lanes no longer interact, and (11)
// falls apart into one chain per lane: each robot's problem (12) without the
// minimum wait τ, behind its leader's plan (the virtual plan of the robot
// ahead when that one is in V_p too). Its optimum enters the intersection at
// the virtual entry time and leaves it at the virtual exit time. The order:
//   1. sort V_p by virtual entry time (a robot that cannot leave within T_h
//      even alone goes last; ties keep lane order);
//   2. one pass over adjacent pairs, front to back: where the two are on
//      different, non-conflicting lanes and the later one leaves first, swap
//      them (the pair can cross together, and the quicker one should lead).
// Lane order survives both steps: on one lane a follower never enters before
// its leader, and step 2 never swaps two robots of one lane.
#include <algorithm>
#include <limits>
#include <map>

#include "intman/policy_registry.hpp"

namespace intman {
namespace {

class OcpStrategy final : public CoordinationStrategy {
 public:
  std::string name() const override { return "ocp"; }

  CoordinationDecision Decide(const CoordinationSnapshot& s, const SequentialOptimizer& optimizer,
                              const PlanningWorld& world) override {
    PlanningWorld without_four = world;
    without_four.latest_exit.clear();  // τ = -inf for every lane: no (4)
    const double never = std::numeric_limits<double>::infinity();
    struct Virtual {
      size_t position;
      double t_enter, t_exit;
    };
    std::vector<Virtual> times;
    std::map<int, Trajectory> virtual_plan;  // robot -> its plan without (4)
    SolverCounters tally;                    // trial solves: not the controller's
    for (size_t i = 0; i < s.pending.size(); ++i) {
      const PendingRobot& p = s.pending[i];
      const RobotRecord& r = world.robots->at(p.params.id);
      Virtual v{i, never, never};
      const Trajectory* leader_plan = nullptr;
      bool leader_blocked = false;
      if (r.leader && world.robots->at(*r.leader).phase == Phase::kProvisional) {
        const auto it = virtual_plan.find(*r.leader);
        if (it != virtual_plan.end())
          leader_plan = &it->second;
        else
          leader_blocked = true;  // the leader itself cannot leave in T_h
      }
      if (!leader_blocked) {
        CoordinatedAttempt a = optimizer.PlanCoordinated(without_four, r, s.t, p.state, s.horizon_s,
                                                         leader_plan, tally);
        if (a.plan) {
          const double exit_x =
              s.geometry->lane(p.params.lane).intersection_length_m + p.params.length_m;
          v.t_enter = a.plan->FirstTimeBeyond(0.0).value_or(s.t);
          v.t_exit = a.plan->FirstTimeAtOrBeyond(exit_x).value_or(never);
          virtual_plan.emplace(p.params.id, std::move(*a.plan));
        }
      }
      times.push_back(v);
    }
    // Step 1 (stable: equal times keep lane order, front first).
    std::stable_sort(times.begin(), times.end(),
                     [](const Virtual& a, const Virtual& b) { return a.t_enter < b.t_enter; });
    // Step 2.
    for (size_t j = 0; j + 1 < times.size(); ++j) {
      const int lane_a = s.pending[times[j].position].params.lane;
      const int lane_b = s.pending[times[j + 1].position].params.lane;
      if (lane_a != lane_b && !s.geometry->Conflict(lane_a, lane_b) &&
          times[j + 1].t_exit < times[j].t_exit) {
        std::swap(times[j], times[j + 1]);
        ++j;  // each robot moves at most once
      }
    }
    CoordinationDecision d;
    for (const Virtual& v : times) d.order.push_back(v.position);
    return d;
  }
};

}  // namespace

PolicyEntry OcpPolicyEntry() {
  PolicyEntry e;
  e.name = "ocp";
  e.description =
      "order of the virtual entry times of (11) without (4), adjacent non-conflicting "
      "pairs swapped where the later leaves first (Pan et al. 2023)";
  e.make_strategy = [](const PolicySpec&, const PolicyContext&) {
    return std::make_unique<OcpStrategy>();
  };
  return e;
}

}  // namespace intman
