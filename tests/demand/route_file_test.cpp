// SUMO route files of a scenario's robots: the explicit-vehicles form carries
// GenerateStream's stream bitwise, its reader rejects every malformed file
// with one line naming the file, the line and the element, and fuzzed files
// give a valid stream or an InputError, nothing else; the flows form is
// LaneRateSchedule as SUMO flows; scenario directories run with plain SUMO.
#include "demand/route_file.hpp"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <pugixml.hpp>
#include <random>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "run_helpers.hpp"
#include "util/data_paths.hpp"
#include "util/input_error.hpp"

namespace intman {
namespace {

namespace fs = std::filesystem;
using intman::testing::FreshTempDir;
using intman::testing::RunCommand;
using intman::testing::WarehouseNetwork;

const SumoIntersection& Net() {
  static const SumoIntersection net = LoadSumoIntersection(WarehouseNetwork().string());
  return net;
}

using testing::Slurp;

void WriteFile(const fs::path& p, const std::string& text) {
  std::ofstream(p, std::ios::binary) << text;
}

template <typename F>
std::string ErrorOf(F&& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

ScenarioConfig Scenario(TrafficMode mode, ParameterMode parameters, double duration_s) {
  ScenarioConfig c;
  c.name = "route_file_test";
  c.traffic.mode = mode;
  c.parameter_mode = parameters;
  c.timing.duration_s = duration_s;
  c.timing.warmup_s = 0.0;
  return c;
}

uint64_t Bits(double v) { return std::bit_cast<uint64_t>(v); }

// Every field equal, doubles bit for bit.
void ExpectSameStream(const std::vector<TentativeRobot>& a, const std::vector<TentativeRobot>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) {
    SCOPED_TRACE("robot index " + std::to_string(i));
    EXPECT_EQ(a[i].params.id, b[i].params.id);
    EXPECT_EQ(a[i].params.lane, b[i].params.lane);
    EXPECT_EQ(Bits(a[i].params.length_m), Bits(b[i].params.length_m));
    EXPECT_EQ(Bits(a[i].params.vmax_mps), Bits(b[i].params.vmax_mps));
    EXPECT_EQ(Bits(a[i].params.umin_mps2), Bits(b[i].params.umin_mps2));
    EXPECT_EQ(Bits(a[i].params.umax_mps2), Bits(b[i].params.umax_mps2));
    EXPECT_EQ(Bits(a[i].params.priority), Bits(b[i].params.priority));
    EXPECT_EQ(Bits(a[i].t_tentative), Bits(b[i].t_tentative));
    EXPECT_EQ(Bits(a[i].v_initial), Bits(b[i].v_initial));
  }
}

// --- explicit vehicles: write -> read ----------------------------------------

struct RoundTripCase {
  std::string name;
  TrafficMode mode;
  ParameterMode parameters;
};

void PrintTo(const RoundTripCase& c, std::ostream* os) { *os << c.name; }

class RouteFileRoundTrip : public ::testing::TestWithParam<RoundTripCase> {};

TEST_P(RouteFileRoundTrip, ReadBackEqualsGenerateStreamBitwise) {
  const auto& c = GetParam();
  ScenarioConfig sc = Scenario(c.mode, c.parameters, 1000);
  sc.traffic.rate_per_lane = 0.1 + 0.2;  // not a short decimal
  const auto stream = GenerateStream(sc, Net().geometry, 17);
  ASSERT_GT(stream.size(), 100u);
  const fs::path file = FreshTempDir("route_rt_" + c.name) / "robots.rou.xml";
  WriteFile(file, VehicleRouteFileText(sc, Net(), stream));
  ExpectSameStream(ReadVehicleRouteFile(file.string(), Net(), sc), stream);
}

INSTANTIATE_TEST_SUITE_P(
    Modes, RouteFileRoundTrip,
    ::testing::Values(
        RoundTripCase{"homogeneous", TrafficMode::kHomogeneous, ParameterMode::kHeterogeneous},
        RoundTripCase{"heterogeneous", TrafficMode::kHeterogeneous, ParameterMode::kHeterogeneous},
        RoundTripCase{"burst", TrafficMode::kBurst, ParameterMode::kHeterogeneous},
        RoundTripCase{"random", TrafficMode::kRandomTimeVarying, ParameterMode::kHeterogeneous},
        RoundTripCase{"homogeneous_parameters", TrafficMode::kRandomTimeVarying,
                      ParameterMode::kHomogeneous}),
    [](const auto& info) { return info.param.name; });

TEST(RouteFile, OddRobotParametersRoundTrip) {
  ScenarioConfig sc = Scenario(TrafficMode::kHomogeneous, ParameterMode::kHeterogeneous, 300);
  sc.robots.length_m = 0.1 + 0.2;
  sc.robots.umin_mps2 = -1.0 / 3.0;
  sc.robots.umax_mps2 = 1e-3;
  sc.robots.lane_vmax_mps = {{1, 0.7}, {2, 1.0 / 7.0}};  // other lanes: vmax_mps
  sc.robots.vmax_mps = 1.25;
  sc.robots.priorities = {0.1, 1e6};
  sc.robots.priority_probabilities = {0.5, 0.5};
  const auto stream = GenerateStream(sc, Net().geometry, 3);
  const fs::path file = FreshTempDir("route_odd") / "robots.rou.xml";
  WriteFile(file, VehicleRouteFileText(sc, Net(), stream));
  ExpectSameStream(ReadVehicleRouteFile(file.string(), Net(), sc), stream);
}

// The warehouse with every lane limited to 1.0 m/s, as the loader gives it
// for a network whose lanes say speed="1.0".
SumoIntersection SlowNet() {
  SumoIntersection net = Net();
  std::vector<LaneGeometry> lanes = net.geometry.lanes();
  for (auto& l : lanes) l.speed_limit_mps = 1.0;
  net.geometry = Geometry(lanes);
  for (auto& p : net.paths) p.speed_limit_mps = 1.0;
  return net;
}

TEST(RouteFile, VTypesAndRobotsOfASlowNetworkHaveItsSpeedLimit) {
  const SumoIntersection net = SlowNet();
  ScenarioConfig sc;
  sc.parameter_mode = ParameterMode::kHomogeneous;  // robots of 1.5 m/s
  sc.robots.vmax_mps = 1.5;
  sc.timing.duration_s = 60;
  sc.timing.warmup_s = 10;
  const std::string flows = FlowRouteFileText(sc, net, 1);
  EXPECT_EQ(flows.find("maxSpeed=\"1.5\""), std::string::npos) << flows;
  EXPECT_NE(flows.find("maxSpeed=\"1\""), std::string::npos) << flows;
  const auto stream = GenerateStream(sc, net.geometry, 1);
  ASSERT_GT(stream.size(), 10u);
  const fs::path file = FreshTempDir("route_file_slow_network") / "robots.rou.xml";
  WriteFile(file, VehicleRouteFileText(sc, net, stream));
  EXPECT_EQ(Slurp(file).find("maxSpeed=\"1.5\""), std::string::npos);
  for (const auto& r : ReadVehicleRouteFile(file.string(), net, sc)) {
    EXPECT_EQ(r.params.vmax_mps, 1.0);
    EXPECT_LE(r.v_initial, 1.0);
  }
  // A vType of 1.5 m/s read on the slow network: vmax is the limit.
  WriteFile(file, R"(<routes>
  <vType id="fast" length="0.75" accel="2" decel="2" maxSpeed="1.5"/>
  <vehicle id="r1" type="fast" depart="1" departLane="0"><route edges="n_in s_out"/></vehicle>
</routes>
)");
  const auto read = ReadVehicleRouteFile(file.string(), net, sc);
  ASSERT_EQ(read.size(), 1u);
  EXPECT_EQ(read[0].params.vmax_mps, 1.0);
  EXPECT_EQ(ReadVehicleRouteFile(file.string(), Net(), sc)[0].params.vmax_mps, 1.5);
}

TEST(RouteFile, WrittenFileIsWhatSumoNeeds) {
  ScenarioConfig sc = Scenario(TrafficMode::kHomogeneous, ParameterMode::kHeterogeneous, 200);
  const auto stream = GenerateStream(sc, Net().geometry, 5);
  pugi::xml_document doc;
  const std::string text = VehicleRouteFileText(sc, Net(), stream);
  ASSERT_TRUE(doc.load_string(text.c_str()));
  const pugi::xml_node routes = doc.child("routes");
  // Two robot classes: vmax 1.5 and 1.0 (lane-dependent vmax).
  std::map<std::string, double> vmax_of;
  for (pugi::xml_node t : routes.children("vType")) {
    EXPECT_STREQ(t.attribute("carFollowModel").value(), "Krauss");
    EXPECT_STREQ(t.attribute("minGap").value(), "0");
    EXPECT_STREQ(t.attribute("tau").value(), "0.001");
    EXPECT_STREQ(t.attribute("sigma").value(), "0");
    EXPECT_STREQ(t.attribute("speedFactor").value(), "1");
    EXPECT_STREQ(t.attribute("speedDev").value(), "0");
    EXPECT_STREQ(t.attribute("width").value(), "0.69");
    EXPECT_STREQ(t.attribute("length").value(), "0.75");
    EXPECT_STREQ(t.attribute("accel").value(), "2");
    for (const char* a : {"decel", "emergencyDecel", "apparentDecel"})
      EXPECT_STREQ(t.attribute(a).value(), "2") << a;
    vmax_of[t.attribute("id").value()] = t.attribute("maxSpeed").as_double();
  }
  EXPECT_EQ(vmax_of.size(), 2u);
  // One route per lane, edges = approach and exit edge of the lane's path.
  std::map<std::string, std::string> edges_of;
  for (pugi::xml_node r : routes.children("route"))
    edges_of[r.attribute("id").value()] = r.attribute("edges").value();
  EXPECT_EQ(edges_of.size(), 8u);
  EXPECT_EQ(edges_of.at("lane1"), "n_in s_out");
  EXPECT_EQ(edges_of.at("lane2"), "n_in e_out");
  EXPECT_EQ(edges_of.at("lane8"), "w_in n_out");
  // Vehicles in order of depart, as SUMO loads them.
  double last = -1;
  size_t n = 0;
  for (pugi::xml_node v : routes.children("vehicle")) {
    const double depart = v.attribute("depart").as_double();
    EXPECT_LE(last, depart);
    last = depart;
    const int lane = std::stoi(std::string(v.attribute("route").value()).substr(4));
    EXPECT_EQ(vmax_of.at(v.attribute("type").value()), sc.VmaxForLane(lane));
    EXPECT_STREQ(v.attribute("departPos").value(), "0");
    EXPECT_EQ(v.attribute("departLane").as_int(), (lane - 1) % 2);
    EXPECT_STREQ(v.child("param").attribute("key").value(), "intman.priority");
    ++n;
  }
  EXPECT_EQ(n, stream.size());
}

// A hand-written file in the forms SUMO users write: plain ids, nested
// routes, priority from the vType, SUMO's default departSpeed of 0.
TEST(RouteFile, ReadsSumoVariants) {
  const fs::path file = FreshTempDir("route_variants") / "hand.rou.xml";
  WriteFile(file, R"(<?xml version="1.0" encoding="UTF-8"?>
<routes>
  <!-- a comment -->
  <vType id="a" length="0.5" accel="1" decel="3" maxSpeed="1.2" speedFactor="1" speedDev="0"
         sigma="0.5" color="red"><param key="intman.priority" value="4"/></vType>
  <route id="x" edges="e_in w_out"/>
  <vehicle id="7" type="a" route="x" depart="3" departLane="0"/>
  <vehicle id="r2" type="a" depart="3" departLane="1" departSpeed="1.2">
    <route edges="e_in s_out"/>
    <param key="intman.priority" value="2"/>
  </vehicle>
  <vehicle id="r3" type="a" depart="1" departLane="1" departPos="0" departSpeed="0">
    <route edges="n_in e_out"/>
  </vehicle>
</routes>
)");
  ScenarioConfig sc;
  const auto s = ReadVehicleRouteFile(file.string(), Net(), sc);
  ASSERT_EQ(s.size(), 3u);
  // Sorted by time, ties by lane: r3 (t 1, lane 2), 7 (t 3, lane 3), r2 (t 3, lane 4).
  EXPECT_EQ(s[0].params.id, 3);
  EXPECT_EQ(s[0].params.lane, 2);
  EXPECT_EQ(s[0].params.priority, 4.0);  // from the vType
  EXPECT_EQ(s[1].params.id, 7);
  EXPECT_EQ(s[1].params.lane, 3);
  EXPECT_EQ(s[1].v_initial, 0.0);  // no departSpeed: SUMO's default 0
  EXPECT_EQ(s[2].params.id, 2);
  EXPECT_EQ(s[2].params.lane, 4);
  EXPECT_EQ(s[2].params.priority, 2.0);  // the vehicle's own param wins
  EXPECT_EQ(s[2].v_initial, 1.2);
  for (const auto& r : s) {
    EXPECT_EQ(r.params.vmax_mps, 1.2);
    EXPECT_EQ(r.params.length_m, 0.5);
    EXPECT_EQ(r.params.umax_mps2, 1.0);
    EXPECT_EQ(r.params.umin_mps2, -3.0);
  }
}

TEST(RouteFile, LoadStreamReadsRoutesWhenSetElseGenerates) {
  ScenarioConfig sc = Scenario(TrafficMode::kBurst, ParameterMode::kHeterogeneous, 200);
  sc.seed = 9;
  const auto generated = GenerateStream(sc, Net().geometry, 9);
  ExpectSameStream(LoadStream(sc, Net()), generated);
  const fs::path file = FreshTempDir("route_load") / "r.rou.xml";
  const std::vector<TentativeRobot> few(generated.begin(), generated.begin() + 5);
  WriteFile(file, VehicleRouteFileText(sc, Net(), few));
  sc.routes = file.string();
  ExpectSameStream(LoadStream(sc, Net()), few);
}

// --- explicit vehicles: bad input --------------------------------------------

// Line 6 is the vehicle under test (r2); lines 3 and 4 may be replaced too.
const std::vector<std::string> kValidLines = {
    R"(<?xml version="1.0" encoding="UTF-8"?>)",
    R"(<routes>)",
    R"(    <vType id="fast" length="0.75" accel="2" decel="2" maxSpeed="1.5"/>)",
    R"(    <route id="lane1" edges="n_in s_out"/>)",
    R"(    <vehicle id="r1" type="fast" route="lane1" depart="1.5" departLane="0" departSpeed="0.5"/>)",
    R"(    <vehicle id="r2" type="fast" route="lane1" depart="2" departLane="0" departSpeed="1"/>)",
    R"(</routes>)",
};

struct BadRouteFile {
  std::string name;
  int line;                           // 1-based line replaced, 0: the whole file is `text`
  std::string text;                   // its new text
  int error_line;                     // the line the message must name (0: none)
  std::vector<std::string> expected;  // parts of the message
};

void PrintTo(const BadRouteFile& c, std::ostream* os) { *os << c.name; }

std::string FileText(const BadRouteFile& c) {
  if (c.line == 0) return c.text;
  std::string text;
  for (size_t i = 0; i < kValidLines.size(); ++i)
    text += (static_cast<int>(i) + 1 == c.line ? c.text : kValidLines[i]) + "\n";
  return text;
}

TEST(RouteFileErrors, TheValidBaseFileReads) {
  const fs::path file = FreshTempDir("route_err_base") / "base.rou.xml";
  std::string text;
  for (const auto& l : kValidLines) text += l + "\n";
  WriteFile(file, text);
  EXPECT_EQ(ReadVehicleRouteFile(file.string(), Net(), ScenarioConfig{}).size(), 2u);
}

class RouteFileErrors : public ::testing::TestWithParam<BadRouteFile> {};

TEST_P(RouteFileErrors, OneLineNamingFileLineAndElement) {
  const auto& c = GetParam();
  const fs::path file = FreshTempDir("route_err_" + c.name) / "bad.rou.xml";
  WriteFile(file, FileText(c));
  const std::string msg =
      ErrorOf([&] { ReadVehicleRouteFile(file.string(), Net(), ScenarioConfig{}); });
  ASSERT_FALSE(msg.empty()) << "no InputError for\n" << FileText(c);
  const std::string where =
      c.error_line > 0 ? fmt::format("{}:{}: ", file.string(), c.error_line) : file.string() + ": ";
  EXPECT_EQ(msg.rfind(where, 0), 0u) << msg;
  for (const auto& part : c.expected) EXPECT_NE(msg.find(part), std::string::npos) << msg;
  EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
}

const std::string kR2 = R"(    <vehicle id="r2" type="fast" )";

INSTANTIATE_TEST_SUITE_P(
    Cases, RouteFileErrors,
    ::testing::Values(
        BadRouteFile{
            "malformed_xml", 6, kR2 + R"(route="lane1" depart="2)", 6, {"XML syntax error"}},
        BadRouteFile{"unclosed_tag", 6, kR2 + R"(route="lane1")", 7, {"XML syntax error"}},
        BadRouteFile{"empty_file", 0, "", 1, {"XML syntax error: No document element found"}},
        BadRouteFile{"not_routes", 0, "<additional/>\n", 1, {"<additional>", "expected <routes>"}},
        BadRouteFile{"two_roots", 0, "<routes/>\n<routes/>\n", 2, {"second top-level element"}},
        BadRouteFile{"missing_depart",
                     6,
                     kR2 + R"(route="lane1" departLane="0"/>)",
                     6,
                     {"vehicle 'r2': depart: missing"}},
        BadRouteFile{"depart_triggered",
                     6,
                     kR2 + R"(route="lane1" depart="triggered" departLane="0"/>)",
                     6,
                     {"vehicle 'r2': depart: must be a number in [0, timing.duration_s = 300)",
                      "'triggered'"}},
        BadRouteFile{"depart_negative",
                     6,
                     kR2 + R"(route="lane1" depart="-1" departLane="0"/>)",
                     6,
                     {"vehicle 'r2': depart:"}},
        BadRouteFile{"depart_after_window",
                     6,
                     kR2 + R"(route="lane1" depart="300" departLane="0"/>)",
                     6,
                     {"vehicle 'r2': depart:", "timing.duration_s = 300"}},
        BadRouteFile{"depart_nan",
                     6,
                     kR2 + R"(route="lane1" depart="nan" departLane="0"/>)",
                     6,
                     {"vehicle 'r2': depart:"}},
        BadRouteFile{"depart_speed_random",
                     6,
                     kR2 + R"(route="lane1" depart="2" departLane="0" departSpeed="random"/>)",
                     6,
                     {"vehicle 'r2': departSpeed: must be a number in [0, vmax = 1.5], got "
                      "'random'"}},
        BadRouteFile{"depart_speed_above_vmax",
                     6,
                     kR2 + R"(route="lane1" depart="2" departLane="0" departSpeed="1.6"/>)",
                     6,
                     {"vehicle 'r2': departSpeed:", "'1.6'"}},
        BadRouteFile{"depart_pos",
                     6,
                     kR2 + R"(route="lane1" depart="2" departLane="0" departPos="base"/>)",
                     6,
                     {"vehicle 'r2': departPos: must be 0", "'base'"}},
        BadRouteFile{"unknown_route",
                     6,
                     kR2 + R"(route="lane9" depart="2" departLane="0"/>)",
                     6,
                     {"vehicle 'r2': route: unknown route 'lane9'"}},
        BadRouteFile{"no_route",
                     6,
                     kR2 + R"(depart="2" departLane="0"/>)",
                     6,
                     {"vehicle 'r2': route: missing"}},
        BadRouteFile{
            "route_twice",
            6,
            kR2 +
                R"(route="lane1" depart="2" departLane="0"><route edges="n_in s_out"/></vehicle>)",
            6,
            {"vehicle 'r2': has both a route attribute and a nested <route>"}},
        BadRouteFile{"route_edges_not_in_network",
                     4,
                     R"(    <route id="lane1" edges="x_in s_out"/>)",
                     4,
                     {"route 'lane1': edges: 'x_in' is not an approach of junction", "n_in"}},
        BadRouteFile{"route_exit_not_reachable",
                     4,
                     R"(    <route id="lane1" edges="n_in n_out"/>)",
                     4,
                     {"route 'lane1': edges: expected 'n_in EXIT'", "e_out, s_out"}},
        BadRouteFile{"route_one_edge",
                     4,
                     R"(    <route id="lane1" edges="n_in"/>)",
                     4,
                     {"route 'lane1': edges:"}},
        BadRouteFile{"nested_route_bad_edges",
                     6,
                     kR2 + R"(depart="2" departLane="0"><route edges="n_out s_in"/></vehicle>)",
                     6,
                     {"vehicle 'r2': route: edges: 'n_out' is not an approach"}},
        BadRouteFile{"depart_lane_does_not_exist",
                     6,
                     kR2 + R"(route="lane1" depart="2" departLane="2"/>)",
                     6,
                     {"vehicle 'r2': departLane: edge 'n_in' has no lane '2'", "0, 1"}},
        BadRouteFile{"depart_lane_best",
                     6,
                     kR2 + R"(route="lane1" depart="2" departLane="best"/>)",
                     6,
                     {"vehicle 'r2': departLane:", "'best'"}},
        BadRouteFile{"depart_lane_missing",
                     6,
                     kR2 + R"(route="lane1" depart="2"/>)",
                     6,
                     {"vehicle 'r2': departLane: missing"}},
        BadRouteFile{
            "depart_lane_leads_elsewhere",
            6,
            kR2 + R"(depart="2" departLane="0"><route edges="n_in e_out"/></vehicle>)",
            6,
            {"vehicle 'r2': departLane: lane 1 (n_in_0) leads to edge 's_out'", "ends on 'e_out'"}},
        BadRouteFile{
            "flows_file",
            6,
            R"x(    <flow id="f1" type="fast" route="lane1" begin="0" end="10" period="exp(0.1)" departLane="0"/>)x",
            6,
            {"flow 'f1': SUMO-native flows are run by SUMO's own tools"}},
        BadRouteFile{
            "speed_factor",
            3,
            R"(    <vType id="fast" length="0.75" accel="2" decel="2" maxSpeed="1.5" speedFactor="1.1"/>)",
            3,
            {"vType 'fast': speedFactor: must be 1", "'1.1'"}},
        BadRouteFile{
            "speed_factor_distribution",
            3,
            R"x(    <vType id="fast" length="0.75" accel="2" decel="2" maxSpeed="1.5" speedFactor="norm(1,0.1)"/>)x",
            3,
            {"vType 'fast': speedFactor: must be 1", "'norm(1,0.1)'"}},
        BadRouteFile{
            "speed_dev",
            3,
            R"(    <vType id="fast" length="0.75" accel="2" decel="2" maxSpeed="1.5" speedDev="0.1"/>)",
            3,
            {"vType 'fast': speedDev: must be 0"}},
        BadRouteFile{"missing_max_speed",
                     3,
                     R"(    <vType id="fast" length="0.75" accel="2" decel="2"/>)",
                     3,
                     {"vType 'fast': maxSpeed: missing"}},
        // Issue 31: huge bounds were accepted (23 failed solves followed), and
        // a width other than the scenario's was silently ignored.
        BadRouteFile{
            "huge_accel",
            3,
            R"(    <vType id="fast" length="0.75" accel="1e308" decel="2" maxSpeed="1.5"/>)",
            3,
            {"vType 'fast': accel: must be at most 100 m/s^2", "'1e308'"}},
        BadRouteFile{
            "huge_decel",
            3,
            R"(    <vType id="fast" length="0.75" accel="2" decel="1e300" maxSpeed="1.5"/>)",
            3,
            {"vType 'fast': decel: must be at most 100 m/s^2", "'1e300'"}},
        BadRouteFile{"huge_length",
                     3,
                     R"(    <vType id="fast" length="1e300" accel="2" decel="2" maxSpeed="1.5"/>)",
                     3,
                     {"vType 'fast': length: must be at most 100 m", "'1e300'"}},
        BadRouteFile{"huge_max_speed",
                     3,
                     R"(    <vType id="fast" length="0.75" accel="2" decel="2" maxSpeed="1e9"/>)",
                     3,
                     {"vType 'fast': maxSpeed: must be at most 100 m/s", "'1e9'"}},
        BadRouteFile{
            "other_width",
            3,
            R"(    <vType id="fast" length="0.75" accel="2" decel="2" maxSpeed="1.5" width="3"/>)",
            3,
            {"vType 'fast': width: must be 0.69 (the scenario's robots.width_m", "'3'"}},
        BadRouteFile{"zero_decel",
                     3,
                     R"(    <vType id="fast" length="0.75" accel="2" decel="0" maxSpeed="1.5"/>)",
                     3,
                     {"vType 'fast': decel: must be a number > 0"}},
        BadRouteFile{
            "unknown_type",
            6,
            R"(    <vehicle id="r2" type="slow" route="lane1" depart="2" departLane="0"/>)",
            6,
            {"vehicle 'r2': type: unknown vType 'slow'"}},
        BadRouteFile{
            "duplicate_vehicle",
            6,
            R"(    <vehicle id="r1" type="fast" route="lane1" depart="2" departLane="0"/>)",
            6,
            {"vehicle 'r1': id defined twice"}},
        BadRouteFile{"duplicate_robot_id",
                     6,
                     R"(    <vehicle id="1" type="fast" route="lane1" depart="2" departLane="0"/>)",
                     6,
                     {"vehicle '1': robot id 1 is used by another vehicle"}},
        BadRouteFile{
            "vehicle_id_not_a_number",
            6,
            R"(    <vehicle id="robot2" type="fast" route="lane1" depart="2" departLane="0"/>)",
            6,
            {"vehicle 'robot2': id: must be rN or N"}},
        BadRouteFile{
            "vehicle_id_zero",
            6,
            R"(    <vehicle id="r0" type="fast" route="lane1" depart="2" departLane="0"/>)",
            6,
            {"vehicle 'r0': id:"}},
        BadRouteFile{
            "vehicle_id_overflow",
            6,
            R"(    <vehicle id="r99999999999" type="fast" route="lane1" depart="2" departLane="0"/>)",
            6,
            {"vehicle 'r99999999999': id:"}},
        BadRouteFile{
            "bad_priority",
            6,
            kR2 +
                R"(route="lane1" depart="2" departLane="0"><param key="intman.priority" value="-1"/></vehicle>)",
            6,
            {"vehicle 'r2': param intman.priority: must be a number in (0, 1000000]", "'-1'"}},
        BadRouteFile{"duplicate_attribute",
                     6,
                     kR2 + R"(route="lane1" depart="2" depart="3" departLane="0"/>)",
                     6,
                     {"vehicle 'r2': attribute 'depart' is given twice"}},
        BadRouteFile{
            "stop_child",
            6,
            kR2 +
                R"(route="lane1" depart="2" departLane="0"><stop lane="n_in_0" duration="1"/></vehicle>)",
            6,
            {"vehicle 'r2': <stop> is not supported"}},
        BadRouteFile{"trip",
                     6,
                     R"(    <trip id="t1" depart="0" from="n_in" to="s_out"/>)",
                     6,
                     {"<trip> is not supported", "expected vType, route or vehicle"}},
        BadRouteFile{"stray_text", 6, "    junk", 6, {"unexpected text 'junk'"}}),
    [](const auto& info) { return info.param.name; });

TEST(RouteFileErrors, MissingFile) {
  const std::string path = (FreshTempDir("route_missing") / "none.rou.xml").string();
  EXPECT_EQ(ErrorOf([&] { ReadVehicleRouteFile(path, Net(), ScenarioConfig{}); }),
            path + ": route file does not exist");
}

// --- fuzzing: mutated files give a valid stream or an InputError ------------

// Applies one random mutation: a byte flip, a deletion, a truncation, an
// insertion of a character that matters to XML, two attribute values
// swapped, a line duplicated, or a number replaced by an awkward one.
void Mutate(std::string& text, std::mt19937_64& rng) {
  auto pick = [&rng](size_t n) { return n == 0 ? size_t{0} : static_cast<size_t>(rng() % n); };
  switch (rng() % 7) {
    case 0:
      if (!text.empty()) text[pick(text.size())] = static_cast<char>(rng() & 0xff);
      break;
    case 1:
      if (!text.empty()) text.erase(pick(text.size()), 1 + pick(20));
      break;
    case 2:
      text.resize(pick(text.size() + 1));
      break;
    case 3: {
      static const std::string chars = "<>\"'=&/ \n\t0123456789.-eE_r!?[]";
      text.insert(pick(text.size() + 1), 1, chars[pick(chars.size())]);
      break;
    }
    case 4: {
      std::vector<std::pair<size_t, size_t>> values;  // (start, length) inside quotes
      for (size_t p = text.find("=\""); p != std::string::npos; p = text.find("=\"", p + 2)) {
        const size_t end = text.find('"', p + 2);
        if (end == std::string::npos) break;
        values.emplace_back(p + 2, end - p - 2);
      }
      if (values.size() < 2) break;
      auto a = values[pick(values.size())];
      auto b = values[pick(values.size())];
      if (a.first > b.first) std::swap(a, b);
      if (a.first == b.first) break;
      const std::string va = text.substr(a.first, a.second);
      const std::string vb = text.substr(b.first, b.second);
      text.replace(b.first, b.second, va);  // the later one first keeps offsets valid
      text.replace(a.first, a.second, vb);
      break;
    }
    case 5: {
      std::vector<size_t> starts = {0};
      for (size_t p = 0; (p = text.find('\n', p)) != std::string::npos; ++p)
        starts.push_back(p + 1);
      const size_t from = starts[pick(starts.size())];
      const size_t to = text.find('\n', from);
      const std::string line = text.substr(from, to == std::string::npos ? to : to - from + 1);
      text.insert(starts[pick(starts.size())], line);
      break;
    }
    case 6: {
      static const std::vector<std::string> numbers = {
          "-1", "nan", "inf", "1e309", "", "1e-320", "0x10", "99999999999", "-0", "1.5.2", " 1"};
      std::vector<size_t> digits;
      for (size_t p = 0; p < text.size(); ++p)
        if (text[p] >= '0' && text[p] <= '9') digits.push_back(p);
      if (digits.empty()) break;
      const size_t p = digits[pick(digits.size())];
      text.replace(p, 1, numbers[pick(numbers.size())]);
      break;
    }
  }
}

void ExpectValidStream(const std::vector<TentativeRobot>& s, const ScenarioConfig& sc,
                       const std::string& text) {
  std::set<int> ids;
  for (size_t i = 0; i < s.size(); ++i) {
    const RobotParams& p = s[i].params;
    ASSERT_TRUE(ids.insert(p.id).second) << text;
    ASSERT_GT(p.id, 0) << text;
    ASSERT_TRUE(Net().geometry.has_lane(p.lane)) << text;
    ASSERT_TRUE(std::isfinite(p.vmax_mps) && p.vmax_mps > 0) << text;
    ASSERT_TRUE(std::isfinite(p.length_m) && p.length_m > 0) << text;
    ASSERT_TRUE(std::isfinite(p.umax_mps2) && p.umax_mps2 > 0) << text;
    ASSERT_TRUE(std::isfinite(p.umin_mps2) && p.umin_mps2 < 0) << text;
    ASSERT_TRUE(std::isfinite(p.priority) && p.priority > 0) << text;
    ASSERT_TRUE(s[i].t_tentative >= 0 && s[i].t_tentative < sc.timing.duration_s) << text;
    ASSERT_TRUE(s[i].v_initial >= 0 && s[i].v_initial <= p.vmax_mps) << text;
    if (i > 0) {
      ASSERT_TRUE(
          s[i - 1].t_tentative < s[i].t_tentative ||
          (s[i - 1].t_tentative == s[i].t_tentative && s[i - 1].params.lane <= s[i].params.lane))
          << text;
    }
  }
}

TEST(RouteFileFuzz, MutatedVehicleFilesParseOrThrowInputError) {
  ScenarioConfig sc = Scenario(TrafficMode::kHomogeneous, ParameterMode::kHeterogeneous, 20);
  const std::string base = VehicleRouteFileText(sc, Net(), GenerateStream(sc, Net().geometry, 4));
  const fs::path file = FreshTempDir("route_fuzz") / "fuzz.rou.xml";
  std::mt19937_64 rng(20240601);
  int parsed = 0, rejected = 0;
  for (int iteration = 0; iteration < 4000; ++iteration) {
    std::string text = base;
    const int mutations = 1 + static_cast<int>(rng() % 3);
    for (int m = 0; m < mutations; ++m) Mutate(text, rng);
    WriteFile(file, text);
    try {
      const auto s = ReadVehicleRouteFile(file.string(), Net(), sc);
      ExpectValidStream(s, sc, text);
      ++parsed;
    } catch (const InputError& e) {
      const std::string msg = e.what();
      ASSERT_EQ(msg.rfind(file.string(), 0), 0u) << msg;
      ASSERT_EQ(msg.find('\n'), std::string::npos) << msg;
      ++rejected;
    }  // anything else escapes and fails the test
    if (HasFatalFailure()) return;
  }
  std::cout << "fuzzed vehicle files: " << parsed << " parsed, " << rejected << " rejected\n";
  // Both outcomes are common, so the mutations exercise both paths.
  EXPECT_GT(parsed, 100);
  EXPECT_GT(rejected, 1000);
}

TEST(RouteFileFuzz, MutatedFlowFilesParseOrThrowInputError) {
  ScenarioConfig sc = Scenario(TrafficMode::kBurst, ParameterMode::kHeterogeneous, 60);
  const std::string base = FlowRouteFileText(sc, Net(), 4);
  const fs::path file = FreshTempDir("flow_fuzz") / "fuzz.rou.xml";
  std::mt19937_64 rng(99);
  int parsed = 0, rejected = 0;
  for (int iteration = 0; iteration < 2000; ++iteration) {
    std::string text = base;
    Mutate(text, rng);
    WriteFile(file, text);
    try {
      for (const FlowSpec& f : ReadFlowRouteFile(file.string(), Net())) {
        ASSERT_TRUE(Net().geometry.has_lane(f.lane)) << text;
        ASSERT_TRUE(f.begin_s >= 0 && f.end_s > f.begin_s && std::isfinite(f.end_s)) << text;
        ASSERT_TRUE(f.rate > 0 && std::isfinite(f.rate)) << text;
      }
      ++parsed;
    } catch (const InputError& e) {
      ASSERT_EQ(std::string(e.what()).find('\n'), std::string::npos) << e.what();
      ++rejected;
    }
    if (HasFatalFailure()) return;
  }
  std::cout << "fuzzed flow files: " << parsed << " parsed, " << rejected << " rejected\n";
  EXPECT_GT(parsed, 100);
  EXPECT_GT(rejected, 500);
}

// --- SUMO-native flows -------------------------------------------------------

class FlowFileModes : public ::testing::TestWithParam<TrafficMode> {};

TEST_P(FlowFileModes, FlowsAreTheLaneRateSchedule) {
  ScenarioConfig sc = Scenario(GetParam(), ParameterMode::kHeterogeneous, 1000);
  const fs::path file =
      FreshTempDir(fmt::format("flow_modes_{}", to_string(GetParam()))) / "flows.rou.xml";
  WriteFile(file, FlowRouteFileText(sc, Net(), 23));
  const auto flows = ReadFlowRouteFile(file.string(), Net());
  std::map<int, std::vector<FlowSpec>> by_lane;
  double last_begin = 0;
  for (const auto& f : flows) {
    EXPECT_LE(last_begin, f.begin_s) << "flows sorted by begin";
    last_begin = f.begin_s;
    by_lane[f.lane].push_back(f);
  }
  for (const auto& p : Net().paths) {
    SCOPED_TRACE("lane " + std::to_string(p.id));
    const auto schedule = LaneRateSchedule(sc.traffic, p.id, 1000, 23);
    std::vector<std::pair<size_t, RateSegment>> positive;
    for (size_t k = 0; k < schedule.size(); ++k)
      if (schedule[k].rate > 0) positive.emplace_back(k, schedule[k]);
    const auto& got = by_lane[p.id];
    ASSERT_EQ(got.size(), positive.size());
    for (size_t i = 0; i < got.size(); ++i) {
      EXPECT_EQ(got[i].id, fmt::format("lane{}_{}", p.id, positive[i].first));
      EXPECT_EQ(got[i].type, fmt::format("robots_lane{}", p.id));
      EXPECT_EQ(Bits(got[i].begin_s), Bits(positive[i].second.t0));
      EXPECT_EQ(Bits(got[i].end_s), Bits(positive[i].second.t1));
      EXPECT_EQ(Bits(got[i].rate), Bits(positive[i].second.rate));
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Modes, FlowFileModes,
                         ::testing::Values(TrafficMode::kHomogeneous, TrafficMode::kHeterogeneous,
                                           TrafficMode::kBurst, TrafficMode::kRandomTimeVarying),
                         [](const auto& info) { return std::string(to_string(info.param)); });

TEST(FlowFile, TypesCarryLaneVmaxAndPriorityProbabilities) {
  ScenarioConfig sc = Scenario(TrafficMode::kHomogeneous, ParameterMode::kHeterogeneous, 100);
  pugi::xml_document doc;
  const std::string text = FlowRouteFileText(sc, Net(), 1);
  ASSERT_TRUE(doc.load_string(text.c_str()));
  int distributions = 0;
  for (pugi::xml_node d : doc.child("routes").children("vTypeDistribution")) {
    ++distributions;
    const int lane = std::stoi(std::string(d.attribute("id").value()).substr(11));
    std::map<double, double> probability_of;
    for (pugi::xml_node t : d.children("vType")) {
      EXPECT_EQ(t.attribute("maxSpeed").as_double(), sc.VmaxForLane(lane));
      EXPECT_STREQ(t.attribute("minGap").value(), "0");
      EXPECT_STREQ(t.child("param").attribute("key").value(), "intman.priority");
      probability_of[t.child("param").attribute("value").as_double()] =
          t.attribute("probability").as_double();
    }
    EXPECT_EQ(probability_of, (std::map<double, double>{{1, 0.5}, {2, 0.3}, {4, 0.15}, {5, 0.05}}));
  }
  EXPECT_EQ(distributions, 8);
  for (pugi::xml_node f : doc.child("routes").children("flow")) {
    EXPECT_STREQ(f.attribute("departSpeed").value(), "random");
    EXPECT_STREQ(f.attribute("departPos").value(), "0");
    EXPECT_EQ(std::string(f.attribute("period").value()).rfind("exp(", 0), 0u);
  }
  // Homogeneous parameters: one vType of priority 1 per lane.
  sc.parameter_mode = ParameterMode::kHomogeneous;
  ASSERT_TRUE(doc.load_string(FlowRouteFileText(sc, Net(), 1).c_str()));
  for (pugi::xml_node d : doc.child("routes").children("vTypeDistribution")) {
    ASSERT_EQ(std::distance(d.children("vType").begin(), d.children("vType").end()), 1);
    EXPECT_EQ(d.child("vType").attribute("maxSpeed").as_double(), 1.5);
    EXPECT_STREQ(d.child("vType").child("param").attribute("value").value(), "1");
  }
}

TEST(FlowFile, LaneMapsNamingMissingLanesAreInputErrors) {
  ScenarioConfig sc = Scenario(TrafficMode::kHeterogeneous, ParameterMode::kHomogeneous, 100);
  sc.traffic.lane_rates[9] = 0.1;
  EXPECT_NE(ErrorOf([&] { FlowRouteFileText(sc, Net(), 1); }).find("traffic.lane_rates.9"),
            std::string::npos);
}

TEST(FlowFile, BadFlowsNameFileLineAndElement) {
  const fs::path dir = FreshTempDir("flow_errors");
  const std::string head = R"(<routes>
  <vTypeDistribution id="d"><vType id="t" probability="1" length="0.75" accel="2" decel="2" maxSpeed="1.5"/></vTypeDistribution>
  <route id="lane1" edges="n_in s_out"/>
)";
  const std::string f =
      R"(  <flow id="f" type="d" route="lane1" begin="0" end="10" departLane="0" )";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {f + R"(period="3"/>)", "flow 'f': period: must be exp(RATE) with RATE > 0"},
      {f + R"x(period="exp(-1)"/>)x", "flow 'f': period: must be exp(RATE)"},
      {f + R"x(period="exp(0.1)" vehsPerHour="3"/>)x", "flow 'f': vehsPerHour: not supported"},
      {f + R"x(period="exp(0.1)" departSpeed="max"/>)x", "flow 'f': departSpeed: must be 'random'"},
      {R"x(  <flow id="f" type="x" route="lane1" begin="0" end="10" departLane="0" period="exp(1)"/>)x",
       "flow 'f': type: unknown vType or vTypeDistribution 'x'"},
      {R"x(  <flow id="f" type="d" route="lane1" begin="5" end="5" departLane="0" period="exp(1)"/>)x",
       "flow 'f': end: must be a number > begin = 5"},
      {R"x(  <flow id="f" type="d" route="lane1" begin="0" end="9" departLane="3" period="exp(1)"/>)x",
       "flow 'f': departLane: edge 'n_in' has no lane '3'"},
      {R"(  <vehicle id="r1" type="t" route="lane1" depart="0" departLane="0"/>)",
       "<vehicle> is not supported in a flows route file"},
  };
  for (const auto& [line, expected] : cases) {
    const fs::path file = dir / "f.rou.xml";
    WriteFile(file, head + line + "\n</routes>\n");
    const std::string msg = ErrorOf([&] { ValidateFlowRouteFile(file.string(), Net()); });
    EXPECT_EQ(msg.rfind(file.string() + ":4: ", 0), 0u) << msg;
    EXPECT_NE(msg.find(expected), std::string::npos) << msg;
  }
}

// --- scenario directories ------------------------------------------------------

TEST(ScenarioDirectory, WritesSelfContainedDirectoryThatLoadsBack) {
  ScenarioConfig sc = LoadScenario(ResolveScenarioPath("sim-2"));
  sc.timing.duration_s = 120;
  sc.timing.warmup_s = 10;
  sc.seed = 5;
  const fs::path dir = FreshTempDir("scen_dir") / "sim-2_seed5";
  const ScenarioDirectoryInfo info = WriteScenarioDirectory(dir, sc, DemandForm::kVehicles);
  EXPECT_EQ(info.net_file, "warehouse.net.xml");
  for (const char* f : {"warehouse.net.xml", "robots.rou.xml", "scenario.sumocfg", "scenario.toml"})
    EXPECT_TRUE(fs::is_regular_file(dir / f)) << f;
  EXPECT_EQ(Slurp(dir / "warehouse.net.xml"), Slurp(WarehouseNetwork()));
  // No staging directory left beside it.
  for (const auto& e : fs::directory_iterator(dir.parent_path()))
    EXPECT_EQ(e.path().filename().string().find(".partial"), std::string::npos) << e.path();

  EXPECT_EQ(ResolveScenarioPath(dir.string()), (dir / "scenario.toml").string());
  const ScenarioConfig back = LoadScenario((dir / "scenario.toml").string());
  ScenarioConfig expected = sc;
  expected.network = (dir / "warehouse.net.xml").string();
  expected.routes = (dir / "robots.rou.xml").string();
  EXPECT_EQ(back, expected);
  const auto stream = GenerateStream(sc, Net().geometry, 5);
  EXPECT_EQ(info.robots, stream.size());
  ExpectSameStream(LoadStream(back, LoadSumoIntersection(back.network)), stream);

  const std::string cfg = Slurp(dir / "scenario.sumocfg");
  for (const char* part :
       {"<net-file value=\"warehouse.net.xml\"/>", "<route-files value=\"robots.rou.xml\"/>",
        "<end value=\"720\"/>", "<step-length value=\"0.1\"/>",
        "<step-method.ballistic value=\"true\"/>", "<collision.check-junctions value=\"true\"/>",
        "<collision.action value=\"warn\"/>", "<time-to-teleport value=\"-1\"/>",
        "<seed value=\"5\"/>"})
    EXPECT_NE(cfg.find(part), std::string::npos) << part;

  // Written again: replaced in place.
  sc.seed = 6;
  EXPECT_NE(WriteScenarioDirectory(dir, sc, DemandForm::kVehicles).robots, 0u);
  EXPECT_EQ(LoadScenario((dir / "scenario.toml").string()).seed, 6u);
}

TEST(ScenarioDirectory, DirectoryWithoutScenarioTomlIsAClearError) {
  const fs::path dir = FreshTempDir("scen_dir_empty");
  const std::string msg = ErrorOf([&] { ResolveScenarioPath(dir.string()); });
  EXPECT_NE(msg.find(dir.string() + ": is a directory without scenario.toml"), std::string::npos)
      << msg;
}

TEST(ScenarioDirectory, FlowsDirectoryIsForSumosOwnToolsNotForIntmanRun) {
  ScenarioConfig sc = Scenario(TrafficMode::kBurst, ParameterMode::kHeterogeneous, 100);
  const fs::path dir = FreshTempDir("scen_dir_flows") / "flows";
  const ScenarioDirectoryInfo info = WriteScenarioDirectory(dir, sc, DemandForm::kFlows);
  EXPECT_EQ(info.robots, 0u);
  EXPECT_NEAR(info.expected_robots, 8 * 100 * MeanRate(sc.traffic, 1, 0, 100), 1e-9);
  ValidateFlowRouteFile((dir / "robots.rou.xml").string(), Net());
  const ScenarioConfig back = LoadScenario((dir / "scenario.toml").string());
  EXPECT_NE(ErrorOf([&] {
              LoadStream(back, Net());
            }).find("SUMO-native flows are run by SUMO's own tools"),
            std::string::npos);
  // A scenario whose robots come from a file has no [traffic] to make flows of.
  EXPECT_NE(ErrorOf([&] {
              WriteScenarioDirectory(dir.parent_path() / "x", back, DemandForm::kFlows);
            }).find("routes: the robots come from"),
            std::string::npos);
  EXPECT_FALSE(fs::exists(dir.parent_path() / "x"));
}

TEST(ScenarioDirectory, ScenarioWithLanesTheNetworkLacksWritesNothing) {
  ScenarioConfig sc = Scenario(TrafficMode::kHomogeneous, ParameterMode::kHeterogeneous, 100);
  sc.robots.lane_vmax_mps[12] = 1.0;
  const fs::path dir = FreshTempDir("scen_dir_lanes") / "out";
  for (DemandForm form : {DemandForm::kVehicles, DemandForm::kFlows}) {
    EXPECT_NE(ErrorOf([&] {
                WriteScenarioDirectory(dir, sc, form);
              }).find("robots.lane_vmax_mps.12: lane 12 is not in the network"),
              std::string::npos);
    EXPECT_FALSE(fs::exists(dir));
  }
}

// --- plain SUMO runs both forms -------------------------------------------------

std::string SumoBinary() {
#ifdef INTMAN_NETCONVERT
  return (fs::path(INTMAN_NETCONVERT).parent_path() / "sumo").string();
#else
  return "sumo";
#endif
}

// Departures SUMO reports: vehicle id -> departLane.
std::map<std::string, std::string> TripDepartLanes(const fs::path& tripinfo) {
  pugi::xml_document doc;
  EXPECT_TRUE(doc.load_file(tripinfo.c_str())) << tripinfo;
  std::map<std::string, std::string> lanes;
  for (pugi::xml_node t : doc.child("tripinfos").children("tripinfo"))
    lanes[t.attribute("id").value()] = t.attribute("departLane").value();
  return lanes;
}

TEST(PlainSumo, RunsBothFormsOfAScenarioDirectory) {
  ASSERT_TRUE(fs::exists(SumoBinary())) << SumoBinary();
  ScenarioConfig sc = LoadScenario(ResolveScenarioPath("sim-2"));
  sc.timing.duration_s = 60;
  sc.timing.warmup_s = 10;
  sc.traffic.mode = TrafficMode::kBurst;
  const fs::path root = FreshTempDir("plain_sumo");
  for (DemandForm form : {DemandForm::kVehicles, DemandForm::kFlows}) {
    SCOPED_TRACE(std::string(to_string(form)));
    const fs::path dir = root / std::string(to_string(form));
    WriteScenarioDirectory(dir, sc, form);
    const fs::path trips = dir / "tripinfo.xml";
    const auto r =
        RunCommand(fmt::format("cd '{}' && '{}' -c scenario.sumocfg --end 90 "
                               "--no-warnings --tripinfo-output '{}'",
                               dir.string(), SumoBinary(), trips.string()));
    ASSERT_EQ(r.exit_code, 0) << r.output;
    EXPECT_EQ(r.output.find("Error"), std::string::npos) << r.output;
    const auto departed = TripDepartLanes(trips);
    EXPECT_GT(departed.size(), 10u) << r.output;
    if (form == DemandForm::kVehicles) {
      // SUMO put every robot that finished on the approach lane of its path.
      std::map<std::string, int> lane_of;
      for (const auto& robot : ReadVehicleRouteFile((dir / "robots.rou.xml").string(), Net(), sc))
        lane_of["r" + std::to_string(robot.params.id)] = robot.params.lane;
      for (const auto& [id, lane] : departed)
        EXPECT_EQ(lane, Net().paths.at(lane_of.at(id) - 1).incoming_lane) << id;
    }
  }
}

}  // namespace
}  // namespace intman
