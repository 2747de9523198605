#pragma once
// One junction of a family (issue 35: training across junction geometries):
// three or four roads meeting at a square junction, every incoming lane with
// one movement of its own and every movement onto an exit lane of its own, so
// that each lane carries one lane path (docs/design.md §18.7). The knobs are
// the ones a family varies: lanes going straight on per road, turning lanes
// or not, lane width, approach and exit lengths, speed limit. The plain
// sources are written here and SUMO's netconvert builds the network; left
// turns follow the straight chord the warehouse's do (docs/design.md §2.4),
// right turns netconvert's curve. The defaults give the warehouse junction.
#include <csignal>
#include <filesystem>
#include <string>

namespace intman {

struct JunctionVariantSpec {
  int roads = 4;           // 4: a crossing; 3: a T (no road to the west)
  int straight_lanes = 1;  // lanes per road that go straight on
  bool left_turns = true;  // a left-turn lane on every road with a road to its left
  bool right_turns = false;
  double approach_length_m = 7.0;  // incoming lanes, from their dead end to the junction [m]
  double exit_length_m = 7.0;      // outgoing lanes, from the junction to their dead end [m]
  double lane_width_m = 0.7;
  double speed_limit_mps = 1.5;
};

// Throws InputError naming the option (e.g. "--roads: ...") for a spec out of
// range or one without two movements.
void CheckJunctionVariantSpec(const JunctionVariantSpec& spec);

// The number of lane paths (movements) the spec gives.
int JunctionVariantPaths(const JunctionVariantSpec& spec);

// Writes NAME.nod.xml, NAME.edg.xml, NAME.con.xml, NAME.netccfg and
// NAME.net.xml into `dir`, which exists, running netconvert (found on PATH)
// there. Throws as WriteGridNetwork does; the same spec gives the same bytes.
void WriteJunctionVariant(const JunctionVariantSpec& spec, const std::filesystem::path& dir,
                          const std::string& name,
                          const volatile std::sig_atomic_t* interrupted = nullptr);

}  // namespace intman
