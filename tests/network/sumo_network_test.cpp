// LoadSumoNetwork: the paper's warehouse intersection as netconvert builds it,
// generated variants (other approach length, one lane per road, SUMO's own
// turning arcs) and every kind of bad input.
#include "network/sumo_network.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <iostream>
#include <map>
#include <pugixml.hpp>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <tuple>
#include <vector>

#include "junction_structure.hpp"
#include "run_helpers.hpp"
#include "util/input_error.hpp"

namespace intman {
namespace {

namespace fs = std::filesystem;
using intman::testing::ConflictMap;
using intman::testing::Conflicts;
using intman::testing::FreshTempDir;
using intman::testing::kWarehouseConflicts;
using intman::testing::RunCommand;
using intman::testing::SumoFoes;
using intman::testing::WarehouseNetwork;

std::string Netconvert() {
#ifdef INTMAN_NETCONVERT
  return INTMAN_NETCONVERT;
#else
  return "netconvert";
#endif
}

std::string ReadFile(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void WriteFile(const fs::path& p, const std::string& text) { std::ofstream(p) << text; }

void PrintGeometry(const SumoIntersection& s) {
  for (const auto& p : s.paths) {
    std::cout << "lane " << p.id << ": " << p.incoming_lane << " -> ";
    for (const auto& i : p.internal_lanes) std::cout << i << " ";
    std::cout << "-> " << p.outgoing_lane << "  d=" << p.approach_length_m
              << " w=" << p.intersection_length_m << " e=" << p.exit_length_m
              << " width=" << p.width_m << "  conflicts {";
    const auto& c = s.geometry.lane(p.id).conflicts;
    for (size_t k = 0; k < c.size(); ++k) std::cout << (k ? "," : "") << c[k];
    std::cout << "}\n";
  }
}

TEST(SumoNetwork, WarehouseLanesLengthsAndConflicts) {
  const SumoIntersection s = LoadSumoIntersection(WarehouseNetwork().string());
  PrintGeometry(s);
  const Geometry& g = s.geometry;
  ASSERT_EQ(g.num_lanes(), 8);
  EXPECT_EQ(s.junction_id, "c");
  EXPECT_EQ(Conflicts(g), kWarehouseConflicts);
  // Approaches N, E, S, W; lane 0 (outer) straight, lane 1 (inner) turning left.
  const char* roads[] = {"n", "e", "s", "w"};
  const char* left_of[] = {"e", "s", "w", "n"};
  const char* opposite[] = {"s", "w", "n", "e"};
  for (int a = 0; a < 4; ++a) {
    const LaneGeometry& straight = g.lane(2 * a + 1);
    const LaneGeometry& turn = g.lane(2 * a + 2);
    EXPECT_EQ(straight.incoming_lane, std::string(roads[a]) + "_in_0");
    EXPECT_EQ(straight.outgoing_lane, std::string(opposite[a]) + "_out_0");
    EXPECT_EQ(turn.incoming_lane, std::string(roads[a]) + "_in_1");
    EXPECT_EQ(turn.outgoing_lane, std::string(left_of[a]) + "_out_1");
    for (const LaneGeometry* l : {&straight, &turn}) {
      EXPECT_NEAR(l->approach_length_m, 7.00, 0.01) << l->id;
      EXPECT_NEAR(l->exit_length_m, 7.00, 0.01) << l->id;
      EXPECT_NEAR(l->width_m, 0.70, 1e-9) << l->id;
      EXPECT_EQ(s.paths[static_cast<size_t>(l->id - 1)].internal_lanes.size(), 1u) << l->id;
    }
    EXPECT_NEAR(straight.intersection_length_m, 2.80, 0.01);
    EXPECT_NEAR(turn.intersection_length_m, 2.475, 0.01);
  }
  // The junction is the 2.8 m square around the origin.
  for (const Point2& p : s.junction_shape) {
    EXPECT_NEAR(std::abs(p.x), 1.4, 1e-6);
    EXPECT_NEAR(std::abs(p.y), 1.4, 1e-6);
  }
}

TEST(SumoNetwork, WarehouseConflictsEqualSumoFoes) {
  const fs::path net = WarehouseNetwork();
  const Geometry g = LoadSumoNetwork(net.string());
  EXPECT_EQ(SumoFoes(net, "c", g), Conflicts(g));
}

// Plain-XML sources of a cross with `lanes` lanes per direction of width
// `width`, approach and exit length `length`; `connections` is the body of
// the .con.xml. The junction gets an explicit square shape so that edges are
// cut exactly at its border.
fs::path BuildCross(const std::string& name, int lanes, double width, double length,
                    const std::string& junction_type, const std::string& connections,
                    const std::string& extra_options = "") {
  const fs::path dir = FreshTempDir("sumo_network_" + name);
  const double h = lanes * width;  // half the junction side
  const double r = h + length;
  std::ostringstream nod;
  nod << "<nodes>\n  <node id=\"c\" x=\"0\" y=\"0\" type=\"" << junction_type << "\" shape=\"" << -h
      << "," << -h << " " << h << "," << -h << " " << h << "," << h << " " << -h << "," << h
      << "\"/>\n"
      << "  <node id=\"n\" x=\"0\" y=\"" << r << "\"/>\n  <node id=\"e\" x=\"" << r
      << "\" y=\"0\"/>\n  <node id=\"s\" x=\"0\" y=\"" << -r << "\"/>\n  <node id=\"w\" x=\"" << -r
      << "\" y=\"0\"/>\n</nodes>\n";
  std::ostringstream edg;
  edg << "<edges>\n";
  for (const char* road : {"n", "e", "s", "w"}) {
    edg << "  <edge id=\"" << road << "_in\" from=\"" << road << "\" to=\"c\" numLanes=\"" << lanes
        << "\" width=\"" << width << "\" speed=\"1.5\"/>\n";
    edg << "  <edge id=\"" << road << "_out\" from=\"c\" to=\"" << road << "\" numLanes=\"" << lanes
        << "\" width=\"" << width << "\" speed=\"1.5\"/>\n";
  }
  edg << "</edges>\n";
  WriteFile(dir / "x.nod.xml", nod.str());
  WriteFile(dir / "x.edg.xml", edg.str());
  WriteFile(dir / "x.con.xml", "<connections>\n" + connections + "</connections>\n");
  const fs::path net = dir / "x.net.xml";
  const auto result = RunCommand(
      Netconvert() + " --xml-validation never --offset.disable-normalization " + "--precision 3 " +
      extra_options + " -n " + (dir / "x.nod.xml").string() + " -e " +
      (dir / "x.edg.xml").string() + " -x " + (dir / "x.con.xml").string() + " -o " + net.string());
  EXPECT_EQ(result.exit_code, 0) << result.output;
  return net;
}

TEST(SumoNetwork, OneStraightLanePerRoadWithLongerApproach) {
  // netconvert's default turnarounds at the dead ends are kept: they are no
  // movement through the intersection and must not count as junctions.
  const fs::path net = BuildCross("straight", 1, 0.7, 12.0, "priority",
                                  "  <connection from=\"n_in\" to=\"s_out\"/>\n"
                                  "  <connection from=\"e_in\" to=\"w_out\"/>\n"
                                  "  <connection from=\"s_in\" to=\"n_out\"/>\n"
                                  "  <connection from=\"w_in\" to=\"e_out\"/>\n");
  const SumoIntersection s = LoadSumoIntersection(net.string());
  PrintGeometry(s);
  const Geometry& g = s.geometry;
  ASSERT_EQ(g.num_lanes(), 4);
  const char* roads[] = {"n", "e", "s", "w"};
  for (int a = 0; a < 4; ++a) {
    const LaneGeometry& l = g.lane(a + 1);
    EXPECT_EQ(l.incoming_lane, std::string(roads[a]) + "_in_0");
    EXPECT_NEAR(l.approach_length_m, 12.0, 0.01);
    EXPECT_NEAR(l.intersection_length_m, 1.4, 0.01);
    EXPECT_NEAR(l.exit_length_m, 12.0, 0.01);
  }
  // Perpendicular lanes conflict; opposite ones only touch along the centre line.
  const ConflictMap expected = {{1, {2, 4}}, {2, {1, 3}}, {3, {2, 4}}, {4, {1, 3}}};
  EXPECT_EQ(Conflicts(g), expected);
  EXPECT_EQ(SumoFoes(net, "c", g), expected);
}

TEST(SumoNetwork, DefaultTurningArcsAddTheOppositeTurnConflict) {
  // The warehouse without the straight-chord turn shapes, at a priority
  // junction: SUMO's arcs bring the opposite left turns within a robot width
  // of each other (docs/design.md §2.4), and netconvert splits two of the turns at an
  // internal junction (their waiting point), which the loader follows.
  std::string cons;
  for (const auto& [from, straight, left] :
       {std::tuple{"n", "s", "e"}, {"e", "w", "s"}, {"s", "n", "w"}, {"w", "e", "n"}}) {
    cons += std::string("  <connection from=\"") + from + "_in\" to=\"" + straight +
            "_out\" fromLane=\"0\" toLane=\"0\"/>\n";
    cons += std::string("  <connection from=\"") + from + "_in\" to=\"" + left +
            "_out\" fromLane=\"1\" toLane=\"1\"/>\n";
  }
  const fs::path net = BuildCross("arcs", 2, 0.7, 7.0, "priority", cons, "--no-turnarounds");
  const SumoIntersection s = LoadSumoIntersection(net.string());
  PrintGeometry(s);
  ASSERT_EQ(s.geometry.num_lanes(), 8);
  ConflictMap expected = kWarehouseConflicts;
  for (const auto& [a, b] : {std::pair{2, 6}, {4, 8}}) {
    expected[a].insert(b);
    expected[b].insert(a);
  }
  EXPECT_EQ(Conflicts(s.geometry), expected);
  size_t split = 0;
  for (const auto& p : s.paths) {
    double sum = 0;
    for (double len : p.internal_lengths_m) sum += len;
    EXPECT_DOUBLE_EQ(p.intersection_length_m, sum);
    if (p.internal_lanes.size() > 1) ++split;
  }
  EXPECT_GT(split, 0u) << "expected netconvert to build an internal junction";
}

// ---- bad input --------------------------------------------------------------

// Writes the warehouse network with `pattern` replaced by `replacement` (the
// pattern must match) and returns the path.
fs::path Corrupt(const std::string& name, const std::string& pattern,
                 const std::string& replacement) {
  const std::string text = ReadFile(WarehouseNetwork());
  const std::regex re(pattern);
  EXPECT_TRUE(std::regex_search(text, re)) << pattern;
  const fs::path p = FreshTempDir("sumo_network_bad") / (name + ".net.xml");
  WriteFile(p, std::regex_replace(text, re, replacement, std::regex_constants::format_first_only));
  return p;
}

void ExpectInputError(const fs::path& file, const std::string& fragment) {
  try {
    LoadSumoNetwork(file.string());
    ADD_FAILURE() << "no error for " << file;
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_EQ(msg.rfind(file.string() + ": ", 0), 0u) << msg;
    EXPECT_NE(msg.find(fragment), std::string::npos) << msg;
    EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
  }
}

TEST(SumoNetworkBadInput, MissingFile) {
  ExpectInputError(FreshTempDir("sumo_network_bad") / "absent.net.xml", "no such network file");
}

TEST(SumoNetworkBadInput, MalformedXml) {
  const std::string text = ReadFile(WarehouseNetwork());
  const fs::path p = FreshTempDir("sumo_network_bad") / "truncated.net.xml";
  WriteFile(p, text.substr(0, text.size() / 2));
  ExpectInputError(p, "malformed XML: ");
  ExpectInputError(p, " at offset ");
}

TEST(SumoNetworkBadInput, NotANetwork) {
  const fs::path p = FreshTempDir("sumo_network_bad") / "routes.xml";
  WriteFile(p, "<routes/>\n");
  ExpectInputError(p, "no <net> root element");
}

TEST(SumoNetworkBadInput, NoJunction) {
  ExpectInputError(Corrupt("nojunction", "type=\"right_before_left\"", "type=\"dead_end\""),
                   "no junction that incoming lanes cross");
}

TEST(SumoNetwork, JunctionWithoutMovementsIsNoCandidate) {
  // A regulated junction that no incoming lane crosses is not the intersection.
  const fs::path p = Corrupt("several", "<junction id=\"e\" type=\"dead_end\"",
                             "<junction id=\"e\" type=\"priority\"");
  EXPECT_EQ(Conflicts(LoadSumoNetwork(p.string())), kWarehouseConflicts);
}

TEST(SumoNetworkBadInput, SeveralJunctionsWithConnections) {
  fs::path p = Corrupt("several", "<junction id=\"e\" type=\"dead_end\"",
                       "<junction id=\"e\" type=\"priority\"");
  std::string text = ReadFile(p);
  text.replace(text.rfind("</net>"), 6,
               "<connection from=\"e_out\" to=\"e_in\" fromLane=\"0\" toLane=\"0\" dir=\"s\" "
               "state=\"M\"/>\n</net>");
  WriteFile(p, text);
  ExpectInputError(p, "several junctions that incoming lanes cross ('c', 'e')");
}

TEST(SumoNetworkBadInput, LaneWithoutConnection) {
  ExpectInputError(Corrupt("noconn", "<connection from=\"n_in\" [^>]*fromLane=\"0\"[^>]*/>", ""),
                   "incoming lane 'n_in_0' has no connection through junction 'c'");
}

TEST(SumoNetworkBadInput, LaneWithTwoConnections) {
  ExpectInputError(Corrupt("twoconn", "(<connection from=\"n_in\" [^>]*fromLane=\"0\"[^>]*/>)",
                           "$1<connection from=\"n_in\" to=\"e_out\" fromLane=\"0\" "
                           "toLane=\"0\" via=\":c_0_0\" dir=\"l\"/>"),
                   "incoming lane 'n_in_0' has 2 connections");
}

TEST(SumoNetworkBadInput, UnknownInternalLane) {
  ExpectInputError(Corrupt("unknownvia", "via=\":c_0_0\"", "via=\":c_99_0\""),
                   "refers to unknown lane ':c_99_0'");
}

TEST(SumoNetworkBadInput, UnknownOutgoingLane) {
  ExpectInputError(
      Corrupt("unknownout", "(<connection from=\"n_in\" to=\"s_out\" [^>]*)toLane=\"0\"",
              "$1toLane=\"5\""),
      "refers to unknown lane 's_out_5'");
}

TEST(SumoNetworkBadInput, UnknownEdge) {
  ExpectInputError(Corrupt("unknownedge", "to=\"s_out\"", "to=\"nowhere\""),
                   "refers to unknown edge 'nowhere'");
}

TEST(SumoNetworkBadInput, NoInternalLinks) {
  ExpectInputError(Corrupt("novia", " via=\":c_0_0\"", ""), "has no internal lane (via)");
}

TEST(SumoNetworkBadInput, MissingLength) {
  ExpectInputError(Corrupt("nolength", "(<lane id=\"n_in_0\"[^>]*) length=\"[^\"]*\"", "$1"),
                   "lane 'n_in_0': missing attribute 'length'");
}

TEST(SumoNetworkBadInput, BadLength) {
  ExpectInputError(
      Corrupt("badlength", "(<lane id=\"e_out_1\"[^>]*) length=\"[^\"]*\"", "$1 length=\"seven\""),
      "lane 'e_out_1', attribute 'length': 'seven' is not a number");
}

TEST(SumoNetworkBadInput, MissingShape) {
  ExpectInputError(Corrupt("noshape", "(<lane id=\":c_1_0\"[^>]*) shape=\"[^\"]*\"", "$1"),
                   "lane ':c_1_0': missing attribute 'shape'");
}

TEST(SumoNetworkBadInput, BadShape) {
  ExpectInputError(
      Corrupt("badshape", "(<lane id=\":c_1_0\"[^>]*) shape=\"[^\"]*\"", "$1 shape=\"1.0;2.0\""),
      "lane ':c_1_0': bad shape point '1.0;2.0'");
}

// --- speed limits ------------------------------------------------------------

TEST(SumoNetwork, EachLaneCarriesTheLowestSpeedLimitAlongItsPath) {
  const SumoIntersection warehouse = LoadSumoIntersection(WarehouseNetwork().string());
  for (const auto& l : warehouse.geometry.lanes()) EXPECT_EQ(l.speed_limit_mps, 1.5) << l.id;
  // The exit s_out at 1.0 m/s and lane 3's internal lane at 0.8 m/s: lane 1
  // (n_in_0 -> s_out_0) and lane 4 (e_in_1 -> s_out_1) are limited by their
  // exit, lane 3 (e_in_0 -> w_out_0) inside the junction.
  std::string text = ReadFile(WarehouseNetwork());
  for (const auto& [lane, speed] : std::vector<std::pair<std::string, std::string>>{
           {"s_out_0", "1.000"}, {"s_out_1", "1.000"}, {":c_2_0", "0.800"}}) {
    const std::regex re("(<lane id=\"" + lane + "\"[^>]*) speed=\"[^\"]*\"");
    ASSERT_TRUE(std::regex_search(text, re)) << lane;
    text = std::regex_replace(text, re, "$1 speed=\"" + speed + "\"");
  }
  const fs::path p = FreshTempDir("sumo_network_speed_limits") / "slow_exit.net.xml";
  WriteFile(p, text);
  const SumoIntersection s = LoadSumoIntersection(p.string());
  const std::map<int, double> expected = {{1, 1.0}, {2, 1.5}, {3, 0.8}, {4, 1.0},
                                          {5, 1.5}, {6, 1.5}, {7, 1.5}, {8, 1.5}};
  for (const auto& l : s.geometry.lanes()) {
    EXPECT_EQ(l.speed_limit_mps, expected.at(l.id)) << "lane " << l.id;
    EXPECT_EQ(s.paths[static_cast<size_t>(l.id - 1)].speed_limit_mps, expected.at(l.id));
  }
}

TEST(SumoNetworkBadInput, MissingOrBadSpeedLimit) {
  ExpectInputError(Corrupt("nospeed", "(<lane id=\"n_in_0\"[^>]*) speed=\"[^\"]*\"", "$1"),
                   "lane 'n_in_0': missing attribute 'speed'");
  ExpectInputError(
      Corrupt("zerospeed", "(<lane id=\":c_1_0\"[^>]*) speed=\"[^\"]*\"", "$1 speed=\"0\""),
      "lane ':c_1_0', attribute 'speed': must be positive, got 0");
}

// Issue 31: a zero-length exit lane was accepted while zero-length approach
// and internal lanes were refused; every lane of a path needs a length > 0.
TEST(SumoNetworkBadInput, ZeroLengthLanesOfEveryKind) {
  for (const char* lane : {"n_in_0", ":c_1_0", "e_out_1"}) {
    const std::string pattern = std::string("(<lane id=\"") + lane + "\"[^>]*) length=\"[^\"]*\"";
    ExpectInputError(
        Corrupt(std::string("zero") + (lane[0] == ':' ? "internal" : lane), pattern,
                "$1 length=\"0.00\""),
        std::string("lane '") + lane + "', attribute 'length': must be positive, got 0");
  }
}

}  // namespace
}  // namespace intman
