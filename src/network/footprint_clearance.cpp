#include "network/footprint_clearance.hpp"

#include "network/lane_path_shape.hpp"
#include "util/interrupt.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <unordered_map>
#include <utility>

namespace intman {
namespace {

// Penetration deeper than this is an overlap: robots on adjacent lanes as wide
// as the lanes touch exactly, and rounding must not make that an overlap.
constexpr double kOverlapTolM = 1e-9;
// The largest cell [m]: near the junction every position pair is looked at
// this finely before any splitting.
constexpr double kSampleStepM = 0.005;
// Cells whose grown rectangles overlap are halved, one side at a time, at
// most this often (5 mm / 64 = 78 um). Grown rectangles exceed the bodies by
// about a cell length, and where two bodies pass that close over a long
// stretch (a turning robot's flank sliding past the corner of one queued on
// the next approach) a padding comes out that stretch too long: on the
// warehouse 5.3 mm with 0.31 mm cells, 1.7 mm with 78 um, 0.7 mm with 20 um
// (at three times the cost).
constexpr int kFinestLevel = 6;
// Cells per group for the coarse rejection; 32 cells of 5 mm = 0.16 m.
constexpr size_t kChunkCells = 32;
constexpr double kInf = std::numeric_limits<double>::infinity();

struct Vec {
  double x = 0.0, y = 0.0;
};
Vec operator-(Vec a, Vec b) { return {a.x - b.x, a.y - b.y}; }
double Dot(Vec a, Vec b) { return a.x * b.x + a.y * b.y; }
double Cross(Vec a, Vec b) { return a.x * b.y - a.y * b.x; }
double Norm(Vec a) { return std::sqrt(a.x * a.x + a.y * a.y); }

// An oriented rectangle: centre, unit heading, half extents along and across.
struct Rect {
  Vec c;
  Vec u{1.0, 0.0};
  double half_length = 0.0, half_width = 0.0;
  double radius = 0.0;  // of the bounding circle: set by Bound()
  void Bound() { radius = std::sqrt(half_length * half_length + half_width * half_width); }
};

// Separating-axis test on the four edge normals. Overlapping: the penetration
// depth (> 0, exact for two rectangles). Otherwise minus the widest gap along
// those normals (<= 0), which is never more than the distance between them.
double Depth(const Rect& a, const Rect& b) {
  const Vec d = b.c - a.c;
  const Vec axes[4] = {a.u, {-a.u.y, a.u.x}, b.u, {-b.u.y, b.u.x}};
  double depth = kInf;
  for (const Vec& n : axes) {
    const double ra =
        a.half_length * std::fabs(Dot(a.u, n)) + a.half_width * std::fabs(Cross(a.u, n));
    const double rb =
        b.half_length * std::fabs(Dot(b.u, n)) + b.half_width * std::fabs(Cross(b.u, n));
    depth = std::min(depth, ra + rb - std::fabs(Dot(d, n)));
  }
  return depth;
}

// Depth(a, b), or minus the gap between their bounding circles when that
// already separates them (cheaper, and also never more than the distance).
double BoundedDepth(const Rect& a, const Rect& b) {
  const Vec d = b.c - a.c;
  const double reach = a.radius + b.radius;
  const double d2 = Dot(d, d);
  return d2 > reach * reach ? reach - std::sqrt(d2) : Depth(a, b);
}

using Piece = LanePathShape::Piece;
using Line = LanePathShape::Line;
Vec V(Point2 p) { return {p.x, p.y}; }

// The robot bodies for the front anywhere in [lo, hi].
struct Cell {
  double lo = 0.0, hi = 0.0;      // lane coordinates of the front [m]
  Rect point;                     // the body with the front at the cell's centre
  Rect grown;                     // contains the body for every front in the cell
  double grow = 0.0;              // how far `grown` reaches beyond `point` [m]
  int line = -1;                  // the straight line holding every body of the cell; -1: bends
  double t_lo = 0.0, t_hi = 0.0;  // front along that line at lo and hi [m]
  double mid() const { return 0.5 * (lo + hi); }
};

// Cell `index` of `level`: level 0 are the lane's cells, level k + 1 halves
// level k (children 2 i and 2 i + 1).
struct CellId {
  int level = 0;
  size_t index = 0;
  std::array<CellId, 2> Children() const {
    return {CellId{level + 1, 2 * index}, CellId{level + 1, 2 * index + 1}};
  }
  bool finest() const { return level == kFinestLevel; }
};

struct Chunk {
  size_t begin = 0, end = 0;          // cells [begin, end)
  double lo = 0.0, hi = 0.0;          // their x range
  double mid_lo = 0.0, mid_hi = 0.0;  // range of the cells' centres
  Rect hull;                          // contains every grown cell rectangle
  int line = -1;                      // common straight line of all its cells, or -1
  double t_lo = 0.0, t_hi = 0.0;
};

class LaneModel {
 public:
  LaneModel(const SumoLanePath& path, double length_m, double width_m)
      : id_(path.id),
        intersection_m_(path.intersection_length_m),
        shape_(Shape(path)),
        length_(length_m),
        width_(width_m),
        reach_(std::hypot(length_m, width_m / 2)),
        step_(std::min(kSampleStepM, length_m / 20)) {
    // Cell boundaries: a uniform grid that also holds every x where the front
    // or the back passes from one lane to the next, or where the back stops
    // being held at the RoI entry, so that within a cell both move linearly.
    std::vector<double> breaks{shape_.x_min(), shape_.x_max(), shape_.x_min() + length_};
    for (const Piece& p : shape_.pieces()) {
      breaks.push_back(p.x0);
      breaks.push_back(p.x0 + length_);
    }
    std::sort(breaks.begin(), breaks.end());
    std::vector<double> edges;
    for (const double b : breaks) {
      if (b < shape_.x_min() || b > shape_.x_max()) continue;
      if (!edges.empty() && b - edges.back() < 1e-9) continue;
      edges.push_back(b);
    }
    for (size_t k = 0; k + 1 < edges.size(); ++k) {
      const double span = edges[k + 1] - edges[k];
      const int n = std::max(1, static_cast<int>(std::ceil(span / step_ - 1e-9)));
      for (int i = 0; i < n; ++i) {
        const double lo = edges[k] + span * i / n;
        const double hi = i + 1 == n ? edges[k + 1] : edges[k] + span * (i + 1) / n;
        cells_.push_back(Evaluate(lo, hi));
      }
    }
    for (size_t b = 0; b < cells_.size(); b += kChunkCells) chunks_.push_back(MakeChunk(b));
  }

