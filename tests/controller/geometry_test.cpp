// The intersection geometry (geometry.hpp): what it accepts, what it refuses
// with a message naming the lane, and the conflict relation c(i, j) of (1).
#include "intman/geometry.hpp"

#include <gtest/gtest.h>

#include "fixtures.hpp"

namespace intman {
namespace {

LaneGeometry Lane(int id, std::vector<int> conflicts) {
  LaneGeometry l;
  l.id = id;
  l.approach_length_m = 7.0;
  l.intersection_length_m = 2.8;
  l.exit_length_m = 7.0;
  l.width_m = 0.7;
  l.conflicts = std::move(conflicts);
  return l;
}

std::string Refusal(std::vector<LaneGeometry> lanes) {
  try {
    Geometry g(std::move(lanes));
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(Geometry, ConflictIsSymmetricAndNeverReflexive) {
  const Geometry g = testing::PaperGeometry();
  EXPECT_EQ(g.num_lanes(), 8);
  int pairs = 0;
  for (const LaneGeometry& a : g.lanes())
    for (const LaneGeometry& b : g.lanes()) {
      EXPECT_EQ(g.Conflict(a.id, b.id), g.Conflict(b.id, a.id)) << a.id << "," << b.id;
      pairs += g.Conflict(a.id, b.id);
    }
  for (const LaneGeometry& a : g.lanes()) EXPECT_FALSE(g.Conflict(a.id, a.id));
  EXPECT_EQ(pairs, 2 * 16);  // docs/design.md §2.4: four conflicts per lane
  EXPECT_TRUE(g.Conflict(1, 3));
  EXPECT_FALSE(g.Conflict(1, 2));
  EXPECT_TRUE(g.has_lane(8));
  EXPECT_FALSE(g.has_lane(9));
  EXPECT_THROW(g.lane(9), std::out_of_range);
  EXPECT_DOUBLE_EQ(g.lane(2).intersection_length_m, 2.475);
}

TEST(Geometry, RefusesAnInconsistentDescriptionNamingTheLane) {
  EXPECT_NE(Refusal({}).find("no lanes"), std::string::npos);
  EXPECT_NE(Refusal({Lane(0, {})}).find("positive"), std::string::npos);
  EXPECT_NE(Refusal({Lane(1, {}), Lane(1, {})}).find("duplicate lane id 1"), std::string::npos);
  LaneGeometry short_lane = Lane(1, {});
  short_lane.intersection_length_m = 0.0;
  EXPECT_NE(Refusal({short_lane}).find("lane 1"), std::string::npos);
  // A conflict listed on one side only, with an unknown lane, or with itself.
  EXPECT_NE(Refusal({Lane(1, {2}), Lane(2, {})}).find("lanes 1 and 2 is not symmetric"),
            std::string::npos);
  EXPECT_NE(Refusal({Lane(1, {3}), Lane(2, {})}).find("unknown lane 3"), std::string::npos);
  EXPECT_NE(Refusal({Lane(1, {1})}).find("lane 1 conflicts with itself"), std::string::npos);
  EXPECT_EQ(Refusal({Lane(1, {2}), Lane(2, {1})}), "");
}

}  // namespace
}  // namespace intman
