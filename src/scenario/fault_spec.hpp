#pragma once
// Faults of a run, as a scenario (`[[faults]]`) or `intman run --faults FILE`
// describes them (docs/design.md §17): stalls, lags, closures and random
// faults drawn from rates per robot-second. Plain values read and checked on
// their own here (keys, kinds, signs, fractions); what needs the network or
// the stream (a lane, a robot, a position on a lane) is checked when the run is
// prepared (run/fault_injection.hpp: CheckFaults).
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json_fwd.hpp>

namespace intman {

enum class FaultKind { kStall, kLag, kClosure, kRandom };
std::string_view to_string(FaultKind kind);

// Which robot a stall or a lag is of: by id, or the nth robot to reach a
// lane (its RoI entry) or a position on it (at_m, the lane's coordinate);
// a stall also of a lab robot (its id in the lab configuration) wherever it
// is at at_s, on the ring or in the RoI.
struct FaultTarget {
  std::optional<int> robot;      // by id
  std::optional<int> lane;       // the nth robot to reach this lane ...
  int nth = 1;                   // 1: the first
  std::optional<int> lab_robot;  // a stall of this lab robot (`[[robot]] id`)
  bool operator==(const FaultTarget&) const = default;
};

// One [[faults]] table. Stall and lag: target, begin (at_s or at_m, at the
// first step the robot is there at or after it), duration (none: for good),
// fraction (lag). Closure: the region (lanes' conflict zones, or a stretch
// [from_m, to_m] of one lane), [start_s, end_s], announce_s before the start
// (none: found when a robot is in it). Random: rates per robot-second and
// uniform ranges of durations and fractions, within [start_s, end_s).
struct FaultSpec {
  FaultKind kind = FaultKind::kStall;
  FaultTarget target;
  std::optional<double> at_s;        // begins at this time [s]
  std::optional<double> at_m;        // ... or when the robot's front reaches x = at_m [m]
  std::optional<double> duration_s;  // none: for good
  double fraction = 1.0;             // lag: of the commanded acceleration and speed, (0, 1]
  // Closure.
  std::vector<int> lanes;            // the conflict zones of these lanes, or
  std::optional<int> lane;           // a stretch of this lane
  double from_m = 0.0, to_m = 0.0;   // [from_m, to_m] of `lane` [m]
  double start_s = 0.0;              // closure, random: the interval [s]
  std::optional<double> end_s;       // none: to the end of the run
  std::optional<double> announce_s;  // closure: known this long before start_s; none: unannounced
  // Random.
  double stall_rate = 0.0;                         // stalls per robot-second in the world
  std::vector<double> stall_duration_s = {5, 20};  // uniform [lo, hi] [s]
  double lag_rate = 0.0;                           // lags per robot-second
  std::vector<double> lag_duration_s = {10, 60};   // uniform [lo, hi] [s]
  std::vector<double> lag_fraction = {0.3, 0.8};   // uniform [lo, hi]
  // Where it was written, for messages: "FILE" and its index there.
  std::string source;
  int index = 0;

  // "FILE: faults[INDEX].KEY" (the field of an error message).
  std::string Field(std::string_view key) const;
  // Equal as faults (where it was written excepted).
  bool SameFault(const FaultSpec& other) const;
};

// The faults of a scenario or file and the seed of their random draws.
struct FaultList {
  std::vector<FaultSpec> faults;
  std::optional<uint64_t> seed;  // fault_seed; none: derived from the run's seed
  bool operator==(const FaultList& o) const;
};

// (A document's `faults` and `fault_seed` are read by ReadFaultList of
// scenario/fault_toml.hpp.)
// A faults file: [[faults]] tables and an optional fault_seed, nothing else.
FaultList LoadFaultFile(const std::string& path);
// `extra` after `base` (a --faults file after the scenario's); its seed wins.
FaultList MergeFaults(FaultList base, const FaultList& extra);

// The seed of the random faults: the list's own, or derived from the run's.
uint64_t FaultSeed(const FaultList& list, uint64_t run_seed);

nlohmann::json FaultsToJson(const FaultList& list);
// The [[faults]] tables as TOML (empty when there are none); the writer of
// the document writes fault_seed among its top-level keys.
std::string FaultsToToml(const FaultList& list);

}  // namespace intman