  int id() const { return id_; }
  double length() const { return length_; }
  double step() const { return step_; }
  double intersection_m() const { return intersection_m_; }
  const std::vector<Cell>& cells() const { return cells_; }
  const std::vector<Chunk>& chunks() const { return chunks_; }
  double LineMinFactor(int line) const { return shape_.lines()[line].min_factor; }

  // Computed when first asked for: only cells near overlaps are ever split.
  // References stay valid (the cache's nodes never move).
  const Cell& Get(CellId id) const {
    if (id.level == 0) return cells_[id.index];
    const std::uint64_t key = (static_cast<std::uint64_t>(id.level) << 56) | id.index;
    const auto it = split_.find(key);
    if (it != split_.end()) return it->second;
    const Cell& parent = Get({id.level - 1, id.index / 2});
    const double mid = parent.mid();
    const Cell c = id.index % 2 == 0 ? Evaluate(parent.lo, mid) : Evaluate(mid, parent.hi);
    return split_.emplace(key, c).first->second;
  }

 private:
  // The bodies for fronts in [lo, hi], which holds none of the breaks above
  // inside.
  Cell Evaluate(double lo, double hi) const {
    Cell c;
    c.lo = lo;
    c.hi = hi;
    const double mid = 0.5 * (lo + hi), half = 0.5 * (hi - lo);
    const double x0 = shape_.x_min();
    const bool back_held = hi - length_ <= x0;  // the back sits at the RoI entry
    const LanePathShape::Location front = shape_.At(mid, true);
    const LanePathShape::Location back = shape_.At(std::max(mid - length_, x0), true);
    const Vec chord = V(front.p) - V(back.p);
    const double chord_m = Norm(chord);
    Vec u;
    if (chord_m > 1e-12) {
      u = {chord.x / chord_m, chord.y / chord_m};
    } else {  // front at the back's position: SUMO takes the lane's direction
      const Vec ahead = V(shape_.At(mid + 1e-6, true).p) - V(front.p);
      u = {ahead.x / Norm(ahead), ahead.y / Norm(ahead)};
    }
    c.point.u = u;
    c.point.half_length = length_ / 2;
    c.point.half_width = width_ / 2;
    c.point.c = {front.p.x - u.x * length_ / 2, front.p.y - u.y * length_ / 2};
    c.point.Bound();

    const int f_lo = shape_.At(lo, true).line, f_hi = shape_.At(hi, false).line;
    const int b_lo = shape_.At(std::max(lo - length_, x0), true).line;
    const int b_hi = shape_.At(std::max(hi - length_, x0), back_held).line;
    const double front_move = front.factor * half;  // farthest the front gets from the centre's
    c.grown = c.point;
    if (f_lo >= 0 && f_lo == f_hi && f_lo == b_lo && f_lo == b_hi) {
      // One straight line under front and back over the whole cell: every
      // body of the cell is the centre one shifted along the line.
      c.line = f_lo;
      const Line& line = shape_.lines()[f_lo];
      c.t_lo = Dot(V(shape_.At(lo, true).p) - V(line.origin), V(line.dir));
      c.t_hi = Dot(V(shape_.At(hi, false).p) - V(line.origin), V(line.dir));
      c.grow = front_move;
      c.grown.half_length += c.grow;
    } else {
      // The chord front - back changes by at most both moves; it turns by at
      // most asin(change / chord), and a body point `reach_` from the front by
      // 2 reach sin(turn / 2) on top of the front's own move.
      const double back_move = back_held ? 0.0 : back.factor * half;
      const double change = front_move + back_move;
      const double turn = change < chord_m ? std::asin(change / chord_m) : std::numbers::pi;
      c.grow = front_move + 2 * reach_ * std::sin(turn / 2);
      c.grown.half_length += c.grow;
      c.grown.half_width += c.grow;
    }
    c.grown.Bound();
    return c;
  }

