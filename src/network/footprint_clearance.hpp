#pragma once
// Clearances that keep the controller's 1-D safety model (docs/design.md §2.3, (4), (6))
// exact for the rigid rectangles SUMO actually poses.
//
// SUMO 1.15 poses a robot of length L and width W as a rectangle whose front
// is on the lane shape (lane position p lies p * shape length / lane length
// along that lane's shape) and whose heading points from the back position,
// L behind along the lanes (the start of the first lane when that is closer),
// to the front (MSVehicle::computeAngle). On a bend that rectangle lies along
// the chord and leaves the band its lane sweeps, so robots the 1-D model keeps
// apart can still overlap: followers at gap 0 on a turn, a turning robot whose
// rear swings into the next approach lane where a robot waits at x = 0.
//
// ComputeFootprintClearances finds, from the network alone, per lane
//  - entry and exit paddings a, b >= 0: every pair of positions (x_l, x_m) of
//    two conflicting lanes at which the rectangles overlap has
//    -a_l < x_l < w_l + L + b_l and the same for m, so (4) applied to these
//    padded conflict zones rules out every overlap;
//  - a rear-end clearance g >= 0: followers with x_j - L - x_i >= g never overlap;
// and checks that robots of compatible lanes never overlap anywhere.
//
// The search is conservative against its sampling: positions are cells of at
// most sample_step_m, and each cell stands for every position in it through a
// rectangle grown by how far the body can move within the cell (the front moves
// at most the cell length, the heading turns at most asin(chord change / chord)).
// A cell pair whose grown rectangles overlap is halved, one side at a time,
// until they are apart or the cells are resolution_m long; the paddings and
// clearances cover every cell pair still overlapping then. The result holds
// for every position, not only for sampled ones.
// Coordinates x are the path's: the front's distance past the junction entry
// along the SUMO path (lane positions, RoI from -d to w + e).
#include <csignal>
#include <vector>

#include "network/sumo_network.hpp"

namespace intman {

struct LaneClearance {
  int lane = 0;                       // lane id
  double entry_padding_m = 0.0;       // a >= 0: the conflict zone starts at x = -a [m]
  double exit_padding_m = 0.0;        // b >= 0: it ends at x = w + L + b [m]
  double rear_end_clearance_m = 0.0;  // g >= 0: followers need x_j - L - x_i >= g [m]
};

enum class FootprintRelation {
  kCompatible,   // lanes not in each other's conflicts: any positions
  kConflicting,  // conflicting lanes: positions where (4) lets both be
  kFollowing,    // one lane, leader and follower
};

// How deep the posed rectangles of one lane pair overlap where the model
// allows both positions, with the fronts at the centres of the search's 5 mm
// cells (every position pair near the junction). For followers
// lane_a == lane_b, and x_a is the leader's.
struct PairFootprintOverlap {
  int lane_a = 0, lane_b = 0;
  FootprintRelation relation = FootprintRelation::kCompatible;
  // Without the clearances: (4) with 0 < x < w + L, (6) with gap >= 0. The
  // deepest overlap [m] (0 if none) and where (path coordinates [m]).
  // For compatible pairs the place is closest_m's.
  double before_m = 0.0;
  double before_x_a_m = 0.0, before_x_b_m = 0.0;
  // With them: the padded zones, gap >= g. 0 by construction.
  double after_m = 0.0;
  // Compatible pairs: the largest separating-axis value over the cell centre
  // pairs, as the safety checker measures it (> 0: overlap depth; <= 0: minus
  // the widest separating gap of the closest pair) [m]; 0 for other pairs.
  double closest_m = 0.0;
};

struct FootprintClearances {
  double robot_length_m = 0.0, robot_width_m = 0.0;
  double sample_step_m = 0.0;        // largest cell [m]
  double resolution_m = 0.0;         // smallest cell, where splitting stops [m]
  std::vector<LaneClearance> lanes;  // in the order of SumoIntersection::paths
  // The largest closest_m over all compatible pairs [m]: <= 0 (the search
  // has proven, for every position and not only the sampled ones, that no
  // compatible robots overlap, or it throws); minus it is how close they come.
  double worst_compatible_overlap_m = 0.0;
  int worst_compatible_lane_a = 0, worst_compatible_lane_b = 0;
  std::vector<PairFootprintOverlap> pairs;  // every lane pair and every lane's followers
};

// Pure function of the network's lane shapes and lengths (SumoLanePath's
// incoming_shape, internal_shapes, outgoing_shape) and of the robots' size; the
// conflict matrix is the network's (net.geometry). Throws std::invalid_argument
// for a non-positive or non-finite size, a path without shapes, or, naming the
// pair, two compatible lanes whose robots can overlap (narrower robots or a
// conflict between them are needed). Throws Interrupted once `interrupted` is
// set (a large junction takes a while).
FootprintClearances ComputeFootprintClearances(
    const SumoIntersection& net, double robot_length_m, double robot_width_m,
    const volatile std::sig_atomic_t* interrupted = nullptr);

// Moves each lane's controller coordinate to the padded zone (see
// LaneGeometry::zone_entry_offset_m): from the path's own d, w, e, which stay in
// net.paths, d' = d - a, w' = w + a + b, e' = e - b; zone_entry_offset_m = a and
// rear_end_clearance_m = g. Idempotent. Throws std::invalid_argument when a lane
// of the network has no clearance or an entry padding leaves no approach (d' <= 0).
void ApplyFootprintClearances(SumoIntersection& net, const FootprintClearances& clearances);

}  // namespace intman
