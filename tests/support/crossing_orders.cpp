#include "crossing_orders.hpp"

#include <algorithm>
#include <cmath>

#include "fixtures.hpp"

namespace intman::testing {

std::vector<std::vector<size_t>> AllLaneOrders(const std::vector<PendingRobot>& pending) {
  std::vector<std::vector<size_t>> all;
  std::vector<size_t> positions(pending.size());
  for (size_t i = 0; i < positions.size(); ++i) positions[i] = i;
  do {
    bool keeps = true;
    for (size_t a = 0; a < positions.size() && keeps; ++a)
      for (size_t b = a + 1; b < positions.size() && keeps; ++b)
        if (pending[positions[a]].params.lane == pending[positions[b]].params.lane &&
            positions[a] > positions[b])
          keeps = false;
    if (keeps) all.push_back(positions);
  } while (std::next_permutation(positions.begin(), positions.end()));
  return all;
}

Instance RandomInstance(std::mt19937_64& rng, int n) {
  Instance in;
  std::map<int, int> on_lane;
  std::uniform_int_distribution<int> lane(1, 8);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int id = 1; id <= n; ++id) {
    int l = lane(rng);
    while (on_lane[l] == 3) l = lane(rng);
    const int j = on_lane[l]++;
    in.robots.push_back(PaperRobot(id, l, 1.0 + 3.0 * unit(rng), 1.0 + 0.5 * unit(rng)));
    const double x = -0.3 - 2.0 * j - 0.8 * unit(rng);
    const double v = std::min(in.robots.back().vmax_mps, std::sqrt(4.0 * -x)) * unit(rng);
    in.at_six[id] = {x, v};
  }
  return in;
}

CoordinationStats Coordinate(IntersectionController& ctl, const Instance& in) {
  std::map<int, int> admitted_on_lane;
  for (const RobotParams& r : in.robots) {
    const double t = 0.3 + 2.5 * admitted_on_lane[r.lane]++;
    ctl.Admit(r, t, t, {-7.0, 0.5});
  }
  return ctl.Coordinate(1, 6.0,
                        [&](int id) -> std::optional<RobotState> { return in.at_six.at(id); });
}

}  // namespace intman::testing