  Chunk MakeChunk(size_t begin) const {
    Chunk k;
    k.begin = begin;
    k.end = std::min(begin + kChunkCells, cells_.size());
    k.lo = cells_[k.begin].lo;
    k.hi = cells_[k.end - 1].hi;
    k.mid_lo = cells_[k.begin].mid();
    k.mid_hi = cells_[k.end - 1].mid();
    const Rect& centre = cells_[(k.begin + k.end) / 2].point;
    const Vec u = centre.u, n{-u.y, u.x};
    double a0 = kInf, a1 = -kInf, n0 = kInf, n1 = -kInf;
    k.line = cells_[k.begin].line;
    for (size_t i = k.begin; i < k.end; ++i) {
      const Rect& r = cells_[i].grown;
      const Vec rn{-r.u.y, r.u.x};
      for (const double sl : {-1.0, 1.0}) {
        for (const double sw : {-1.0, 1.0}) {
          const Vec p{r.c.x + sl * r.half_length * r.u.x + sw * r.half_width * rn.x,
                      r.c.y + sl * r.half_length * r.u.y + sw * r.half_width * rn.y};
          const double a = Dot(p - centre.c, u), b = Dot(p - centre.c, n);
          a0 = std::min(a0, a);
          a1 = std::max(a1, a);
          n0 = std::min(n0, b);
          n1 = std::max(n1, b);
        }
      }
      if (cells_[i].line != k.line) k.line = -1;
    }
    const double am = 0.5 * (a0 + a1), nm = 0.5 * (n0 + n1);
    k.hull.c = {centre.c.x + am * u.x + nm * n.x, centre.c.y + am * u.y + nm * n.y};
    k.hull.u = u;
    k.hull.half_length = 0.5 * (a1 - a0);
    k.hull.half_width = 0.5 * (n1 - n0);
    k.hull.Bound();
    if (k.line >= 0) {
      k.t_lo = cells_[k.begin].t_lo;
      k.t_hi = cells_[k.end - 1].t_hi;
    }
    return k;
  }

  int id_;
  double intersection_m_;
  static LanePathShape Shape(const SumoLanePath& path) {
    try {
      return LanePathShape(path);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(fmt::format("footprint clearances: {}", e.what()));
    }
  }

