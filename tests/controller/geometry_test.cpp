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

// Several movements per lane (docs/design.md §18.6): lane paths that begin on
// one incoming lane share its approach, paths that end on one outgoing lane
// share that exit; the shifts take a point between their coordinates.
TEST(Geometry, LanePathsOnOneNetworkLaneShareItsApproachOrExit) {
  // 1 straight and 2 turning from "in_0" (the turn's padded zone starts 0.3 m
  // earlier), 3 from "in_1" turning onto 1's exit "out_0"; 4 alone.
  LaneGeometry straight = Lane(1, {2, 3}), turn = Lane(2, {1}), merge = Lane(3, {1}),
               alone = Lane(4, {});
  straight.incoming_lane = turn.incoming_lane = "in_0";
  merge.incoming_lane = "in_1";
  alone.incoming_lane = "in_2";
  straight.outgoing_lane = merge.outgoing_lane = "out_0";
  turn.outgoing_lane = "out_1";
  turn.zone_entry_offset_m = 0.3;
  turn.approach_length_m = 7.0 - 0.3;
  turn.intersection_length_m = 2.5;
  merge.intersection_length_m = 3.9;
  merge.exit_length_m = 6.6;
  const Geometry g({straight, turn, merge, alone});
  EXPECT_TRUE(g.SharesApproach(1, 2));
  EXPECT_TRUE(g.SharesApproach(2, 1));
  EXPECT_FALSE(g.SharesApproach(1, 3));
  EXPECT_TRUE(g.SharesApproach(4, 4));
  EXPECT_TRUE(g.SharesExit(1, 3));
  EXPECT_FALSE(g.SharesExit(1, 2));
  EXPECT_FALSE(g.SharesExit(4, 1));  // no outgoing lane named: shares with no other
  // The incoming lane's start is x = -7 on 1 and x = -6.7 on 2.
  EXPECT_DOUBLE_EQ(-7.0 + g.ApproachShift(2, 1), -6.7);
  EXPECT_DOUBLE_EQ(-6.7 + g.ApproachShift(1, 2), -7.0);
  EXPECT_DOUBLE_EQ(9.8 + g.ApproachShift(1, 1), 9.8);
  EXPECT_THROW(g.ApproachShift(1, 3), std::invalid_argument);

  // Paths that share a lane must conflict, and one approach has one length.
  LaneGeometry apart = turn;
  apart.conflicts.clear();
  straight.conflicts = {3};
  EXPECT_NE(Refusal({straight, apart, merge})
                .find("lanes 1 and 2 share approach 'in_0' but do "
                      "not conflict"),
            std::string::npos);
  straight.conflicts = {2};
  merge.conflicts.clear();
  EXPECT_NE(Refusal({straight, turn, merge})
                .find("lanes 1 and 3 share exit 'out_0' but do not "
                      "conflict"),
            std::string::npos);
  LaneGeometry longer = turn;
  longer.approach_length_m = 7.5;
  EXPECT_NE(Refusal({straight, longer})
                .find("lanes 1 and 2 share approach 'in_0' but not its "
                      "length"),
            std::string::npos);
}

}  // namespace
}  // namespace intman
