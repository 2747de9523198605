// GeometryToJson: docs/design.md §10.2's geometry.json form, from the warehouse network.
#include "network/geometry_json.hpp"

#include <gtest/gtest.h>

#include "fixtures.hpp"
#include "network/sumo_network.hpp"
#include "run_helpers.hpp"

namespace intman {
namespace {

TEST(GeometryJson, WarehouseRoundTripsThroughJson) {
  const Geometry g = LoadSumoNetwork(intman::testing::WarehouseNetwork().string());
  const std::string text = GeometryToJson(g);
  ASSERT_FALSE(text.empty());
  EXPECT_EQ(text.back(), '\n');
  const nlohmann::json j = nlohmann::json::parse(text);
  ASSERT_TRUE(j.contains("lanes"));
  ASSERT_EQ(j["lanes"].size(), 8u);
  for (size_t k = 0; k < 8; ++k) {
    const auto& l = j["lanes"][k];
    const LaneGeometry& expected = g.lanes()[k];
    EXPECT_EQ(l["id"].get<int>(), expected.id);
    EXPECT_DOUBLE_EQ(l["approach_length"].get<double>(), expected.approach_length_m);
    EXPECT_DOUBLE_EQ(l["intersection_length"].get<double>(), expected.intersection_length_m);
    EXPECT_DOUBLE_EQ(l["exit_length"].get<double>(), expected.exit_length_m);
    EXPECT_EQ(l["conflicts"].get<std::vector<int>>(), expected.conflicts);
    EXPECT_EQ(l["incoming_lane"].get<std::string>(), expected.incoming_lane);
    EXPECT_EQ(l["internal_lane"].get<std::string>(), expected.internal_lane);
    EXPECT_EQ(l["outgoing_lane"].get<std::string>(), expected.outgoing_lane);
    EXPECT_DOUBLE_EQ(l["width"].get<double>(), expected.width_m);
    EXPECT_EQ(l["speed_limit"].get<double>(), 1.5);  // every lane of the warehouse
  }
  EXPECT_EQ(j["lanes"][0]["conflicts"], nlohmann::json::parse("[3, 6, 7, 8]"));
}

TEST(GeometryJson, SpeedLimitOnlyWhereTheNetworkSetsOne) {
  const nlohmann::json j = GeometryToJsonValue(intman::testing::PaperGeometry());
  ASSERT_EQ(j["lanes"].size(), 8u);
  for (const auto& l : j["lanes"]) EXPECT_FALSE(l.contains("speed_limit")) << l.dump();
}

}  // namespace
}  // namespace intman