  LanePathShape shape_;
  double length_, width_;
  double reach_;  // farthest body point from the front [m]
  double step_;   // largest cell [m]
  std::vector<Cell> cells_;
  std::vector<Chunk> chunks_;
  mutable std::unordered_map<std::uint64_t, Cell> split_;
};

// Which cell of an undecided pair to halve: the one whose bodies spread more
// (0: a, 1: b; a on a tie), or -1 when both are as fine as the search goes.
int SideToSplit(CellId ia, const Cell& ca, CellId ib, const Cell& cb) {
  if (ia.finest() && ib.finest()) return -1;
  if (ib.finest()) return 0;
  if (ia.finest()) return 1;
  return cb.grow > ca.grow * (1 + 1e-9) ? 1 : 0;
}

// x range covered by cells found to overlap; extended, never shrunk.
struct Range {
  double lo = kInf, hi = -kInf;
  bool empty() const { return lo > hi; }
  bool Holds(const Cell& c) const { return lo <= c.lo && c.hi <= hi; }
  void Add(double a, double b) {
    lo = std::min(lo, a);
    hi = std::max(hi, b);
  }
};

// Calls visit(i, j) for every pair of level-0 cells of chunk pairs whose
// hulls are not separated and that `skip(ca, cb)` keeps.
template <typename Skip, typename Visit>
void ForNearCells(const LaneModel& a, const LaneModel& b, Skip skip, Visit visit) {
  for (const Chunk& ca : a.chunks()) {
    for (const Chunk& cb : b.chunks()) {
      if (skip(ca, cb) || BoundedDepth(ca.hull, cb.hull) <= kOverlapTolM) continue;
      for (size_t i = ca.begin; i < ca.end; ++i)
        for (size_t j = cb.begin; j < cb.end; ++j) visit(i, j);
    }
  }
}

// Conflicting lanes: x ranges of a and b that hold every position pair at
// which their bodies overlap. First the cell centres that do overlap give the
// ranges a start; then every cell pair not inside them both is split until
// its grown bodies are apart, or down to the finest cells, which join.
class ConflictProjection {
 public:
  ConflictProjection(const LaneModel& a, const LaneModel& b) : a_(a), b_(b) {
    const auto none = [](const Chunk&, const Chunk&) { return false; };
    ForNearCells(a, b, none, [&](size_t i, size_t j) {
      const Cell& x = a.cells()[i];
      const Cell& y = b.cells()[j];
      if (BoundedDepth(x.point, y.point) <= kOverlapTolM) return;
      ra_.Add(x.mid(), x.mid());
      rb_.Add(y.mid(), y.mid());
    });
    ForNearCells(
        a, b,
        [&](const Chunk& ca, const Chunk& cb) {
          return ra_.lo <= ca.lo && ca.hi <= ra_.hi && rb_.lo <= cb.lo && cb.hi <= rb_.hi;
        },
        [&](size_t i, size_t j) {
          Refine({0, i}, {0, j});
        });
  }
  const Range& range_a() const { return ra_; }
  const Range& range_b() const { return rb_; }

 private:
  void Refine(CellId ia, CellId ib) {
    const Cell& ca = a_.Get(ia);
    const Cell& cb = b_.Get(ib);
    if (ra_.Holds(ca) && rb_.Holds(cb)) return;
    if (BoundedDepth(ca.grown, cb.grown) <= kOverlapTolM) return;
    if (Depth(ca.point, cb.point) > kOverlapTolM) {
      ra_.Add(ca.mid(), ca.mid());
      rb_.Add(cb.mid(), cb.mid());
    }
    switch (Side(ia, ca, ib, cb)) {
      case 0:
        for (const CellId c : ia.Children()) Refine(c, ib);
        break;
      case 1:
        for (const CellId c : ib.Children()) Refine(ia, c);
        break;
      default:  // undecided at the finest cells: they may overlap
        ra_.Add(ca.lo, ca.hi);
        rb_.Add(cb.lo, cb.hi);
    }
  }

  // Which cell to halve (0: a, 1: b, -1: neither). With one cell inside its
  // range, only the other can widen its own: halve that one, unless the held
  // cell's spread is what keeps the pair undecided.
  int Side(CellId ia, const Cell& ca, CellId ib, const Cell& cb) const {
    const bool held_a = ra_.Holds(ca), held_b = rb_.Holds(cb);
    if (held_a == held_b) return SideToSplit(ia, ca, ib, cb);
    const int open = held_a ? 1 : 0;
    const bool open_finest = open == 0 ? ia.finest() : ib.finest();
    const bool held_finest = open == 0 ? ib.finest() : ia.finest();
    const double open_grow = open == 0 ? ca.grow : cb.grow;
    const double held_grow = open == 0 ? cb.grow : ca.grow;
    if (open_finest) return held_finest ? -1 : 1 - open;
    if (held_grow > 2 * open_grow && !held_finest) return 1 - open;
    return open;
  }

