// SweptArea: overlap of robot-wide corridors along polylines.
#include "network/swept_area.hpp"

#include <gtest/gtest.h>

namespace intman {
namespace {

constexpr double kTol = 1e-3;

SweptArea Corridor(const Polyline& line, double half_width) {
  SweptArea a;
  a.AddPiece(line, half_width);
  return a;
}

TEST(SweptArea, CrossingCorridorsOverlap) {
  const SweptArea a = Corridor({{-1, 0}, {1, 0}}, 0.1);
  const SweptArea b = Corridor({{0, -1}, {0, 1}}, 0.1);
  EXPECT_TRUE(a.Overlaps(b, kTol));
  EXPECT_TRUE(b.Overlaps(a, kTol));
}

TEST(SweptArea, CorridorsTouchingAlongAnEdgeDoNotOverlap) {
  // Opposite straight lanes of a one-lane road: centre lines one width apart.
  const SweptArea a = Corridor({{-0.35, 0.7}, {-0.35, -0.7}}, 0.35);
  const SweptArea b = Corridor({{0.35, -0.7}, {0.35, 0.7}}, 0.35);
  EXPECT_FALSE(a.Overlaps(b, kTol));
  // ... even with the last digit of a 2-decimal coordinate rounded the wrong way.
  const SweptArea c = Corridor({{0.345, -0.7}, {0.345, 0.7}}, 0.35);
  EXPECT_FALSE(a.Overlaps(c, 0.005));
  // But a real overlap of a centimetre counts.
  const SweptArea d = Corridor({{0.34, -0.7}, {0.34, 0.7}}, 0.35);
  EXPECT_TRUE(a.Overlaps(d, kTol));
}

TEST(SweptArea, RotatedRectanglesSeparatedOnlyByTheirOwnAxes) {
  // Diagonal corridor whose bounding box overlaps the other's but whose area does not.
  const SweptArea a = Corridor({{0, 0}, {1, 1}}, 0.05);
  const SweptArea b = Corridor({{0.6, 0.1}, {0.9, 0.1}}, 0.05);
  EXPECT_FALSE(a.Overlaps(b, kTol));
  const SweptArea c = Corridor({{0.6, 0.55}, {0.9, 0.55}}, 0.05);
  EXPECT_TRUE(a.Overlaps(c, kTol));
}

TEST(SweptArea, DiscFillsTheOutsideOfABend) {
  // An L-shaped corridor; a small probe sits in the corner wedge that the two
  // rectangles leave open but a body turning the corner sweeps.
  const SweptArea bend = Corridor({{-1, 0}, {0, 0}, {0, 1}}, 0.3);
  const SweptArea probe = Corridor({{0.15, -0.15}, {0.16, -0.16}}, 0.02);
  EXPECT_TRUE(bend.Overlaps(probe, kTol));
  SweptArea rectangles_only;
  rectangles_only.AddPiece({{-1, 0}, {0, 0}}, 0.3);
  rectangles_only.AddPiece({{0, 0}, {0, 1}}, 0.3);
  EXPECT_FALSE(rectangles_only.Overlaps(probe, kTol));
  SweptArea joined;
  joined.AddPiece({{-1, 0}, {0, 0}}, 0.3, false, true);
  joined.AddPiece({{0, 0}, {0, 1}}, 0.3, true, false);
  EXPECT_TRUE(joined.Overlaps(probe, kTol));
}

TEST(SweptArea, FarApartAndEmpty) {
  const SweptArea a = Corridor({{0, 0}, {1, 0}}, 0.1);
  EXPECT_FALSE(a.Overlaps(Corridor({{0, 5}, {1, 5}}, 0.1), kTol));
  EXPECT_FALSE(a.Overlaps(SweptArea(), kTol));
  EXPECT_TRUE(SweptArea().empty());
}

}  // namespace
}  // namespace intman
