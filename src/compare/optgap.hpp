#pragma once
// `intman optgap`: the paper's Table 2 and Fig. 5. Coordinated-phase
// instances are collected from streams run with bestseq (as the paper does:
// 3 streams of 500 s at 0.08 robots/lane/s, heterogeneous parameters,
// T_h = 30 s); on every instance with |V_p| <= max_vp, the same instance is
// also decided by combined optimization and by ttr's order, and their
// objectives (Σ J of the robots each schedules) and computation times are
// recorded, with the certified upper bound on (11) (certified_bound.hpp).
// The streams go on as bestseq runs.
//
// Outputs in DIR: instances.csv (one row per instance), table.csv (per
// |V_p|: count, mean and 90th percentile of opt_gap = (C_CO - C_BS) / C_CO,
// beside the paper's, and of bestseq's gap to the bound (UB - C_BS) / UB), computation_time.png
// (per-robot CPU time of combined, bestseq and ttr per |V_p|, Fig. 5), optgap.json (the
// settings and the seeds).
#include <csignal>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "util/output_directory.hpp"

namespace intman {

class WorldRegistry;

struct OptGapSettings {
  std::string scenario = "sim-1";  // heterogeneous parameters, homogeneous traffic
  double rate = 0.08;              // robots/lane/s
  int streams = 3;
  uint64_t first_seed = 1;  // stream i has seed first_seed + i
  double duration_s = 500.0;
  double horizon_s = 30.0;            // T_h
  int max_vp = 6;                     // instances with |V_p| up to this are compared
  std::string backend = "kinematic";  // a world that runs unattended (WorldEntry::batch)
  // The worlds the streams run in (the composition root's: app/builtin_worlds.hpp).
  const WorldRegistry* worlds = nullptr;
  bool bound = true;                  // compute the certified upper bound
  double bound_time_limit_s = 120.0;  // CBC's limit per instance [s]
  int jobs = 1;                       // worker processes, one stream each at a time
  bool show_progress = false;
  // Set (to the signal's number) by a signal handler: RunOptGap then ends its
  // workers and throws Interrupted within a second. When given, every stream
  // runs in a worker process (even with jobs = 1), so that a search or a
  // bound that looks at no flag (CBC installs its own SIGINT handler) is
  // ended with its process.
  const volatile std::sig_atomic_t* interrupted = nullptr;
  // Throws InputError naming the option: values out of their range (the
  // bounds below; the scenario's own, ScenarioConfig::Validate, are checked
  // by RunOptGap on the scenario these settings make).
  void Validate() const;
};

// The largest |V_p| compared (--max-vp), and CBC's longest time limit [s].
inline constexpr int kMaxComparedVp = 100;
inline constexpr double kMaxBoundTimeLimitS = 86400.0;

struct OptGapInstance {
  int stream = 0;
  uint64_t seed = 0;
  int k = 0;
  double t = 0.0;  // kT_c [s]
  int n_vp = 0;    // |V_p|
  // Σ J of the robots each schedules [m], and how many it schedules.
  double c_ttr = 0.0, c_bs = 0.0, c_co = 0.0;
  int scheduled_ttr = 0, scheduled_bs = 0, scheduled_co = 0;
  bool co_joint = false;  // combined's best came from a joint NLP, not a sequential order
  // CPU time of each decision, the plans included [s].
  double time_ttr_s = 0.0, time_bs_s = 0.0, time_co_s = 0.0;
  bool bs_capped = false, co_capped = false;
  // The certified upper bound on Σ J over V_p [m]: whether it was computed,
  // whether CBC closed its search (else UB is its proven bound at the time
  // limit), its time and branch-and-bound nodes.
  bool has_ub = false, ub_proven = false;
  double c_ub = 0.0, time_ub_s = 0.0;
  int ub_nodes = 0;
  double gap() const { return c_co > 0 ? (c_co - c_bs) / c_co : 0.0; }
  double bound_gap() const { return c_ub > 0 ? (c_ub - c_bs) / c_ub : 0.0; }  // bestseq's
};

struct OptGapRow {  // table.csv
  int n_vp = 0;
  int count = 0;
  double gap_mean_percent = 0.0, gap_p90_percent = 0.0;
  // bestseq's gap to the certified bound, over the instances that have it.
  int bound_count = 0;
  double bound_gap_mean_percent = 0.0, bound_gap_p90_percent = 0.0;
  std::optional<int> paper_count;
  std::optional<double> paper_mean_percent, paper_p90_percent;
};

// Runs the streams and returns every compared instance, in stream order.
// Every stream's scenario is made and checked (Validate, and the first one
// prepared) before any stream starts: bad settings throw InputError then.
// Throws Interrupted when `settings.interrupted` is set during the work.
std::vector<OptGapInstance> RunOptGap(const OptGapSettings& settings);

std::vector<OptGapRow> TabulateOptGap(const std::vector<OptGapInstance>& instances, int max_vp);

// Writes the outputs into `out`'s staging directory (the caller commits it);
// returns why the plot could not be drawn, or nullopt.
std::optional<std::string> WriteOptGap(const OutputDirectory& out, const OptGapSettings& settings,
                                       const std::vector<OptGapInstance>& instances);

}  // namespace intman
