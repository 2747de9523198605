#include "compare/optgap.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iostream>
#include <map>
#include <stdexcept>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "compare/compare_plots.hpp"
#include "intman/certified_bound.hpp"
#include "intman/policy_registry.hpp"
#include "run/prepared_run.hpp"
#include "scenario/scenario.hpp"
#include "util/data_paths.hpp"
#include "util/input_error.hpp"
#include "util/output_directory.hpp"

namespace intman {
namespace {

namespace fs = std::filesystem;

double SecondsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// The paper's Table 2, by |V_p| = 1 ... 6: instances, mean and 90th
// percentile of opt_gap [%].
struct PaperRow {
  int count;
  double mean, p90;
};
constexpr PaperRow kPaperTable2[] = {{21, 0.0, 0.0},   {42, 0.74, 2.07}, {34, 1.19, 2.86},
                                     {49, 1.44, 2.90}, {55, 2.04, 3.69}, {16, 2.05, 3.29}};

// Decides every phase as bestseq, and on each one with |V_p| <= max_vp also
// as combined and as ttr, recording the three outcomes.
class OptGapProbe final : public CoordinationStrategy {
 public:
  OptGapProbe(const OptGapSettings& settings, int stream, uint64_t seed,
              std::vector<OptGapInstance>& out)
      : settings_(settings), stream_(stream), seed_(seed), out_(out) {}
  std::string name() const override { return "bestseq"; }

  CoordinationDecision Decide(const CoordinationSnapshot& s, const SequentialOptimizer& optimizer,
                              const PlanningWorld& world) override {
    const auto t_bs = std::chrono::steady_clock::now();
    CoordinationDecision bs = bestseq_->Decide(s, optimizer, world);
    const SequenceOutcome bs_out =
        optimizer.Evaluate(world, s.t, OrderEntries(s.pending, bs.order));
    const double time_bs = SecondsSince(t_bs);
    if (static_cast<int>(s.pending.size()) > settings_.max_vp) return bs;

    OptGapInstance in;
    in.stream = stream_;
    in.seed = seed_;
    in.k = s.k;
    in.t = s.t;
    in.n_vp = static_cast<int>(s.pending.size());
    in.c_bs = bs_out.objective;
    in.scheduled_bs = static_cast<int>(bs_out.scheduled.size());
    in.time_bs_s = time_bs;
    in.bs_capped = bs.search_capped;

    const auto t_ttr = std::chrono::steady_clock::now();
    const CoordinationDecision ttr = ttr_->Decide(s, optimizer, world);
    const SequenceOutcome ttr_out =
        optimizer.Evaluate(world, s.t, OrderEntries(s.pending, ttr.order));
    in.time_ttr_s = SecondsSince(t_ttr);
    in.c_ttr = ttr_out.objective;
    in.scheduled_ttr = static_cast<int>(ttr_out.scheduled.size());

    const auto t_co = std::chrono::steady_clock::now();
    const CoordinationDecision co = combined_->Decide(s, optimizer, world);
    SequenceOutcome co_out;
    if (co.joint_plans) {
      std::vector<OrderEntry> all;
      for (const PendingRobot& p : s.pending) all.push_back({p.params.id, p.state});
      co_out = optimizer.VerifyJointPlans(world, s.t, all, *co.joint_plans);
    } else {
      co_out = optimizer.Evaluate(world, s.t, OrderEntries(s.pending, co.order));
    }
    in.time_co_s = SecondsSince(t_co);
    in.c_co = co_out.objective;
    in.scheduled_co = static_cast<int>(co_out.scheduled.size());
    in.co_joint = co.joint_plans.has_value();
    in.co_capped = co.search_capped;
    if (settings_.bound) {
      BoundSettings bound;
      bound.time_limit_s = settings_.bound_time_limit_s;
      const CertifiedBound ub =
          CertifiedUpperBound(optimizer, world, s.t, s.horizon_s, s.pending, bound);
      if (!ub.solved) throw std::runtime_error("optgap: the certified bound failed: " + ub.message);
      in.has_ub = true;
      in.ub_proven = ub.proven_optimal;
      in.c_ub = ub.upper_bound;
      in.time_ub_s = ub.solve_time_s;
      in.ub_nodes = ub.nodes;
    }
    out_.push_back(in);
    if (settings_.show_progress)
      std::cerr << fmt::format(
          "optgap: stream {} t = {:>5.0f} s |V_p| = {}: ttr {:.4f}, bestseq {:.4f}, combined "
          "{:.4f} m ({:.2f} s), bound {} ({:.2f} s)\n",
          stream_ + 1, s.t, in.n_vp, in.c_ttr, in.c_bs, in.c_co, in.time_co_s,
          in.has_ub ? fmt::format("{:.4f} m{}", in.c_ub, in.ub_proven ? "" : " (time limit)")
                    : std::string("-"),
          in.time_ub_s);
    return bs;
  }

