#include "network/swept_area.hpp"

#include <algorithm>
#include <cmath>

namespace intman {
namespace {

double Dot(Point2 a, Point2 b) { return a.x * b.x + a.y * b.y; }
Point2 Sub(Point2 a, Point2 b) { return {a.x - b.x, a.y - b.y}; }
Point2 Perp(Point2 a) { return {-a.y, a.x}; }

}  // namespace

void SweptArea::AddPiece(const Polyline& piece, double half_width_m, bool joined_at_start,
                         bool joined_at_end) {
  for (size_t i = 0; i + 1 < piece.size(); ++i) {
    const Point2 d = Sub(piece[i + 1], piece[i]);
    const double len = std::hypot(d.x, d.y);
    if (len <= 0.0) continue;  // repeated point: its neighbours' rectangles and discs cover it
    rects_.push_back({{(piece[i].x + piece[i + 1].x) / 2, (piece[i].y + piece[i + 1].y) / 2},
                      {d.x / len, d.y / len},
                      len / 2,
                      half_width_m});
  }
  for (size_t i = 0; i < piece.size(); ++i) {
    const bool interior = (i > 0 || joined_at_start) && (i + 1 < piece.size() || joined_at_end);
    if (interior) discs_.push_back({piece[i], half_width_m});
  }
}

bool SweptArea::Overlaps(const SweptArea& other, double tolerance_m) const {
  for (const auto& a : rects_) {
    for (const auto& b : other.rects_)
      if (Overlap(a, b, tolerance_m)) return true;
    for (const auto& b : other.discs_)
      if (Overlap(a, b, tolerance_m)) return true;
  }
  for (const auto& a : discs_) {
    for (const auto& b : other.rects_)
      if (Overlap(b, a, tolerance_m)) return true;
    for (const auto& b : other.discs_)
      if (Overlap(a, b, tolerance_m)) return true;
  }
  return false;
}

bool SweptArea::Overlap(const Rect& a, const Rect& b, double tol) {
  const double al = a.half_length - tol, aw = a.half_width - tol;
  const double bl = b.half_length - tol, bw = b.half_width - tol;
  if (al <= 0 || aw <= 0 || bl <= 0 || bw <= 0) return false;  // shrunk away
  const Point2 c = Sub(b.centre, a.centre);
  // Two rectangles are disjoint iff one of their four edge normals separates them.
  for (const Point2 n : {a.along, Perp(a.along), b.along, Perp(b.along)}) {
    const double ra = al * std::abs(Dot(a.along, n)) + aw * std::abs(Dot(Perp(a.along), n));
    const double rb = bl * std::abs(Dot(b.along, n)) + bw * std::abs(Dot(Perp(b.along), n));
    if (std::abs(Dot(c, n)) >= ra + rb) return false;
  }
  return true;
}

bool SweptArea::Overlap(const Rect& a, const Disc& b, double tol) {
  const double al = a.half_length - tol, aw = a.half_width - tol, r = b.radius - tol;
  if (al <= 0 || aw <= 0 || r <= 0) return false;
  // Distance from the disc centre to the nearest point of the rectangle.
  const Point2 c = Sub(b.centre, a.centre);
  const double u = Dot(c, a.along), v = Dot(c, Perp(a.along));
  const double du = u - std::clamp(u, -al, al), dv = v - std::clamp(v, -aw, aw);
  return du * du + dv * dv < r * r;
}

bool SweptArea::Overlap(const Disc& a, const Disc& b, double tol) {
  const double ra = a.radius - tol, rb = b.radius - tol;
  if (ra <= 0 || rb <= 0) return false;
  const Point2 c = Sub(b.centre, a.centre);
  return Dot(c, c) < (ra + rb) * (ra + rb);
}

}  // namespace intman
