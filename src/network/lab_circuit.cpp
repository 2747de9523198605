#include "network/lab_circuit.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace intman {
namespace {

Point2 Unit(Point2 from, Point2 to) {
  const double dx = to.x - from.x, dy = to.y - from.y, n = std::hypot(dx, dy);
  return {dx / n, dy / n};
}

// The axis (0: x, 1: y) and sign a unit direction points along; throws when
// it is not along an axis.
std::pair<int, double> Axis(Point2 d, int lane) {
  if (std::abs(std::abs(d.x) - 1.0) < 1e-6) return {0, d.x > 0 ? 1.0 : -1.0};
  if (std::abs(std::abs(d.y) - 1.0) < 1e-6) return {1, d.y > 0 ? 1.0 : -1.0};
  throw std::invalid_argument(
      fmt::format("lab circuit: lane {} does not end along an axis; the perimeter ring is a square "
                  "around the junction",
                  lane));
}

}  // namespace

LabCircuit::LabCircuit(const SumoIntersection& net, double spur_m) : centre_(net.centre) {
  if (!(spur_m > 0.0)) throw std::invalid_argument("lab circuit: the spur length must be positive");
  double outer = 0.0;
  for (const SumoLanePath& p : net.paths) {
    if (p.incoming_shape.size() < 2 || p.outgoing_shape.size() < 2)
      throw std::invalid_argument(fmt::format("lab circuit: lane {} has no lane shapes", p.id));
    LaneEnds e;
    e.path = p;
    e.exit = p.outgoing_shape.back();
    e.entry = p.incoming_shape.front();
    Axis(Unit(p.outgoing_shape[p.outgoing_shape.size() - 2], e.exit), p.id);
    Axis(Unit(e.entry, p.incoming_shape[1]), p.id);
    outer = std::max({outer, std::abs(e.exit.x - centre_.x), std::abs(e.exit.y - centre_.y),
                      std::abs(e.entry.x - centre_.x), std::abs(e.entry.y - centre_.y)});
    ends_.emplace(p.id, std::move(e));
  }
  if (ends_.empty()) throw std::invalid_argument("lab circuit: the network has no lanes");
  half_size_ = outer + spur_m;
  // Each spur runs along its lane's axis out to the square.
  for (auto& [id, e] : ends_) {
    const Point2 out = Unit(e.path.outgoing_shape[e.path.outgoing_shape.size() - 2], e.exit);
    const auto [ax, sx] = Axis(out, id);
    e.merge = e.exit;
    (ax == 0 ? e.merge.x : e.merge.y) = (ax == 0 ? centre_.x : centre_.y) + sx * half_size_;
    const Point2 in = Unit(e.entry, e.path.incoming_shape[1]);
    const auto [ay, sy] = Axis(in, id);
    e.diverge = e.entry;
    (ay == 0 ? e.diverge.x : e.diverge.y) = (ay == 0 ? centre_.x : centre_.y) - sy * half_size_;
  }
  for (const auto& [l, from] : ends_)
    for (const auto& [m, to] : ends_) {
      Polyline route{from.exit, from.merge};
      for (const Point2& p : RingRoute(from.merge, to.diverge)) route.push_back(p);
      route.push_back(to.entry);
      auto leg = std::make_unique<LanePathShape>(from.path, route);
      leg_end_[{l, m}] = leg->x_max();
      legs_[{l, m}] = std::move(leg);
    }
}

std::vector<int> LabCircuit::lanes() const {
  std::vector<int> out;
  for (const auto& [id, e] : ends_) out.push_back(id);
  return out;
}

const LanePathShape& LabCircuit::Leg(int lane, int next_lane) const {
  auto it = legs_.find({lane, next_lane});
  if (it == legs_.end())
    throw std::invalid_argument(
        fmt::format("lab circuit: no leg from lane {} to lane {}", lane, next_lane));
  return *it->second;
}

double LabCircuit::LegEnd(int lane, int next_lane) const {
  Leg(lane, next_lane);
  return leg_end_.at({lane, next_lane});
}

double LabCircuit::RoiEnd(int lane) const {
  const SumoLanePath& p = ends_.at(lane).path;
  return p.intersection_length_m + p.exit_length_m;
}

double LabCircuit::RoiStart(int lane) const { return -ends_.at(lane).path.approach_length_m; }

double LabCircuit::ExitSpur(int lane) const {
  const LaneEnds& e = ends_.at(lane);
  return std::hypot(e.merge.x - e.exit.x, e.merge.y - e.exit.y);
}

LabCircuit::RingPlace LabCircuit::BeforeEntry(int next_lane, double before_entry_m) const {
  if (!ends_.count(next_lane))
    throw std::invalid_argument(fmt::format("lab circuit: no lane {}", next_lane));
  RingPlace best;
  double longest = -1.0;
  for (const auto& [l, e] : ends_) {
    const double ring = LegEnd(l, next_lane) - RoiEnd(l) - ExitSpur(l);
    if (ring > longest) {
      longest = ring;
      best = {l, LegEnd(l, next_lane) - before_entry_m};
    }
  }
  if (!(before_entry_m >= 0.0) || before_entry_m > longest)
    throw std::invalid_argument(
        fmt::format("{} m before the entry of lane {} is not on the ring (at most {:.3f} m)",
                    before_entry_m, next_lane, longest));
  return best;
}

Polyline LabCircuit::RingSquare() const {
  const double r = half_size_, cx = centre_.x, cy = centre_.y;
  return {{cx - r, cy - r}, {cx + r, cy - r}, {cx + r, cy + r}, {cx - r, cy + r}, {cx - r, cy - r}};
}

double LabCircuit::RingCoordinate(Point2 p) const {
  const double r = half_size_, u = p.x - centre_.x, v = p.y - centre_.y;
  if (std::abs(v + r) < 1e-9) return u + r;          // south side, eastwards
  if (std::abs(u - r) < 1e-9) return 2 * r + v + r;  // east side, northwards
  if (std::abs(v - r) < 1e-9) return 4 * r + r - u;  // north side, westwards
  return 6 * r + r - v;                              // west side, southwards
}

Polyline LabCircuit::RingRoute(Point2 from, Point2 to) const {
  const double r = half_size_, perimeter = 8 * r;
  const double a = RingCoordinate(from);
  double b = RingCoordinate(to);
  if (b <= a + 1e-9) b += perimeter;
  const Polyline square = RingSquare();
  Polyline out{from};
  // The corners passed on the way, counter-clockwise.
  for (int k = 1; k <= 8; ++k) {
    const double corner = 2 * r * k;
    if (corner > a + 1e-9 && corner < b - 1e-9) out.push_back(square[static_cast<size_t>(k % 4)]);
  }
  out.push_back(to);
  return out;
}

}  // namespace intman