  const LaneModel& a_;
  const LaneModel& b_;
  Range ra_, rb_;
};

// Compatible lanes: proves the bodies apart for every position pair (each
// cell pair split until its grown bodies are apart), or finds an overlap.
struct CompatibleProof {
  double deepest = 0.0;  // deepest overlap of cell centres found [m], 0 if none
  double x_a = 0.0, x_b = 0.0;
  double undecided = 0.0;  // deepest grown overlap of finest cells not ruled out [m]
  bool apart() const { return deepest <= kOverlapTolM && undecided <= kOverlapTolM; }
};

class CompatibleSearch {
 public:
  CompatibleSearch(const LaneModel& a, const LaneModel& b) : a_(a), b_(b) {
    ForNearCells(
        a, b, [](const Chunk&, const Chunk&) { return false; },
        [&](size_t i, size_t j) {
          Refine({0, i}, {0, j});
        });
  }
  const CompatibleProof& result() const { return r_; }

 private:
  void Refine(CellId ia, CellId ib) {
    const Cell& ca = a_.Get(ia);
    const Cell& cb = b_.Get(ib);
    const double grown = BoundedDepth(ca.grown, cb.grown);
    if (grown <= kOverlapTolM) return;
    const double d = Depth(ca.point, cb.point);
    if (d > r_.deepest) {
      r_.deepest = d;
      r_.x_a = ca.mid();
      r_.x_b = cb.mid();
    }
    // An overlap is known: the pair fails, no need to look finer.
    if (r_.deepest > kOverlapTolM) return;
    switch (SideToSplit(ia, ca, ib, cb)) {
      case 0:
        for (const CellId c : ia.Children()) Refine(c, ib);
        break;
      case 1:
        for (const CellId c : ib.Children()) Refine(ia, c);
        break;
      default:
        r_.undecided = std::max(r_.undecided, grown);
    }
  }

  const LaneModel& a_;
  const LaneModel& b_;
  CompatibleProof r_;
};

// Followers on one lane: the largest gap x_j - L - x_i >= 0 at which the
// leader's (j) and the follower's (i) bodies can overlap; the same two passes
// as ConflictProjection.
class FollowerGap {
 public:
  explicit FollowerGap(const LaneModel& lane) : lane_(lane) {
    const auto& chunks = lane.chunks();
    for (const bool refine : {false, true}) {
      for (size_t k = 0; k < chunks.size(); ++k) {
        for (size_t i = 0; i <= k; ++i) {
          const Chunk& lead = chunks[k];
          const Chunk& follow = chunks[i];
          if (MaxGap(lead.hi, follow.lo) <= gap_) continue;
          if (lead.line >= 0 && lead.line == follow.line) {
            if (refine) OnOneLine(lead.line, lead.hi, lead.t_lo, follow.lo, follow.t_hi);
            continue;
          }
          if (BoundedDepth(lead.hull, follow.hull) <= kOverlapTolM) continue;
          for (size_t a = lead.begin; a < lead.end; ++a) {
            for (size_t b = follow.begin; b < follow.end; ++b) {
              if (refine) {
                Refine({0, a}, {0, b});
                continue;
              }
              const Cell& l = lane.cells()[a];
              const Cell& f = lane.cells()[b];
              const double gap = l.mid() - f.mid() - lane.length();
              const bool one_line = l.line >= 0 && l.line == f.line;  // OnOneLine's case
              if (gap > gap_ && !one_line && Depth(l.point, f.point) > kOverlapTolM) gap_ = gap;
            }
          }
        }
      }
    }
  }
  double gap() const { return gap_; }

 private:
  double MaxGap(double lead_hi, double follow_lo) const {
    return lead_hi - follow_lo - lane_.length();
  }

  // Bodies on one straight line overlap (deeper than the tolerance) iff their
  // fronts are less than L - tol apart along it; with lane positions scaled
  // by at least f to shape lengths that is a gap below (L - tol) / f - L.
  void OnOneLine(int line, double lead_hi, double lead_t_lo, double follow_lo, double follow_t_hi) {
    const double len = lane_.length();
    if (lead_t_lo - follow_t_hi >= len - kOverlapTolM) return;
    const double f = lane_.LineMinFactor(line);
    const double most = f > 0 ? (len - kOverlapTolM) / f - len : kInf;
    gap_ = std::max(gap_, std::min(MaxGap(lead_hi, follow_lo), most));
  }

