// Routes on a network of junctions (network/network.hpp): on one junction
// the Network forms read and write exactly what the one-intersection forms
// do, messages included; on two junctions a route of any number of edges
// becomes one leg per junction crossed, and a route that is not connected is
// refused in one line naming the route and its first break.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "chain_network.hpp"
#include "demand/route_file.hpp"
#include "run_helpers.hpp"
#include "util/input_error.hpp"

namespace intman {
namespace {

namespace fs = std::filesystem;
using intman::testing::FreshTempDir;
using intman::testing::TwoJunctionChain;
using intman::testing::WarehouseNetwork;

const Network& Warehouse() {
  static const Network network = LoadNetwork(WarehouseNetwork().string());
  return network;
}

const Network& Chain() {
  static const Network network =
      LoadNetwork(TwoJunctionChain().string(), {.several_junctions = true});
  return network;
}

fs::path Write(const std::string& name, const std::string& body) {
  const fs::path file = FreshTempDir("route_network_" + name) / "r.rou.xml";
  std::ofstream(file, std::ios::binary)
      << "<routes>\n"
      << R"(    <vType id="t" length="0.75" accel="2" decel="2" maxSpeed="1.5"/>)"
      << "\n"
      << body << "</routes>\n";
  return file;
}

template <typename Net>
std::string ErrorOf(const fs::path& file, const Net& net) {
  try {
    ReadVehicleRouteFile(file.string(), net, ScenarioConfig{});
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

ScenarioConfig Scenario() {
  ScenarioConfig sc;
  sc.name = "route_network_test";
  sc.seed = 4;
  sc.timing.duration_s = 120;
  return sc;
}

TEST(RouteNetwork, OneJunctionNetworkIsTheIntersectionBytewise) {
  const ScenarioConfig sc = Scenario();
  const SumoIntersection& c = Warehouse().junctions.front();
  const std::vector<TentativeRobot> stream = LoadStream(sc, Warehouse());
  ASSERT_FALSE(stream.empty());
  for (const TentativeRobot& r : stream)
    EXPECT_EQ(r.route, (std::vector<RouteLeg>{{"c", r.params.lane}})) << r.params.id;
  const std::string text = VehicleRouteFileText(sc, Warehouse(), stream);
  EXPECT_EQ(text, VehicleRouteFileText(sc, c, stream));
  const fs::path file = FreshTempDir("route_network_one") / "r.rou.xml";
  std::ofstream(file, std::ios::binary) << text;
  const std::vector<TentativeRobot> back = ReadVehicleRouteFile(file.string(), Warehouse(), sc);
  ASSERT_EQ(back.size(), stream.size());
  for (size_t i = 0; i < back.size(); ++i) {
    EXPECT_EQ(back[i].params.lane, stream[i].params.lane);
    EXPECT_EQ(back[i].route, stream[i].route);
    EXPECT_EQ(back[i].t_tentative, stream[i].t_tentative);
  }
}

TEST(RouteNetwork, OneJunctionRoutesAreStillApproachAndExit) {
  const fs::path file = Write("long", R"(    <route id="x" edges="n_in s_out s_in"/>)"
                                      "\n");
  const std::string expected =
      file.string() +
      ":3: route 'x': edges: expected 'n_in EXIT' with EXIT one of e_out, s_out (a path through "
      "junction 'c'), got 'n_in s_out s_in'";
  EXPECT_EQ(ErrorOf(file, Warehouse()), expected);
  EXPECT_EQ(ErrorOf(file, Warehouse().junctions.front()), expected);
}

TEST(RouteNetwork, ARouteOfThreeEdgesHasOneLegPerJunctionCrossed) {
  const fs::path file = Write("three", R"(    <route id="x" edges="wa ab be"/>
    <vehicle id="r1" type="t" route="x" depart="1" departLane="0"/>
    <vehicle id="r2" type="t" depart="2" departLane="0"><route edges="nb bs"/></vehicle>
    <vehicle id="r3" type="t" depart="3" departLane="0"><route edges="wa ab"/></vehicle>
)");
  const auto robots = ReadVehicleRouteFile(file.string(), Chain(), ScenarioConfig{});
  ASSERT_EQ(robots.size(), 3u);
  EXPECT_EQ(robots[0].params.lane, 2);
  EXPECT_EQ(robots[0].route, (std::vector<RouteLeg>{{"A", 2}, {"B", 2}}));
  EXPECT_EQ(robots[1].params.lane, 1);
  EXPECT_EQ(robots[1].route, (std::vector<RouteLeg>{{"B", 1}}));
  // A route may end on the next junction's approach: it crosses A only.
  EXPECT_EQ(robots[2].route, (std::vector<RouteLeg>{{"A", 2}}));
  EXPECT_EQ(RouteEdges(Chain(), robots[0].route), (std::vector<std::string>{"wa", "ab", "be"}));
}

struct Broken {
  std::string edges;
  std::string message;  // after "PATH:3: route 'x': edges: "
};

TEST(RouteNetwork, ARouteNotConnectedIsRefusedInOneLineNamingItsFirstBreak) {
  for (const Broken& b : std::vector<Broken>{
           {"wa ab bs",
            "not connected after edge 2 'ab': the route goes on to 'bs', but through junction 'B' "
            "its lanes lead to be (route 'wa ab bs')"},
           {"na as bs",
            "not connected after edge 2 'as': the route goes on to 'bs', but no managed junction "
            "follows it (route 'na as bs')"},
           {"wa ab be wa",
            "not connected after edge 3 'be': the route goes on to 'wa', but no managed junction "
            "follows it (route 'wa ab be wa')"},
           {"wa be",
            "expected 'wa EXIT' with EXIT one of ab (a path through junction 'A'), got 'wa be'"},
           {"wa", "expected 'wa EXIT' with EXIT one of ab (a path through junction 'A'), got 'wa'"},
           {"be ab",
            "'be' is not an approach of a managed junction of the network (approaches: ab, na, "
            "nb, wa)"},
       }) {
    const fs::path file = Write("broken", "    <route id=\"x\" edges=\"" + b.edges + "\"/>\n");
    EXPECT_EQ(ErrorOf(file, Chain()), file.string() + ":3: route 'x': edges: " + b.message);
  }
}

// Each next leg is on the lane the previous one ends on: from wa the robot
// reaches B on ab_0, which goes on to be, not to bs (the lane ab_1 does).
TEST(RouteNetwork, ARouteTheDepartureLaneDoesNotFollowIsRefused) {
  const Network two_lanes =
      LoadNetwork(TwoJunctionChain(true).string(), {.several_junctions = true});
  ASSERT_EQ(two_lanes.junctions.at(1).paths.size(), 3u);
  const fs::path file = Write(
      "lane",
      R"(    <vehicle id="r1" type="t" depart="1" departLane="0"><route edges="wa ab bs"/></vehicle>
    <vehicle id="r2" type="t" depart="1" departLane="0"><route edges="wa ab be"/></vehicle>
)");
  EXPECT_EQ(ErrorOf(file, two_lanes),
            file.string() +
                ":3: vehicle 'r1': departLane: lane 2 (wa_0) reaches junction 'B' on lane 'ab_0', "
                "which leads to edge 'be', but the route continues on 'bs'");
  const fs::path good = Write(
      "lane_good",
      R"(    <vehicle id="r2" type="t" depart="1" departLane="0"><route edges="nb bs"/></vehicle>
    <vehicle id="r3" type="t" depart="2" departLane="0"><route edges="wa ab be"/></vehicle>
)");
  const auto robots = ReadVehicleRouteFile(good.string(), two_lanes, ScenarioConfig{});
  ASSERT_EQ(robots.size(), 2u);
  EXPECT_EQ(robots[1].route, (std::vector<RouteLeg>{{"A", 2}, {"B", 2}}));
}

TEST(RouteNetwork, RobotsOfSeveralLegsAreWrittenWithTheirEdgesAndReadBack) {
  ScenarioConfig sc = Scenario();
  TentativeRobot a{};
  a.params = {.id = 1,
              .lane = 2,
              .length_m = 0.75,
              .vmax_mps = 1.5,
              .umin_mps2 = -2,
              .umax_mps2 = 2,
              .priority = 1};
  a.t_tentative = 1.25;
  a.v_initial = 0.5;
  a.route = {{"A", 2}, {"B", 2}};
  TentativeRobot b = a;
  b.params.id = 2;
  b.params.lane = 1;
  b.t_tentative = 2.5;
  b.route = {{"B", 1}};
  const std::string text = VehicleRouteFileText(sc, Chain(), {a, b});
  EXPECT_NE(text.find(R"(<route edges="wa ab be"/>)"), std::string::npos) << text;
  EXPECT_NE(text.find(R"(<route edges="nb bs"/>)"), std::string::npos) << text;
  const fs::path file = FreshTempDir("route_network_legs") / "r.rou.xml";
  std::ofstream(file, std::ios::binary) << text;
  const auto back = ReadVehicleRouteFile(file.string(), Chain(), sc);
  ASSERT_EQ(back.size(), 2u);
  EXPECT_EQ(back[0].route, a.route);
  EXPECT_EQ(back[0].params.lane, 2);
  EXPECT_EQ(back[0].t_tentative, 1.25);
  EXPECT_EQ(back[1].route, b.route);
  // A route whose legs do not chain is refused in one line.
  b.route = {{"A", 1}, {"B", 2}};
  try {
    VehicleRouteFileText(sc, Chain(), {b});
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("robot 2: route: ", 0), 0u) << e.what();
  }
}

TEST(RouteNetwork, GeneratedRobotsNeedOneJunctionUntilIssue32) {
  ScenarioConfig sc = Scenario();
  sc.source_path = "s.toml";
  try {
    LoadStream(sc, Chain());
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("s.toml: robots generated from [traffic] need a network"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace intman