 private:
  const OptGapSettings& settings_;
  int stream_;
  uint64_t seed_;
  std::vector<OptGapInstance>& out_;
  std::unique_ptr<CoordinationStrategy> bestseq_ = MakeStrategy("bestseq");
  std::unique_ptr<CoordinationStrategy> combined_ = MakeStrategy("combined");
  std::unique_ptr<CoordinationStrategy> ttr_ = MakeStrategy("ttr");
};

double Percentile90(std::vector<double> v) {
  // Linear interpolation between order statistics (numpy's default).
  std::sort(v.begin(), v.end());
  if (v.empty()) return 0.0;
  const double pos = 0.9 * static_cast<double>(v.size() - 1);
  const size_t lo = static_cast<size_t>(std::floor(pos));
  const size_t hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (pos - static_cast<double>(lo)) * (v[hi] - v[lo]);
}

}  // namespace

void OptGapSettings::Validate() const {
  if (!(rate > 0)) throw InputError(fmt::format("--rate {}: must be > 0", rate));
  if (streams < 1) throw InputError(fmt::format("--streams {}: at least 1", streams));
  if (!(duration_s > 0)) throw InputError(fmt::format("--duration {}: must be > 0", duration_s));
  if (!(horizon_s > 0)) throw InputError(fmt::format("--horizon {}: must be > 0", horizon_s));
  if (max_vp < 1) throw InputError(fmt::format("--max-vp {}: at least 1", max_vp));
  if (!(bound_time_limit_s > 0))
    throw InputError(fmt::format("--bound-time-limit {}: must be > 0", bound_time_limit_s));
  if (backend != "sumo" && backend != "kinematic")
    throw InputError(fmt::format("--backend {}: sumo or kinematic", backend));
}

std::vector<OptGapInstance> RunOptGap(const OptGapSettings& settings) {
  settings.Validate();
  std::vector<OptGapInstance> instances;
  NetworkCache networks;
  for (int i = 0; i < settings.streams; ++i) {
    ScenarioConfig sc = LoadScenario(ResolveScenarioPath(settings.scenario));
    sc.policy = "bestseq";
    sc.traffic.mode = TrafficMode::kHomogeneous;
    sc.traffic.rate_per_lane = settings.rate;
    sc.seed = settings.first_seed + static_cast<uint64_t>(i);
    sc.timing.duration_s = settings.duration_s;
    sc.timing.warmup_s = std::min(sc.timing.warmup_s, settings.duration_s / 2);
    sc.timing.horizon_s = settings.horizon_s;
    sc.source_path += " (with intman optgap's settings)";
    sc.Validate();
    RunChoices choices;
    choices.backend = settings.backend;
    choices.rates_option = "--rate";
    PreparedRun run = PrepareRun(sc, choices, networks);
    run.strategy = std::make_unique<OptGapProbe>(settings, i, sc.seed, instances);
    Execute(run, {});
  }
  return instances;
}

std::vector<OptGapRow> TabulateOptGap(const std::vector<OptGapInstance>& instances, int max_vp) {
  std::vector<OptGapRow> rows;
  for (int n = 1; n <= max_vp; ++n) {
    std::vector<double> gaps;
    for (const OptGapInstance& in : instances)
      if (in.n_vp == n) gaps.push_back(100.0 * in.gap());
    OptGapRow row;
    row.n_vp = n;
    row.count = static_cast<int>(gaps.size());
    for (double g : gaps) row.gap_mean_percent += g / static_cast<double>(gaps.size());
    row.gap_p90_percent = Percentile90(gaps);
    std::vector<double> bound_gaps;
    for (const OptGapInstance& in : instances)
      if (in.n_vp == n && in.has_ub) bound_gaps.push_back(100.0 * in.bound_gap());
    row.bound_count = static_cast<int>(bound_gaps.size());
    for (double g : bound_gaps)
      row.bound_gap_mean_percent += g / static_cast<double>(bound_gaps.size());
    row.bound_gap_p90_percent = Percentile90(bound_gaps);
    if (n <= 6) {
      const PaperRow& p = kPaperTable2[n - 1];
      row.paper_count = p.count;
      row.paper_mean_percent = p.mean;
      row.paper_p90_percent = p.p90;
    }
    rows.push_back(row);
  }
  return rows;
}

std::optional<std::string> WriteOptGap(const OutputDirectory& out, const OptGapSettings& settings,
                                       const std::vector<OptGapInstance>& instances) {
  std::string csv =
      "stream,seed,k,t,n_vp,c_ttr,c_bestseq,c_combined,opt_gap,scheduled_ttr,scheduled_bestseq,"
      "scheduled_combined,combined_joint,time_ttr_s,time_bestseq_s,time_combined_s,"
      "bestseq_capped,combined_capped,c_bound,bound_gap,bound_proven,time_bound_s,bound_nodes\n";
  for (const OptGapInstance& in : instances)
    csv += fmt::format(
        "{},{},{},{},{},{:.12g},{:.12g},{:.12g},{:.9g},{},{},{},{},{:.6g},{:.6g},"
        "{:.6g},{},{},{},{},{},{},{}\n",
        in.stream + 1, in.seed, in.k, in.t, in.n_vp, in.c_ttr, in.c_bs, in.c_co, in.gap(),
        in.scheduled_ttr, in.scheduled_bs, in.scheduled_co, in.co_joint ? 1 : 0, in.time_ttr_s,
        in.time_bs_s, in.time_co_s, in.bs_capped ? 1 : 0, in.co_capped ? 1 : 0,
        in.has_ub ? fmt::format("{:.12g}", in.c_ub) : "",
        in.has_ub ? fmt::format("{:.9g}", in.bound_gap()) : "",
        in.has_ub ? (in.ub_proven ? "1" : "0") : "",
        in.has_ub ? fmt::format("{:.6g}", in.time_ub_s) : "",
        in.has_ub ? fmt::format("{}", in.ub_nodes) : "");
  WriteTextFile(out.File("instances.csv"), csv);

  std::string table =
      "n_vp,instances,gap_mean_percent,gap_p90_percent,paper_instances,paper_gap_mean_percent,"
      "paper_gap_p90_percent,bound_instances,bound_gap_mean_percent,bound_gap_p90_percent\n";
  auto opt = [](const auto& v) { return v ? fmt::format("{}", *v) : std::string(); };
  for (const OptGapRow& r : TabulateOptGap(instances, settings.max_vp))
    table += fmt::format("{},{},{:.6g},{:.6g},{},{},{},{},{},{}\n", r.n_vp, r.count,
                         r.gap_mean_percent, r.gap_p90_percent, opt(r.paper_count),
                         opt(r.paper_mean_percent), opt(r.paper_p90_percent), r.bound_count,
                         r.bound_count ? fmt::format("{:.6g}", r.bound_gap_mean_percent) : "",
                         r.bound_count ? fmt::format("{:.6g}", r.bound_gap_p90_percent) : "");
  WriteTextFile(out.File("table.csv"), table);

  std::vector<uint64_t> seeds;
  for (int i = 0; i < settings.streams; ++i)
    seeds.push_back(settings.first_seed + static_cast<uint64_t>(i));
  const nlohmann::json meta = {{"program", "intman optgap"},
                               {"scenario", settings.scenario},
                               {"rate", settings.rate},
                               {"streams", settings.streams},
                               {"seeds", seeds},
                               {"duration_s", settings.duration_s},
                               {"horizon_s", settings.horizon_s},
                               {"max_vp", settings.max_vp},
                               {"backend", settings.backend},
                               {"bound", settings.bound},
                               {"bound_time_limit_s", settings.bound_time_limit_s},
                               {"instances", instances.size()}};
  WriteTextFile(out.File("optgap.json"), meta.dump(2) + "\n");

  // Fig. 5: per-robot computation time per |V_p|, three boxes a group.
  std::string data;
  struct Series {
    const char* name;
    double OptGapInstance::*time;
    double offset;
    int colour;
  };
  const Series series[] = {{"combined", &OptGapInstance::time_co_s, -0.25, 1},
                           {"bestseq", &OptGapInstance::time_bs_s, 0.0, 2},
                           {"ttr", &OptGapInstance::time_ttr_s, 0.25, 3}};
  std::string plot;
  for (const Series& ser : series) {
    bool titled = false;
    for (int n = 1; n <= settings.max_vp; ++n) {
      std::string block;
      for (const OptGapInstance& in : instances) {
        const double per_robot = in.*ser.time / in.n_vp;
        if (in.n_vp == n && per_robot > 0) block += fmt::format("{}\n", per_robot);
      }
      if (block.empty()) continue;
      data += fmt::format("${}{} << EOD\n{}EOD\n", ser.name, n, block);
      plot += fmt::format("{}${}{} using ({}):1 with boxplot lt {} {}",
                          plot.empty() ? "plot " : ", \\\n     ", ser.name, n, n + ser.offset,
                          ser.colour,
                          titled ? std::string("notitle") : fmt::format("title '{}'", ser.name));
      titled = true;
    }
  }
  std::optional<std::string> problem;
  if (!plot.empty()) {
    std::string script = data + kGnuplotTerminal;
    script +=
        fmt::format("set output {}\n", GnuplotQuoted(out.File("computation_time.png").string()));
    script += fmt::format(
        "set title {} noenhanced\n",
        GnuplotQuoted(fmt::format("computation time per robot, {} at {} robots/lane/s, {} "
                                  "streams of {} s, {} instances",
                                  settings.scenario, settings.rate, settings.streams,
                                  settings.duration_s, instances.size())));
    script += "set xlabel '|V_p| (robots in the coordinated phase)'\n";
    script += "set ylabel 'time per robot'\nset logscale y\nset format y '%.0s %cs'\n";
    script += fmt::format("set xrange [0.4:{}.6]\nset xtics 1\n", settings.max_vp);
    script +=
        "set style boxplot outliers pointtype 7\nset pointsize 0.5\nset style fill solid 0.3\n";
    script += "set boxwidth 0.22\n";
    script += plot + "\n";
    fs::path work = out.File("work");
    fs::create_directories(work);
    problem = RunGnuplot(script, work);
    fs::remove_all(work);
  }
  return problem;
}

}  // namespace intman
