// The links of a network of junctions (run/network_links.hpp; docs/design.md §18.2)
// on the 3 x 3 grid: one per lane between two junctions, each J's exit
// and K's approach, with the offset of K's coordinate equal to the junction
// spacing on the straight lanes (which have no padding) and equal for the two
// turning lanes of each pair; condition (C) and `intman network check`: a
// link too short for a stop from the speed bound, or a boundary approach, is
// refused in one line naming it, and the CSV reads back as the links.
#include "run/network_links.hpp"
#include "run/prepared_run.hpp"

#include <gtest/gtest.h>

#include <set>
#include <sstream>
#include <string>

#include "bad_input.hpp"
#include "intman/stopping_distance.hpp"
#include "network/grid_network.hpp"
#include "run_helpers.hpp"
#include "util/data_paths.hpp"
#include "util/input_error.hpp"

namespace intman {
namespace {

namespace fs = std::filesystem;
using testing::FreshTempDir;
using testing::IntmanExe;
using testing::RunCommand;

ScenarioConfig OnNetwork(const std::string& network) {
  ScenarioConfig sc = LoadScenario(ResolveScenarioPath("default"));
  sc.network = network;
  return sc;
}

TEST(NetworkLinks, TheThreeByThreeGridHasALinkPerLaneBetweenJunctions) {
  const ScenarioConfig sc = OnNetwork("@grid3x3");
  const PreparedNetwork net = PrepareNetwork(sc, ResolveNetworkPath(sc.network), true);
  const double length = sc.robots.length_m;
  const std::vector<ChainedLink> links = ChainedLinks(net.network, length);
  // 12 roads between junctions, two directions, two lanes each.
  ASSERT_EQ(links.size(), 48u);
  std::set<std::string> lanes;
  const double spacing = GridSpacing({});
  for (const ChainedLink& l : links) {
    SCOPED_TRACE(l.lane);
    lanes.insert(l.lane);
    const SumoLanePath& p = net.network.PathOf({l.from_junction, l.from_path});
    const SumoLanePath& q = net.network.PathOf({l.to_junction, l.to_path});
    EXPECT_EQ(p.outgoing_lane, l.lane);
    EXPECT_EQ(q.incoming_lane, l.lane);
    EXPECT_NEAR(l.length_m, 14.0, 1e-9);
    const LaneGeometry& exit = net.network.Find(l.from_junction)->geometry.lane(l.from_path);
    EXPECT_NEAR(l.split_m, exit.intersection_length_m + length, 1e-12);
    EXPECT_NEAR(l.approach_m, l.offset_m - l.split_m, 1e-12);
    if (l.from_path % 2 == 1) {
      // Straight on through J and K: no padding, so K's stop line is one
      // junction spacing past J's.
      EXPECT_EQ(l.to_path % 2, 1);
      EXPECT_NEAR(l.offset_m, spacing, 1e-9);
    } else {
      // Turning at both (lane 1 turns left at every junction): J's turn and
      // the lane, K's padding taken off as J's was added.
      EXPECT_EQ(l.to_path % 2, 0);
      EXPECT_NEAR(l.offset_m, 2.475 + 14.0, 2e-3);
    }
    EXPECT_GE(l.approach_m, NeededApproach(sc, net.network, l));
    // A robot leaves J at p's bound: the default scenario's turning lane 8
    // (1.5 m/s) onto lane 6 (1.0 m/s) needs the stop from 1.5 m/s.
    if (l.from_path == 8 && l.to_path == 6)
      EXPECT_DOUBLE_EQ(NeededApproach(sc, net.network, l),
                       GridStoppingDistance(1.5, sc.timing.plan_step_s, sc.robots.umin_mps2));
  }
  EXPECT_EQ(lanes.size(), 48u);
  EXPECT_NO_THROW(CheckChainedApproaches(sc, net.network, links));
  EXPECT_NO_THROW(CheckBoundaryApproaches(sc, net.network, links));
}

TEST(NetworkLinks, ALinkTooShortForAStopFromTheSpeedBoundIsNamed) {
  const fs::path dir = FreshTempDir("short");
  WriteGridNetwork({.columns = 2, .rows = 1, .link_length_m = 1.5}, dir, "short");
  const ScenarioConfig sc = OnNetwork((dir / "short.net.xml").string());
  const PreparedNetwork net = PrepareNetwork(sc, sc.network, true);
  const auto links = ChainedLinks(net.network, sc.robots.length_m);
  ASSERT_EQ(links.size(), 4u);
  try {
    CheckChainedApproaches(sc, net.network, links);
    FAIL() << "no refusal";
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("link '"), std::string::npos) << m;
    EXPECT_NE(m.find("from junction 'A0' to 'B0'"), std::string::npos) << m;
    EXPECT_NE(m.find("needs 0.750 m"), std::string::npos) << m;
  }
}

TEST(NetworkCheck, PrintsTheLinksAsCsvAndRefusesShortOnesInOneLine) {
  const auto r = RunCommand(IntmanExe() + " network check --network @grid3x3 2>&1");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::istringstream lines(r.output);
  std::string header, line;
  std::getline(lines, header);
  EXPECT_EQ(header,
            "lane,from_junction,from_path,to_junction,to_path,length_m,offset_m,split_m,"
            "approach_m,needed_m");
  int rows = 0;
  while (std::getline(lines, line)) ++rows;
  EXPECT_EQ(rows, 48);

  const fs::path dir = FreshTempDir("nets");
  WriteGridNetwork({.columns = 2, .rows = 1, .link_length_m = 1.5}, dir, "short");
  WriteGridNetwork({.columns = 2, .rows = 1, .boundary_length_m = 0.6}, dir, "edge");
  const std::string check = IntmanExe() + " network check --network ";
  testing::ExpectCleanRefusals(
      "intman", {{check + (dir / "short.net.xml").string(), "link '"},
                 {check + (dir / "edge.net.xml").string(), "its approach from the boundary is"},
                 {check + "nowhere.net.xml", "nowhere.net.xml"},
                 {check + "''", "--network: empty"},
                 {IntmanExe() + " network check --scenario nosuch", "nosuch"},
                 {IntmanExe() + " network", "A subcommand is required"}});
}

}  // namespace
}  // namespace intman
