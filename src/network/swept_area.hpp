#pragma once
// The area a robot as wide as its lane sweeps while its centre follows a
// polyline (docs/design.md §2.2: two lanes conflict iff these areas overlap inside the
// intersection). Modelled as one oriented rectangle per polyline segment plus
// a disc at every interior vertex, which fills the wedge left open on the
// outside of a bend; overlap is decided exactly for that union by the
// separating-axis test.
#include <vector>

namespace intman {

struct Point2 {
  double x = 0.0;  // [m], network frame
  double y = 0.0;  // [m], network frame
};
using Polyline = std::vector<Point2>;

class SweptArea {
 public:
  SweptArea() = default;

  // Adds the area swept along `piece` (>= 2 points) by a body of half width
  // `half_width_m` [m]. A disc is put at every interior vertex, and at the first
  // (last) point too when `joined_at_start` (`joined_at_end`) says the path
  // continues there in another piece, e.g. a chain of internal lanes.
  void AddPiece(const Polyline& piece, double half_width_m, bool joined_at_start = false,
                bool joined_at_end = false);

  // True iff the areas overlap by more than `tolerance_m` [m]: every
  // rectangle and disc is shrunk by it first, so areas that only touch at
  // their edges (up to coordinate rounding) do not overlap.
  bool Overlaps(const SweptArea& other, double tolerance_m) const;

  bool empty() const { return rects_.empty() && discs_.empty(); }

 private:
  struct Rect {
    Point2 centre;
    Point2 along;              // unit vector along the segment
    double half_length = 0.0;  // [m]
    double half_width = 0.0;   // [m]
  };
  struct Disc {
    Point2 centre;
    double radius = 0.0;  // [m]
  };
  static bool Overlap(const Rect& a, const Rect& b, double tol);
  static bool Overlap(const Rect& a, const Disc& b, double tol);
  static bool Overlap(const Disc& a, const Disc& b, double tol);

  std::vector<Rect> rects_;
  std::vector<Disc> discs_;
};

}  // namespace intman
