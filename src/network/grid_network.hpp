#pragma once
// A warehouse grid of the paper's junction (docs/design.md §18.1): columns x
// rows junctions of two roads crossing, each road 2 + 2 lanes, every junction
// the warehouse intersection (docs/design.md §2.4: lane 0 straight, lane 1 left
// along a straight chord), links of one length between junctions, and a road
// of the boundary length out to a dead end beyond every junction of the edge.
// SUMO's netgenerate lays the grid out; the connections are written here;
// netconvert builds the network.
#include <csignal>
#include <filesystem>
#include <string>

namespace intman {

struct GridNetworkSpec {
  int columns = 3;                 // junctions along x
  int rows = 3;                    // junctions along y
  double link_length_m = 14.0;     // lane length between two junctions: one's exit, the next's
                                   // approach [m]
  double boundary_length_m = 7.0;  // lane length from a dead end to the junction beyond [m]
  double lane_width_m = 0.7;
  double speed_limit_mps = 1.5;
};

// Throws InputError naming the field (e.g. "--rows: ...") for a spec out of range.
void CheckGridNetworkSpec(const GridNetworkSpec& spec);
// Throws InputError ("--out: ...") for a NAME that cannot name the files:
// letters, digits, '.', '_' and '-' only, not first, and no "--" (which an XML
// comment cannot hold).
void CheckGridNetworkName(const std::string& name);

// netgenerate's junction spacing for the spec: the link plus the junction's
// width (four lanes) [m].
double GridSpacing(const GridNetworkSpec& spec);

// Writes NAME.nod.xml, NAME.edg.xml, NAME.con.xml, NAME.netccfg (the plain
// sources, for SUMO's own tools) and NAME.net.xml into `dir`, which exists.
// Runs netgenerate and netconvert (found on PATH) in `dir`; throws InputError
// with the tool's error line if one fails or cannot be started, and
// Interrupted when `interrupted` is set (or a SIGINT or SIGTERM ended the
// tool). The same spec gives the same bytes (no date in the files).
void WriteGridNetwork(const GridNetworkSpec& spec, const std::filesystem::path& dir,
                      const std::string& name,
                      const volatile std::sig_atomic_t* interrupted = nullptr);

}  // namespace intman
