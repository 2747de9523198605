// intman network grid (network/grid_network.hpp): a warehouse grid laid out
// by netgenerate, every junction of it the paper's warehouse intersection
// (docs/design.md §2.4, §18.1) as the network loader derives it, links of the
// asked length chaining one junction's exits to the next one's approaches,
// the same bytes for the same spec, SUMO driving a route across it, and bad
// input refused in one line with nothing written.
#include "network/grid_network.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <csignal>
#include <set>
#include <string>
#include <vector>

#include "bad_input.hpp"
#include "junction_structure.hpp"
#include "network/network.hpp"
#include "run_helpers.hpp"
#include "util/input_error.hpp"
#include "util/output_directory.hpp"

namespace intman {
namespace {

namespace fs = std::filesystem;
using intman::testing::Conflicts;
using intman::testing::FreshTempDir;
using intman::testing::kWarehouseConflicts;
using intman::testing::RunCommand;
using intman::testing::Slurp;
using intman::testing::SumoFoes;

fs::path MakeGrid(const GridNetworkSpec& spec, const std::string& name) {
  const fs::path dir = FreshTempDir(name);
  WriteGridNetwork(spec, dir, name);
  return dir / (name + ".net.xml");
}

Network LoadGrid(const fs::path& net) {
  return LoadNetwork(net.string(), {.several_junctions = true});
}

// The junction ids netgenerate gives a grid: a letter per column, a digit per row.
std::set<std::string> GridIds(int columns, int rows) {
  std::set<std::string> ids;
  for (int c = 0; c < columns; ++c)
    for (int r = 0; r < rows; ++r) ids.insert(std::string(1, char('A' + c)) + std::to_string(r));
  return ids;
}

// Every junction is the warehouse's, with approaches and exits of the link
// length between junctions and of the boundary length towards a dead end.
void ExpectWarehouseJunctions(const fs::path& net_file, const GridNetworkSpec& spec) {
  const Network net = LoadGrid(net_file);
  std::set<std::string> ids;
  for (const SumoIntersection& j : net.junctions) {
    SCOPED_TRACE(j.junction_id);
    ids.insert(j.junction_id);
    ASSERT_EQ(j.paths.size(), 8u);
    EXPECT_EQ(Conflicts(j.geometry), kWarehouseConflicts);
    EXPECT_EQ(SumoFoes(net_file, j.junction_id, j.geometry), Conflicts(j.geometry));
    for (const Point2& p : j.junction_shape) {
      EXPECT_NEAR(std::abs(p.x - j.centre.x), 2 * spec.lane_width_m, 1e-3);
      EXPECT_NEAR(std::abs(p.y - j.centre.y), 2 * spec.lane_width_m, 1e-3);
    }
    for (const SumoLanePath& p : j.paths) {
      SCOPED_TRACE(p.id);
      const bool from_junction = net.Entered(EdgeOfSumoLane(p.incoming_lane)) != nullptr &&
                                 net.Entered(EdgeOfSumoLane(p.incoming_lane)) == &j;
      EXPECT_TRUE(from_junction);
      // The road it came along starts at a junction or at a dead end.
      bool from_managed = false;
      for (const SumoIntersection& k : net.junctions)
        for (const SumoLanePath& q : k.paths) from_managed |= q.outgoing_lane == p.incoming_lane;
      const SumoIntersection* next = net.Entered(EdgeOfSumoLane(p.outgoing_lane));
      EXPECT_NEAR(p.approach_length_m, from_managed ? spec.link_length_m : spec.boundary_length_m,
                  0.01);
      EXPECT_NEAR(p.exit_length_m, next ? spec.link_length_m : spec.boundary_length_m, 0.01);
      EXPECT_NEAR(p.width_m, spec.lane_width_m, 1e-9);
      EXPECT_NEAR(p.speed_limit_mps, spec.speed_limit_mps, 1e-9);
      const bool straight = p.id % 2 == 1;
      EXPECT_NEAR(p.intersection_length_m,
                  straight ? 4 * spec.lane_width_m : 2.5 * spec.lane_width_m * std::sqrt(2.0),
                  0.01);
      // An exit into the next junction is one of its approaches, lane for lane.
      if (next) {
        bool found = false;
        for (const SumoLanePath& q : next->paths) found |= q.incoming_lane == p.outgoing_lane;
        EXPECT_TRUE(found) << p.outgoing_lane;
      }
    }
  }
  EXPECT_EQ(ids, GridIds(spec.columns, spec.rows));
}

// The legs a robot takes from `lane` (a SUMO lane entering a junction) until
// it leaves the network: each lane path's exit is the next one's approach.
std::vector<RouteLeg> LegsFrom(const Network& net, const std::string& lane) {
  std::vector<RouteLeg> legs;
  std::string at = lane;
  while (const SumoIntersection* j = net.Entered(EdgeOfSumoLane(at))) {
    const SumoLanePath* path = nullptr;
    for (const SumoLanePath& p : j->paths)
      if (p.incoming_lane == at) path = &p;
    if (!path) break;
    legs.push_back({j->junction_id, path->id});
    at = path->outgoing_lane;
  }
  return legs;
}

TEST(GridNetwork, EveryJunctionOfTheThreeByThreeGridIsThePapersJunction) {
  const GridNetworkSpec spec;  // 3 x 3, links of 14 m, boundary roads of 7 m: the paper's
  ExpectWarehouseJunctions(MakeGrid(spec, "grid"), spec);
}

TEST(GridNetwork, AnotherSizeAndOtherLengthsGiveTheirOwnGrid) {
  const GridNetworkSpec spec{.columns = 2,
                             .rows = 4,
                             .link_length_m = 9.5,
                             .boundary_length_m = 3.25,
                             .lane_width_m = 0.6,
                             .speed_limit_mps = 1.2};
  ExpectWarehouseJunctions(MakeGrid(spec, "grid"), spec);
}

TEST(GridNetwork, LanesChainThroughTheGridStraightOnAndTurningLeft) {
  const Network net = LoadGrid(MakeGrid({}, "grid"));
  // Straight on along row 1 from the west: A1, B1, C1, out to the east.
  const std::vector<RouteLeg> straight = LegsFrom(net, "left1A1_0");
  ASSERT_EQ(straight.size(), 3u);
  EXPECT_EQ(RouteEdges(net, straight),
            (std::vector<std::string>{"left1A1", "A1B1", "B1C1", "C1right1"}));
  // Lane 1 turns left at every junction (one movement per lane, docs/design.md §2.4): from
  // the west into A1, north to A2, west out of the grid.
  const std::vector<RouteLeg> turning = LegsFrom(net, "left1A1_1");
  ASSERT_EQ(turning.size(), 2u);
  EXPECT_EQ(RouteEdges(net, turning), (std::vector<std::string>{"left1A1", "A1A2", "A2left2"}));
}

TEST(GridNetwork, TheSameSpecGivesTheSameBytes) {
  const GridNetworkSpec spec{.columns = 2, .rows = 2, .link_length_m = 11.0};
  const fs::path a = FreshTempDir("a"), b = FreshTempDir("b");
  WriteGridNetwork(spec, a, "grid");
  WriteGridNetwork(spec, b, "grid");
  for (const char* ext : {".nod.xml", ".edg.xml", ".con.xml", ".netccfg", ".net.xml"}) {
    const std::string bytes = Slurp(a / (std::string("grid") + ext));
    EXPECT_FALSE(bytes.empty()) << ext;
    EXPECT_EQ(bytes, Slurp(b / (std::string("grid") + ext))) << ext;
  }
  EXPECT_EQ(Slurp(a / "grid.net.xml").find(a.string()), std::string::npos);
  EXPECT_FALSE(fs::exists(a / ".netgenerate"));
}

TEST(GridNetwork, SumoDrivesARouteAcrossTheGrid) {
  const fs::path net = MakeGrid({}, "grid");
  const fs::path dir = net.parent_path();
  WriteTextFile(
      dir / "across.rou.xml",
      "<routes>\n"
      "  <vType id=\"robot\" length=\"0.75\" width=\"0.5\" minGap=\"0.1\" maxSpeed=\"1.5\"/>\n"
      "  <vehicle id=\"r\" type=\"robot\" depart=\"0\" departLane=\"0\">\n"
      "    <route edges=\"left1A1 A1B1 B1C1 C1right1\"/>\n"
      "  </vehicle>\n"
      "</routes>\n");
  const auto r = RunCommand("cd '" + dir.string() +
                            "' && sumo --no-step-log -n grid.net.xml -r across.rou.xml --end 200 "
                            "--tripinfo-output trips.xml 2>&1");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string trips = Slurp(dir / "trips.xml");
  EXPECT_NE(trips.find("<tripinfo id=\"r\""), std::string::npos) << r.output;
  EXPECT_NE(trips.find("arrivalLane=\"C1right1_0\""), std::string::npos) << trips;
}

TEST(GridNetworkBadInput, EachFieldOutOfRangeIsNamed) {
  const auto error = [](GridNetworkSpec spec) {
    try {
      CheckGridNetworkSpec(spec);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(error({.columns = 0}).find("--columns"), std::string::npos);
  EXPECT_NE(error({.rows = 101}).find("--rows"), std::string::npos);
  EXPECT_NE(error({.link_length_m = 0.0}).find("--link-length"), std::string::npos);
  EXPECT_NE(error({.boundary_length_m = -1.0}).find("--boundary-length"), std::string::npos);
  EXPECT_NE(error({.lane_width_m = NAN}).find("--lane-width"), std::string::npos);
  EXPECT_NE(error({.speed_limit_mps = INFINITY}).find("--speed-limit"), std::string::npos);
  EXPECT_EQ(error({}), "");
}

TEST(GridNetworkBadInput, TheCommandRefusesInOneLineAndWritesNothing) {
  const std::string grid = intman::testing::IntmanExe() + " network grid";
  intman::testing::ExpectCleanRefusals(
      "intman", {{grid + " --columns 0 --out g", "--columns"},
                 {grid + " --rows 1000000 --out g", "--rows"},
                 {grid + " --link-length -2 --out g", "--link-length"},
                 {grid + " --link-length 0.05 --out g", "--link-length"},
                 {grid + " --boundary-length nan --out g", "--boundary-length"},
                 {grid + " --lane-width 0.0004 --out g", "--lane-width"},
                 {grid + " --speed-limit 1e300 --out g", "--speed-limit"},
                 {grid + " --out 'a&b'", "--out: the directory's name 'a&b'"},
                 {grid + " --out x--y", "--out: the directory's name 'x--y'"},
                 {grid + " --out mine", "mine", {{"mine/notes.txt", "a user's file"}}},
                 {"env PATH=/nonexistent " + grid + " --out g",
                  "netgenerate: cannot be started: No such file or directory (is SUMO installed?)"},
                 {grid, "--out"}});
}

TEST(GridNetworkBadInput, AnInterruptEndsItWithNothingWritten) {
  const fs::path dir = FreshTempDir("interrupt");
  const auto r = intman::testing::InterruptAfter(
      intman::testing::IntmanExe(),
      {"network", "grid", "--columns", "60", "--rows", "60", "--out", "g"}, dir, 1.5, SIGINT);
  EXPECT_TRUE(r.exited);
  EXPECT_EQ(r.status, 128 + SIGINT);
  EXPECT_LT(r.after_signal_s, 1.0);
  EXPECT_TRUE(fs::is_empty(dir)) << "something was left in " << dir;
}

// Padding a grid's junctions for the robots' footprint takes about 0.2 s a
// junction (7 s for 6 x 6): every command that prepares a network ends within
// a second of an interrupt while it does, and leaves nothing behind.
TEST(GridNetworkBadInput, AnInterruptWhileTheJunctionsArePaddedEndsWithinASecond) {
  const fs::path dir = FreshTempDir("interrupt_padding");
  const std::string exe = intman::testing::IntmanExe();
  ASSERT_EQ(RunCommand("cd '" + dir.string() + "' && " + exe +
                       " network grid --quiet --columns 6 --rows 6 --out g")
                .exit_code,
            0);
  const auto before = intman::testing::Tree(dir);
  const std::vector<std::vector<std::string>> commands = {
      {"run", "--quiet", "--scenario", "grid3x3", "--network", "g/g.net.xml", "--out", "r"},
      {"network", "check", "--scenario", "grid3x3", "--network", "g/g.net.xml"},
      {"scenario", "generate", "--quiet", "--scenario", "grid3x3", "--grid-sizes", "6x6", "--rates",
       "0.1", "--seeds", "1", "--out", "s"},
  };
  for (const auto& args : commands) {
    SCOPED_TRACE(args.front());
    // 1.5 s: past the sanitized build's start, well before 36 junctions are padded.
    const auto r = intman::testing::InterruptAfter(exe, args, dir, 1.5, SIGTERM);
    ASSERT_TRUE(r.exited) << "killed by signal " << r.status;
    EXPECT_EQ(r.status, 128 + SIGTERM);
    EXPECT_LT(r.after_signal_s, 1.0);
    EXPECT_TRUE(intman::testing::Tree(dir) == before) << "it left something, or changed a file";
  }
}

}  // namespace
}  // namespace intman
