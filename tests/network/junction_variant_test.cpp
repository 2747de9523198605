// intman network junction (network/junction_variant.hpp): junctions of a
// family as the network loader derives them (the movements asked for, every
// lane one movement, approaches and exits of the asked lengths, the conflicts
// SUMO's own foe matrix gives), a run on each that the independent checker
// passes, the same bytes for the same spec, and bad input refused in one line
// with nothing written.
#include "network/junction_variant.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <set>
#include <string>
#include <vector>

#include "bad_input.hpp"
#include "junction_structure.hpp"
#include "network/network.hpp"
#include "run_helpers.hpp"

namespace intman {
namespace {

namespace fs = std::filesystem;
using intman::testing::ConflictMap;
using intman::testing::Conflicts;
using intman::testing::FreshTempDir;
using intman::testing::kWarehouseConflicts;
using intman::testing::RunCommand;
using intman::testing::Slurp;
using intman::testing::SumoFoes;

struct Variant {
  std::string name;
  JunctionVariantSpec spec;
  size_t paths;  // the movements, counted by hand
};

// Five that differ in every knob: the paper's movements, three lanes a road
// with both turns, a T with both turns, no turning lanes, a T of right turns.
std::vector<Variant> Variants() {
  return {
      {"paper", {}, 8},
      {"wide",
       {.straight_lanes = 2,
        .right_turns = true,
        .approach_length_m = 9.0,
        .exit_length_m = 5.0,
        .lane_width_m = 0.8},
       16},
      {"tee", {.roads = 3, .right_turns = true, .speed_limit_mps = 1.0}, 6},
      {"straight", {.straight_lanes = 2, .left_turns = false, .lane_width_m = 1.0}, 8},
      {"tee_right",
       {.roads = 3,
        .left_turns = false,
        .right_turns = true,
        .approach_length_m = 12.0,
        .exit_length_m = 4.0},
       4},
  };
}

fs::path Make(const Variant& v) {
  const fs::path dir = FreshTempDir("variant_" + v.name);
  WriteJunctionVariant(v.spec, dir, v.name);
  return dir / (v.name + ".net.xml");
}

TEST(JunctionVariant, EachHasTheMovementsLengthsAndConflictsAskedFor) {
  for (const Variant& v : Variants()) {
    SCOPED_TRACE(v.name);
    EXPECT_EQ(static_cast<size_t>(JunctionVariantPaths(v.spec)), v.paths);
    const fs::path net = Make(v);
    const Network n = LoadNetwork(net.string());
    ASSERT_EQ(n.junctions.size(), 1u);
    const SumoIntersection& j = n.junctions.front();
    ASSERT_EQ(j.paths.size(), v.paths);
    std::set<std::string> incoming, outgoing;
    for (const SumoLanePath& p : j.paths) {
      SCOPED_TRACE(p.id);
      EXPECT_TRUE(incoming.insert(p.incoming_lane).second) << "two movements on one lane";
      EXPECT_TRUE(outgoing.insert(p.outgoing_lane).second) << "two movements onto one lane";
      EXPECT_NEAR(p.approach_length_m, v.spec.approach_length_m, 2e-3);
      EXPECT_NEAR(p.exit_length_m, v.spec.exit_length_m, 2e-3);
      EXPECT_NEAR(p.width_m, v.spec.lane_width_m, 1e-9);
      EXPECT_NEAR(p.speed_limit_mps, v.spec.speed_limit_mps, 1e-9);
    }
    // The loader's conflicts (swept areas overlapping) hold every foe of
    // SUMO's own matrix, and there are some. They may hold more: a right turn
    // that cuts its corner sweeps into the straight lane beside it.
    const ConflictMap conflicts = Conflicts(j.geometry);
    size_t conflicting = 0;
    for (const auto& [lane, foes] : SumoFoes(net, j.junction_id, j.geometry)) {
      for (int foe : foes) EXPECT_EQ(conflicts.at(lane).count(foe), 1u) << lane << " x " << foe;
      conflicting += conflicts.at(lane).size();
    }
    EXPECT_GT(conflicting, 0u);
    if (v.name != "paper") continue;
    // The defaults are the warehouse junction: its conflicts, its crossings
    // (4w straight on, the chord 2.5 w sqrt 2 turning left).
    EXPECT_EQ(conflicts, kWarehouseConflicts);
    for (const SumoLanePath& p : j.paths)
      EXPECT_NEAR(
          p.intersection_length_m,
          p.id % 2 == 1 ? 4 * v.spec.lane_width_m : 2.5 * v.spec.lane_width_m * std::sqrt(2.0),
          0.01)
          << p.id;
  }
}

TEST(JunctionVariant, TheSameSpecGivesTheSameBytes) {
  const Variant v = Variants()[1];
  const fs::path a = Make(v);
  const fs::path b = FreshTempDir("variant_again") / (v.name + ".net.xml");
  WriteJunctionVariant(v.spec, b.parent_path(), v.name);
  for (const char* ext : {".net.xml", ".nod.xml", ".edg.xml", ".con.xml", ".netccfg"}) {
    SCOPED_TRACE(ext);
    EXPECT_EQ(Slurp(a.parent_path() / (v.name + ext)), Slurp(b.parent_path() / (v.name + ext)));
  }
  EXPECT_FALSE(fs::exists(a.parent_path() / ".netconvert"));
}

// The command writes each variant, and a run on it (the kinematic world,
// robots of any lane count: sim-3's) is one the independent checker passes.
TEST(JunctionVariant, ARunOnEveryVariantPassesTheChecker) {
  const std::string exe = intman::testing::IntmanExe();
  const std::vector<std::vector<std::string>> commands = {
      {"paper", ""},
      {"wide", "--straight-lanes 2 --turns left,right --approach-length 9 --exit-length 5"},
      {"tee", "--roads 3 --turns left,right --speed-limit 1.0"},
      {"straight", "--straight-lanes 2 --turns none --lane-width 1.0"},
      {"tee_right", "--roads 3 --turns right --approach-length 12 --exit-length 4"},
  };
  for (const auto& c : commands) {
    SCOPED_TRACE(c[0]);
    const fs::path dir = FreshTempDir("variant_run_" + c[0]);
    const auto made = RunCommand("cd '" + dir.string() + "' && " + exe + " network junction " +
                                 c[1] + " --quiet --out " + c[0]);
    ASSERT_EQ(made.exit_code, 0) << made.output;
    const auto run = RunCommand("cd '" + dir.string() + "' && " + exe +
                                " run --quiet --scenario sim-3 --backend kinematic --duration 120 "
                                "--network " +
                                c[0] + "/" + c[0] + ".net.xml --out r");
    ASSERT_EQ(run.exit_code, 0) << run.output;
    const auto check =
        RunCommand(std::string(INTMAN_CHECK_EXE) + " '" + (dir / "r").string() + "'");
    EXPECT_EQ(check.exit_code, 0) << check.output;
    EXPECT_NE(check.output.find("result: OK, no violations"), std::string::npos) << check.output;
    EXPECT_NE(Slurp(dir / "r" / "robots.csv").find('\n'), std::string::npos);
  }
}

TEST(JunctionVariantBadInput, TheCommandRefusesInOneLineAndWritesNothing) {
  const std::string junction = intman::testing::IntmanExe() + " network junction";
  intman::testing::ExpectCleanRefusals(
      "intman",
      {{junction + " --roads 5 --out j", "--roads: must be 3 (a T) or 4, got 5"},
       {junction + " --straight-lanes -1 --out j", "--straight-lanes"},
       {junction + " --straight-lanes 9 --out j", "--straight-lanes"},
       {junction + " --turns up --out j", "--turns: 'up' is not one of"},
       {junction + " --straight-lanes 0 --turns none --out j", "fewer than two movements"},
       {junction + " --approach-length 0 --out j", "--approach-length"},
       {junction + " --exit-length inf --out j", "--exit-length"},
       {junction + " --lane-width nan --out j", "--lane-width"},
       {junction + " --speed-limit -1 --out j", "--speed-limit"},
       {junction + " --out 'a b'", "--out: the directory's name 'a b'"},
       {junction + " --out mine", "mine", {{"mine/notes.txt", "a user's file"}}},
       {"env PATH=/nonexistent " + junction + " --out j",
        "netconvert: cannot be started: No such file or directory (is SUMO installed?)"},
       {junction, "--out"}});
}

}  // namespace
}  // namespace intman