  void Refine(CellId il, CellId jf) {
    const Cell& lead = lane_.Get(il);
    const Cell& follow = lane_.Get(jf);
    if (MaxGap(lead.hi, follow.lo) <= gap_) return;
    if (lead.line >= 0 && lead.line == follow.line) {
      OnOneLine(lead.line, lead.hi, lead.t_lo, follow.lo, follow.t_hi);
      return;
    }
    if (BoundedDepth(lead.grown, follow.grown) <= kOverlapTolM) return;
    const double gap = lead.mid() - follow.mid() - lane_.length();
    if (gap > gap_ && Depth(lead.point, follow.point) > kOverlapTolM) gap_ = gap;
    // Larger gaps first (the leader's upper half, the follower's lower one):
    // they leave the rest prunable.
    switch (SideToSplit(il, lead, jf, follow)) {
      case 0:
        for (const CellId c : {il.Children()[1], il.Children()[0]}) Refine(c, jf);
        break;
      case 1:
        for (const CellId c : jf.Children()) Refine(il, c);
        break;
      default:
        gap_ = MaxGap(lead.hi, follow.lo);
    }
  }

  const LaneModel& lane_;
  double gap_ = 0.0;
};

// The deepest overlap of cell centres over the level-0 cell pairs that
// `allowed` admits (`chunk_allowed`: some pair of the chunks may be), by
// branch and bound on the chunk hulls and grown cells.
template <typename Allowed, typename ChunkAllowed>
PairFootprintOverlap Deepest(const LaneModel& a, const LaneModel& b, Allowed allowed,
                             ChunkAllowed chunk_allowed) {
  PairFootprintOverlap w;
  const auto best = [&] { return std::max(w.before_m, kOverlapTolM); };
  for (const Chunk& ca : a.chunks()) {
    for (const Chunk& cb : b.chunks()) {
      if (!chunk_allowed(ca, cb) || BoundedDepth(ca.hull, cb.hull) <= best()) continue;
      for (size_t i = ca.begin; i < ca.end; ++i) {
        for (size_t j = cb.begin; j < cb.end; ++j) {
          const Cell& x = a.cells()[i];
          const Cell& y = b.cells()[j];
          if (!allowed(x, y) || BoundedDepth(x.grown, y.grown) <= best()) continue;
          const double d = Depth(x.point, y.point);
          if (d > best()) {
            w.before_m = d;
            w.before_x_a_m = x.mid();
            w.before_x_b_m = y.mid();
          }
        }
      }
    }
  }
  return w;
}

// The largest separating-axis value of cell centres' bodies (> 0: overlap,
// <= 0: minus the widest separating gap) over all level-0 cell pairs, by
// branch and bound. A body inside a rectangle of the same heading has at most
// its value on the same axes (a cell's body in its grown rectangle; a
// straight chunk's bodies in its hull). One apart from a rectangle of another
// heading by a gap g along an edge normal is at least g away, and so has a
// value of at most -g / sqrt(2): the closest direction between two
// rectangles is within 45 degrees of an edge normal of one of them.
PairFootprintOverlap Closest(const LaneModel& a, const LaneModel& b) {
  // At least the value of any body inside A against any inside B. Apart
  // bounding circles leave a gap no wider than the distance.
  const auto most = [](const Rect& ra, const Rect& rb, bool same_heading) {
    const Vec d = rb.c - ra.c;
    const double reach = ra.radius + rb.radius;
    const double d2 = Dot(d, d);
    if (d2 > reach * reach) return (reach - std::sqrt(d2)) / std::numbers::sqrt2;
    const double v = Depth(ra, rb);
    return v > 0 || same_heading ? v : v / std::numbers::sqrt2;
  };
  PairFootprintOverlap w;
  // A first guess from the chunks' middle cells makes the bound bite early.
  double best = -kInf;
  for (const Chunk& ca : a.chunks()) {
    for (const Chunk& cb : b.chunks()) {
      const Cell& x = a.cells()[(ca.begin + ca.end) / 2];
      const Cell& y = b.cells()[(cb.begin + cb.end) / 2];
      const double d = Depth(x.point, y.point);
      if (d <= best) continue;
      best = d;
      w.before_x_a_m = x.mid();
      w.before_x_b_m = y.mid();
    }
  }
  for (const Chunk& ca : a.chunks()) {
    for (const Chunk& cb : b.chunks()) {
      if (most(ca.hull, cb.hull, ca.line >= 0 && cb.line >= 0) <= best) continue;
      for (size_t i = ca.begin; i < ca.end; ++i) {
        for (size_t j = cb.begin; j < cb.end; ++j) {
          const Cell& x = a.cells()[i];
          const Cell& y = b.cells()[j];
          if (most(x.grown, y.grown, true) <= best) continue;
          const double d = Depth(x.point, y.point);
          if (d > best) {
            best = d;
            w.before_x_a_m = x.mid();
            w.before_x_b_m = y.mid();
          }
        }
      }
    }
  }
  w.closest_m = best;
  w.before_m = w.after_m = std::max(0.0, best);
  return w;
}

struct Zone {
  double lo = 0.0, hi = 0.0;  // open interval of front positions [m]
  bool Inside(double x) const { return x > lo && x < hi; }
  // Every cell centre of the chunk is inside.
  bool Holds(const Chunk& c) const { return Inside(c.mid_lo) && Inside(c.mid_hi); }
};

PairFootprintOverlap DeepestConflict(const LaneModel& a, const LaneModel& b, Zone za, Zone zb) {
  return Deepest(
      a, b,
      [&](const Cell& x, const Cell& y) { return !(za.Inside(x.mid()) && zb.Inside(y.mid())); },
      [&](const Chunk& x, const Chunk& y) { return !(za.Holds(x) && zb.Holds(y)); });
}

PairFootprintOverlap DeepestFollowing(const LaneModel& l, double min_gap) {
  const double len = l.length();
  return Deepest(
      l, l,
      [&](const Cell& lead, const Cell& follow) {
        return lead.mid() - follow.mid() - len >= min_gap;
      },
      [&](const Chunk& lead, const Chunk& follow) {
        if (lead.mid_hi - follow.mid_lo - len < min_gap) return false;
        // One straight line, lane positions at least shape lengths: never.
        return !(lead.line >= 0 && lead.line == follow.line && l.LineMinFactor(lead.line) >= 1);
      });
}

}  // namespace

FootprintClearances ComputeFootprintClearances(const SumoIntersection& net, double robot_length_m,
                                               double robot_width_m,
                                               const volatile std::sig_atomic_t* interrupted) {
  if (!(robot_length_m > 0) || !std::isfinite(robot_length_m) || !(robot_width_m > 0) ||
      !std::isfinite(robot_width_m))
    throw std::invalid_argument(fmt::format(
        "footprint clearances: robot length and width must be positive, got {} m x {} m",
        robot_length_m, robot_width_m));
  if (net.paths.empty()) throw std::invalid_argument("footprint clearances: no lanes");
  std::vector<LaneModel> lanes;
  lanes.reserve(net.paths.size());
  for (const SumoLanePath& p : net.paths) lanes.emplace_back(p, robot_length_m, robot_width_m);

  FootprintClearances out;
  out.robot_length_m = robot_length_m;
  out.robot_width_m = robot_width_m;
  out.sample_step_m = lanes.front().step();
  out.resolution_m = out.sample_step_m / (1 << kFinestLevel);
  out.worst_compatible_overlap_m = -kInf;

  // Compatible lanes first: if their robots can touch, no padding helps.
  const size_t n = lanes.size();
  for (size_t i = 0; i < n; ++i) {
    ThrowIfInterrupted(interrupted);
    for (size_t j = i + 1; j < n; ++j) {
      const LaneModel& a = lanes[i];
      const LaneModel& b = lanes[j];
      if (net.geometry.Conflict(a.id(), b.id())) continue;
      const CompatibleProof proof = CompatibleSearch(a, b).result();
      if (proof.deepest > kOverlapTolM)
        throw std::invalid_argument(fmt::format(
            "footprint clearances: lanes {} and {} do not conflict, but robots {} m x {} m on "
            "them overlap by {:.6f} m (fronts at x = {:.4f} m and {:.4f} m); the robots must be "
            "narrower or the lanes must conflict",
            a.id(), b.id(), robot_length_m, robot_width_m, proof.deepest, proof.x_a, proof.x_b));
      if (!proof.apart())
        throw std::invalid_argument(fmt::format(
            "footprint clearances: lanes {} and {} do not conflict, but robots {} m x {} m on "
            "them come within {} m of each other and may overlap by up to {:.6f} m; the robots "
            "must be narrower or the lanes must conflict",
            a.id(), b.id(), robot_length_m, robot_width_m, out.resolution_m, proof.undecided));
    }
  }

  std::vector<Range> reach(n);  // where each lane's bodies meet a conflicting lane's
  for (size_t i = 0; i < n; ++i) {
    ThrowIfInterrupted(interrupted);
    for (size_t j = i + 1; j < n; ++j) {
      if (!net.geometry.Conflict(lanes[i].id(), lanes[j].id())) continue;
      const ConflictProjection proj(lanes[i], lanes[j]);
      if (proj.range_a().empty()) continue;
      reach[i].Add(proj.range_a().lo, proj.range_a().hi);
      reach[j].Add(proj.range_b().lo, proj.range_b().hi);
    }
  }

  std::vector<Zone> plain(n), padded(n);
  for (size_t i = 0; i < n; ++i) {
    const LaneModel& l = lanes[i];
    LaneClearance c;
    c.lane = l.id();
    const double zone_end = l.intersection_m() + robot_length_m;
    if (!reach[i].empty()) {
      c.entry_padding_m = std::max(0.0, -reach[i].lo);
      c.exit_padding_m = std::max(0.0, reach[i].hi - zone_end);
    }
    c.rear_end_clearance_m = FollowerGap(l).gap();
    out.lanes.push_back(c);
    plain[i] = {0.0, zone_end};
    padded[i] = {-c.entry_padding_m, zone_end + c.exit_padding_m};
  }

  // What the clearances change: the deepest overlaps the model allows without
  // and with them, pair by pair.
  for (size_t i = 0; i < n; ++i) {
    ThrowIfInterrupted(interrupted);
    for (size_t j = i + 1; j < n; ++j) {
      const LaneModel& a = lanes[i];
      const LaneModel& b = lanes[j];
      PairFootprintOverlap p;
      if (net.geometry.Conflict(a.id(), b.id())) {
        p = DeepestConflict(a, b, plain[i], plain[j]);
        p.after_m = DeepestConflict(a, b, padded[i], padded[j]).before_m;
        p.relation = FootprintRelation::kConflicting;
      } else {
        p = Closest(a, b);
        p.relation = FootprintRelation::kCompatible;
        if (p.closest_m > out.worst_compatible_overlap_m) {
          out.worst_compatible_overlap_m = p.closest_m;
          out.worst_compatible_lane_a = a.id();
          out.worst_compatible_lane_b = b.id();
        }
      }
      p.lane_a = a.id();
      p.lane_b = b.id();
      out.pairs.push_back(p);
    }
  }
  for (size_t i = 0; i < n; ++i) {
    PairFootprintOverlap p = DeepestFollowing(lanes[i], 0.0);
    p.after_m = DeepestFollowing(lanes[i], out.lanes[i].rear_end_clearance_m).before_m;
    p.lane_a = p.lane_b = lanes[i].id();
    p.relation = FootprintRelation::kFollowing;
    out.pairs.push_back(p);
  }
  return out;
}

void ApplyFootprintClearances(SumoIntersection& net, const FootprintClearances& clearances) {
  std::vector<LaneGeometry> lanes = net.geometry.lanes();
  for (LaneGeometry& g : lanes) {
    const auto path = std::find_if(net.paths.begin(), net.paths.end(),
                                   [&](const SumoLanePath& p) { return p.id == g.id; });
    const auto c = std::find_if(clearances.lanes.begin(), clearances.lanes.end(),
                                [&](const LaneClearance& l) { return l.lane == g.id; });
    if (path == net.paths.end() || c == clearances.lanes.end())
      throw std::invalid_argument(
          fmt::format("footprint clearances: none for lane {} of the network", g.id));
    const double d = path->approach_length_m - c->entry_padding_m;
    if (!(d > 0))
      throw std::invalid_argument(fmt::format(
          "footprint clearances: lane {}: the conflict zone, padded by {} m, starts at the RoI "
          "entry (approach {} m); the approach lane is too short for these robots",
          g.id, c->entry_padding_m, path->approach_length_m));
    g.approach_length_m = d;
    g.intersection_length_m = path->intersection_length_m + c->entry_padding_m + c->exit_padding_m;
    g.exit_length_m = path->exit_length_m - c->exit_padding_m;
    g.zone_entry_offset_m = c->entry_padding_m;
    g.rear_end_clearance_m = c->rear_end_clearance_m;
  }
  net.geometry = Geometry(std::move(lanes));
}

}  // namespace intman
