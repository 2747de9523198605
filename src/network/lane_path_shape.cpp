#include "network/lane_path_shape.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <utility>

namespace intman {
namespace {

Point2 Minus(Point2 a, Point2 b) { return {a.x - b.x, a.y - b.y}; }
double Dot(Point2 a, Point2 b) { return a.x * b.x + a.y * b.y; }
double Cross(Point2 a, Point2 b) { return a.x * b.y - a.y * b.x; }
double Norm(Point2 a) { return std::sqrt(a.x * a.x + a.y * a.y); }

}  // namespace

LanePathShape::LanePathShape(const SumoLanePath& path) {
  if (path.incoming_shape.size() < 2 || path.outgoing_shape.size() < 2 ||
      path.internal_shapes.size() != path.internal_lengths_m.size() || path.internal_shapes.empty())
    throw std::invalid_argument(fmt::format(
        "lane {} has no lane shapes (load the network with LoadSumoIntersection)", path.id));
  Add(path.incoming_shape, -path.approach_length_m, path.approach_length_m);
  double x = 0.0;
  for (size_t k = 0; k < path.internal_shapes.size(); ++k) {
    Add(path.internal_shapes[k], x, path.internal_lengths_m[k]);
    x += path.internal_lengths_m[k];
  }
  Add(path.outgoing_shape, path.intersection_length_m, path.exit_length_m);
}

LanePathShape::LanePathShape(const SumoLanePath& path, const Polyline& continuation)
    : LanePathShape(path) {
  if (continuation.size() < 2)
    throw std::invalid_argument(fmt::format("lane {}: a continuation needs two points", path.id));
  double length = 0.0;
  for (size_t k = 1; k < continuation.size(); ++k)
    length += Norm(Minus(continuation[k], continuation[k - 1]));
  Add(continuation, x_max(), length);
}

LanePathShape::Location LanePathShape::At(double x, bool upper) const {
  size_t k = 0;
  while (k + 1 < pieces_.size() && (upper ? x >= pieces_[k].x1 : x > pieces_[k].x1)) ++k;
  const Piece& p = pieces_[k];
  Location out;
  out.factor = p.factor;
  if (p.points.size() < 2) {
    out.p = p.points.front();
    return out;
  }
  const double s = std::clamp((x - p.x0) * p.factor, 0.0, p.arc.back());
  const auto it = upper ? std::upper_bound(p.arc.begin(), p.arc.end(), s)
                        : std::lower_bound(p.arc.begin(), p.arc.end(), s);
  const size_t j =
      std::clamp<size_t>(static_cast<size_t>(it - p.arc.begin()), 1, p.points.size() - 1) - 1;
  const double len = p.arc[j + 1] - p.arc[j];
  const double f = len > 0 ? (s - p.arc[j]) / len : 0.0;
  out.p = {p.points[j].x + f * (p.points[j + 1].x - p.points[j].x),
           p.points[j].y + f * (p.points[j + 1].y - p.points[j].y)};
  out.line = p.line[j];
  return out;
}

PlanePose LanePathShape::PoseAt(double x, double length_m) const {
  const Point2 front = At(x).p;
  const Point2 back = At(std::max(x - length_m, x_min())).p;
  Point2 chord = Minus(front, back);
  if (!(Norm(chord) > 1e-12))  // front at the back's position: SUMO takes the lane's direction
    chord = Minus(At(x + 1e-6).p, front);
  const double heading = std::atan2(chord.x, chord.y) * 180.0 / std::numbers::pi;
  return {front.x, front.y, heading < 0 ? heading + 360.0 : heading};
}

LanePathShape::Projection LanePathShape::Project(Point2 q) const {
  return Project(q, -std::numeric_limits<double>::infinity(),
                 std::numeric_limits<double>::infinity());
}

LanePathShape::Projection LanePathShape::Project(Point2 q, double x_lo, double x_hi) const {
  Projection best{std::clamp(x_min(), x_lo, x_hi), std::numeric_limits<double>::infinity()};
  for (const Piece& p : pieces_) {
    if (p.points.size() < 2 || !(p.factor > 0)) continue;
    for (size_t j = 0; j + 1 < p.points.size(); ++j) {
      const Point2 seg = Minus(p.points[j + 1], p.points[j]);
      const double len = p.arc[j + 1] - p.arc[j];
      if (!(len > 0)) continue;
      // The part of the segment inside [x_lo, x_hi], as fractions of it.
      const double xa = p.x0 + p.arc[j] / p.factor, xb = p.x0 + p.arc[j + 1] / p.factor;
      const double f_lo = std::max(0.0, (x_lo - xa) / (xb - xa));
      const double f_hi = std::min(1.0, (x_hi - xa) / (xb - xa));
      if (f_lo > f_hi) continue;
      const double f = std::clamp(Dot(Minus(q, p.points[j]), seg) / (len * len), f_lo, f_hi);
      const Point2 on{p.points[j].x + f * seg.x, p.points[j].y + f * seg.y};
      const double dist = Norm(Minus(q, on));
      if (dist < best.distance_m) best = {p.x0 + (p.arc[j] + f * len) / p.factor, dist};
    }
  }
  return best;
}

void LanePathShape::Add(const Polyline& shape, double x0, double length) {
  Piece p;
  p.x0 = x0;
  p.x1 = x0 + length;
  for (const Point2& q : shape) {
    if (!p.points.empty() && Norm(Minus(q, p.points.back())) < 1e-12) continue;
    p.points.push_back(q);
  }
  p.arc.push_back(0.0);
  for (size_t k = 1; k < p.points.size(); ++k)
    p.arc.push_back(p.arc.back() + Norm(Minus(p.points[k], p.points[k - 1])));
  // SUMO: MSLane::myLengthGeometryFactor = max(POSITION_EPS, shape length) / length.
  p.factor = length > 0 ? p.arc.back() / length : 0.0;
  for (size_t k = 1; k < p.points.size(); ++k) {
    const Point2 a = p.points[k - 1], b = p.points[k];
    const double len = Norm(Minus(b, a));
    const Point2 dir{(b.x - a.x) / len, (b.y - a.y) / len};
    // Collinear and joined to the previous segment: the same straight line,
    // on which a body never bends.
    const bool same = !lines_.empty() && last_end_valid_ && Norm(Minus(a, last_end_)) < 1e-9 &&
                      std::fabs(Cross(lines_.back().dir, dir)) < 1e-12 &&
                      Dot(lines_.back().dir, dir) > 0;
    if (!same) lines_.push_back({a, dir, std::numeric_limits<double>::infinity()});
    lines_.back().min_factor = std::min(lines_.back().min_factor, p.factor);
    p.line.push_back(static_cast<int>(lines_.size()) - 1);
    last_end_ = b;
    last_end_valid_ = true;
  }
  if (p.points.size() < 2) last_end_valid_ = false;
  pieces_.push_back(std::move(p));
}

}  // namespace intman
