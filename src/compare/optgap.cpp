#include "compare/optgap.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <csignal>
#include <cstring>
#include <ctime>
#include <functional>
#include <iostream>
#include <map>
#include <stdexcept>
#include <type_traits>

#include <fcntl.h>
#include <poll.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "compare/compare_jobs.hpp"
#include "compare/compare_plots.hpp"
#include "compare/worker_pipe.hpp"
#include "intman/certified_bound.hpp"
#include "intman/policy_registry.hpp"
#include "run/prepared_run.hpp"
#include "scenario/scenario.hpp"
#include "util/data_paths.hpp"
#include "util/input_error.hpp"
#include "util/interrupt.hpp"
#include "util/output_directory.hpp"

namespace intman {
namespace {

namespace fs = std::filesystem;

// The CPU time of this process [s]. Decisions are timed in CPU time, so that
// streams run side by side (-j) or beside other work time the same; the
// solvers are single-threaded (reference BLAS, sequential MUMPS, CBC without
// threads), and each stream of a -j run is a process of its own.
double ProcessCpuSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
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
    const double t_bs = ProcessCpuSeconds();
    CoordinationDecision bs = bestseq_->Decide(s, optimizer, world);
    const SequenceOutcome bs_out =
        optimizer.Evaluate(world, s.t, OrderEntries(s.pending, bs.order));
    const double time_bs = ProcessCpuSeconds() - t_bs;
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

    const double t_ttr = ProcessCpuSeconds();
    const CoordinationDecision ttr = ttr_->Decide(s, optimizer, world);
    const SequenceOutcome ttr_out =
        optimizer.Evaluate(world, s.t, OrderEntries(s.pending, ttr.order));
    in.time_ttr_s = ProcessCpuSeconds() - t_ttr;
    in.c_ttr = ttr_out.objective;
    in.scheduled_ttr = static_cast<int>(ttr_out.scheduled.size());

    const double t_co = ProcessCpuSeconds();
    const CoordinationDecision co = combined_->Decide(s, optimizer, world);
    SequenceOutcome co_out;
    if (co.joint_plans) {
      std::vector<OrderEntry> all;
      for (const PendingRobot& p : s.pending) all.push_back({p.params.id, p.state});
      co_out = optimizer.VerifyJointPlans(world, s.t, all, *co.joint_plans);
    } else {
      co_out = optimizer.Evaluate(world, s.t, OrderEntries(s.pending, co.order));
    }
    in.time_co_s = ProcessCpuSeconds() - t_co;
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
  if (!(std::isfinite(rate) && rate > 0))
    throw InputError(fmt::format("--rate {}: must be a finite number > 0", rate));
  if (streams < 1) throw InputError(fmt::format("--streams {}: at least 1", streams));
  if (streams > kMaxStreams)
    throw InputError(fmt::format("--streams {}: at most {}", streams, kMaxStreams));
  if (const std::string why = SeedRangeProblem(first_seed, streams); !why.empty())
    throw InputError(why);
  if (!(std::isfinite(duration_s) && duration_s > 0))
    throw InputError(fmt::format("--duration {}: must be a finite number > 0", duration_s));
  if (!(std::isfinite(horizon_s) && horizon_s > 0))
    throw InputError(fmt::format("--horizon {}: must be a finite number > 0", horizon_s));
  if (max_vp < 1) throw InputError(fmt::format("--max-vp {}: at least 1", max_vp));
  if (max_vp > kMaxComparedVp)
    throw InputError(fmt::format("--max-vp {}: at most {}", max_vp, kMaxComparedVp));
  if (!(std::isfinite(bound_time_limit_s) && bound_time_limit_s > 0))
    throw InputError(
        fmt::format("--bound-time-limit {}: must be a finite number > 0", bound_time_limit_s));
  if (bound_time_limit_s > kMaxBoundTimeLimitS)
    throw InputError(fmt::format("--bound-time-limit {}: at most {} s", bound_time_limit_s,
                                 kMaxBoundTimeLimitS));
  if (jobs < 1) throw InputError(fmt::format("-j {}: at least 1", jobs));
  if (jobs > kMaxWorkerProcesses)
    throw InputError(fmt::format("-j {}: at most {} worker processes", jobs, kMaxWorkerProcesses));
  if (!worlds) throw std::logic_error("OptGapSettings::worlds is not set");
  if (auto why = worlds->BatchProblem(backend)) throw InputError(*why);
}

namespace {

// The scenario of every stream but its seed: the scenario with the options.
ScenarioConfig OptGapScenario(const OptGapSettings& settings) {
  ScenarioConfig base = LoadScenario(ResolveScenarioPath(settings.scenario));
  base.policy = "bestseq";
  base.traffic.mode = TrafficMode::kHomogeneous;
  base.traffic.rate_per_lane = settings.rate;
  base.timing.duration_s = settings.duration_s;
  base.timing.warmup_s = std::min(base.timing.warmup_s, settings.duration_s / 2);
  base.timing.horizon_s = settings.horizon_s;
  base.source_path += " (with intman optgap --rate, --duration and --horizon)";
  return base;
}

ScenarioConfig StreamScenario(const ScenarioConfig& base, const OptGapSettings& settings, int i) {
  ScenarioConfig sc = base;
  sc.seed = settings.first_seed + static_cast<uint64_t>(i);
  return sc;
}

RunConfig OptGapConfig(const OptGapSettings& settings) {
  RunConfig config;
  config.world = settings.backend;
  config.rates_option = "--rate";
  return config;
}

bool IsInterrupted(const OptGapSettings& settings) {
  return settings.interrupted && *settings.interrupted;
}

// One stream of the comparison, run as bestseq with the probe recording its
// instances into `out`.
void RunProbedStream(const ScenarioConfig& base, const OptGapSettings& settings,
                     NetworkCache& networks, int i, std::vector<OptGapInstance>& out) {
  const ScenarioConfig sc = StreamScenario(base, settings, i);
  PreparedRun run = PrepareRun(sc, OptGapConfig(settings), *settings.worlds, networks);
  run.strategy = std::make_unique<OptGapProbe>(settings, i, sc.seed, out);
  Execute(run, {});
}

using StreamFn = std::function<void(int stream, std::vector<OptGapInstance>& out)>;

// A worker's answer to its stream: 'K' and its instances as bytes, 'I' and
// the one line of an input error, or 'E' and a one-line message.
std::string StreamAnswer(const StreamFn& run_stream, int i) {
  static_assert(std::is_trivially_copyable_v<OptGapInstance>);
  std::string answer;
  try {
    std::vector<OptGapInstance> mine;
    run_stream(i, mine);
    answer.push_back('K');  // (not = "K": GCC 12 warns falsely on it)
    answer.append(reinterpret_cast<const char*>(mine.data()), mine.size() * sizeof(OptGapInstance));
  } catch (const InputError& e) {
    answer.clear();
    answer.push_back('I');
    answer += e.what();
  } catch (const std::exception& e) {
    answer.clear();
    answer.push_back('E');
    answer += e.what();
  }
  return answer;
}

// One worker process per stream, `workers` at a time (processes, not
// threads: MUMPS and CBC are not known to be thread-safe), each answering
// with StreamAnswer on its pipe.
class StreamWorkers {
 public:
  StreamWorkers(const OptGapSettings& settings, const StreamFn& run_stream, int workers)
      : settings_(settings),
        run_stream_(run_stream),
        workers_(workers),
        by_stream_(static_cast<size_t>(settings.streams)) {}

  // Every stream's instances, in the streams' order.
  std::vector<OptGapInstance> Run() {
    std::fflush(nullptr);
    while (next_ < settings_.streams && static_cast<int>(running_.size()) < workers_)
      Start(next_++);
    while (!running_.empty()) {
      StopIfInterrupted();
      std::vector<pollfd> fds;
      for (const Worker& w : running_) fds.push_back({w.fd, POLLIN, 0});
      if (::poll(fds.data(), fds.size(), 100) < 0) {  // a tenth of a second: the flag
        if (errno == EINTR) continue;
        StopAll();
        throw std::runtime_error("optgap: poll failed");
      }
      for (size_t k = fds.size(); k-- > 0;)
        if (fds[k].revents & (POLLIN | POLLHUP | POLLERR)) Read(k);
    }
    StopIfInterrupted();
    std::vector<OptGapInstance> instances;
    for (auto& mine : by_stream_) instances.insert(instances.end(), mine.begin(), mine.end());
    return instances;
  }

 private:
  struct Worker {
    int stream = -1;
    pid_t pid = -1;
    int fd = -1;
    std::string bytes;
  };

  void Start(int i) {
    int fds[2];
    if (pipe2(fds, O_CLOEXEC) != 0) throw std::runtime_error("optgap: cannot create a pipe");
    const pid_t pid = fork();
    if (pid < 0) throw std::runtime_error("optgap: cannot start a worker process");
    if (pid == 0) {
      ::close(fds[0]);
      for (const Worker& w : running_) ::close(w.fd);
      std::signal(SIGINT, SIG_IGN);   // the parent decides, and ends us with SIGKILL
      std::signal(SIGTERM, SIG_DFL);  // (not the parent's handler)
      prctl(PR_SET_PDEATHSIG, SIGKILL);
      if (getppid() == 1) _exit(3);
      WriteAllOrExit(fds[1], StreamAnswer(run_stream_, i));
      std::fflush(nullptr);
      _exit(0);
    }
    ::close(fds[1]);
    running_.push_back({i, pid, fds[0], {}});
  }

  // The workers write nothing but their pipe: SIGKILL ends one at once,
  // whatever it is computing and whatever handler its solvers installed.
  void StopAll() {
    for (Worker& w : running_) {
      ::kill(w.pid, SIGKILL);
      ::waitpid(w.pid, nullptr, 0);
      ::close(w.fd);
    }
    running_.clear();
  }

  void StopIfInterrupted() {
    if (!IsInterrupted(settings_)) return;
    StopAll();
    throw Interrupted(static_cast<int>(*settings_.interrupted));
  }

  // What running_[k] has written; at the end of its answer, its stream is
  // done and the next one starts.
  void Read(size_t k) {
    Worker& w = running_[k];
    char chunk[65536];
    const ssize_t n = ::read(w.fd, chunk, sizeof chunk);
    if (n < 0 && errno == EINTR) return;
    if (n > 0) {
      w.bytes.append(chunk, static_cast<size_t>(n));
      return;
    }
    int status = 0;  // end of the answer: the worker is done
    ::waitpid(w.pid, &status, 0);
    ::close(w.fd);
    const Worker done = std::move(w);
    running_.erase(running_.begin() + static_cast<long>(k));
    Take(done, status);
    if (next_ < settings_.streams) Start(next_++);
  }

  // The instances of a finished worker's stream; its error, rethrown here.
  void Take(const Worker& done, int status) {
    const bool exited = WIFEXITED(status) && WEXITSTATUS(status) == 0;
    if (exited && !done.bytes.empty() && done.bytes[0] == 'I') {
      StopAll();
      throw InputError(done.bytes.substr(1));
    }
    if (!exited || done.bytes.empty() || done.bytes[0] == 'E' ||
        (done.bytes.size() - 1) % sizeof(OptGapInstance) != 0) {
      StopAll();
      throw std::runtime_error(
          fmt::format("optgap: stream {} (seed {}): {}", done.stream + 1,
                      settings_.first_seed + static_cast<uint64_t>(done.stream),
                      !done.bytes.empty() && done.bytes[0] == 'E'
                          ? done.bytes.substr(1)
                          : fmt::format("its worker process ended early (status {})", status)));
    }
    std::vector<OptGapInstance>& mine = by_stream_[static_cast<size_t>(done.stream)];
    mine.resize((done.bytes.size() - 1) / sizeof(OptGapInstance));
    if (!mine.empty()) std::memcpy(mine.data(), done.bytes.data() + 1, done.bytes.size() - 1);
  }

  const OptGapSettings& settings_;
  const StreamFn& run_stream_;
  int workers_;
  std::vector<Worker> running_;
  std::vector<std::vector<OptGapInstance>> by_stream_;
  int next_ = 0;  // the next stream to start
};

}  // namespace

std::vector<OptGapInstance> RunOptGap(const OptGapSettings& settings) {
  settings.Validate();
  // Every stream's scenario checked, and the first one prepared (its network,
  // its robots), here before any worker starts: bad settings are refused up
  // front in one line. The workers inherit the prepared networks.
  const ScenarioConfig base = OptGapScenario(settings);
  for (int i = 0; i < settings.streams; ++i) StreamScenario(base, settings, i).Validate();
  NetworkCache networks(settings.interrupted);
  PrepareRun(StreamScenario(base, settings, 0), OptGapConfig(settings), *settings.worlds, networks);
  const StreamFn run_stream = [&](int i, std::vector<OptGapInstance>& out) {
    RunProbedStream(base, settings, networks, i, out);
  };
  const int workers = std::min(settings.jobs, settings.streams);
  if (workers <= 1 && !settings.interrupted) {
    std::vector<OptGapInstance> instances;
    for (int i = 0; i < settings.streams; ++i) run_stream(i, instances);
    return instances;
  }
  return StreamWorkers(settings, run_stream, workers).Run();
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

namespace {

// instances.csv: one row per compared instance.
std::string InstancesCsv(const std::vector<OptGapInstance>& instances) {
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
  return csv;
}

// table.csv: Table 2 by |V_p|, beside the paper's.
std::string TableCsv(const std::vector<OptGapInstance>& instances, int max_vp) {
  std::string table =
      "n_vp,instances,gap_mean_percent,gap_p90_percent,paper_instances,paper_gap_mean_percent,"
      "paper_gap_p90_percent,bound_instances,bound_gap_mean_percent,bound_gap_p90_percent\n";
  auto opt = [](const auto& v) { return v ? fmt::format("{}", *v) : std::string(); };
  for (const OptGapRow& r : TabulateOptGap(instances, max_vp))
    table += fmt::format("{},{},{:.6g},{:.6g},{},{},{},{},{},{}\n", r.n_vp, r.count,
                         r.gap_mean_percent, r.gap_p90_percent, opt(r.paper_count),
                         opt(r.paper_mean_percent), opt(r.paper_p90_percent), r.bound_count,
                         r.bound_count ? fmt::format("{:.6g}", r.bound_gap_mean_percent) : "",
                         r.bound_count ? fmt::format("{:.6g}", r.bound_gap_p90_percent) : "");
  return table;
}

// optgap.json: the settings, every seed, and the number of instances.
nlohmann::json OptGapJson(const OptGapSettings& settings, size_t n_instances) {
  std::vector<uint64_t> seeds;
  for (int i = 0; i < settings.streams; ++i)
    seeds.push_back(settings.first_seed + static_cast<uint64_t>(i));
  return {{"program", "intman optgap"},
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
          {"instances", n_instances}};
}

// Fig. 5's boxes: the inline data blocks and the plot command, per-robot
// computation time per |V_p|, three boxes a group (empty plot: no times).
struct TimeBoxes {
  std::string data, plot;
};
TimeBoxes ComputationTimeBoxes(const std::vector<OptGapInstance>& instances, int max_vp) {
  struct Series {
    const char* name;
    double OptGapInstance::*time;
    double offset;
    int colour;
  };
  const Series series[] = {{"combined", &OptGapInstance::time_co_s, -0.25, 1},
                           {"bestseq", &OptGapInstance::time_bs_s, 0.0, 2},
                           {"ttr", &OptGapInstance::time_ttr_s, 0.25, 3}};
  TimeBoxes b;
  for (const Series& ser : series) {
    bool titled = false;
    for (int n = 1; n <= max_vp; ++n) {
      std::string block;
      for (const OptGapInstance& in : instances) {
        const double per_robot = in.*ser.time / in.n_vp;
        if (in.n_vp == n && per_robot > 0) block += fmt::format("{}\n", per_robot);
      }
      if (block.empty()) continue;
      b.data += fmt::format("${}{} << EOD\n{}EOD\n", ser.name, n, block);
      b.plot += fmt::format("{}${}{} using ({}):1 with boxplot lt {} {}",
                            b.plot.empty() ? "plot " : ", \\\n     ", ser.name, n, n + ser.offset,
                            ser.colour,
                            titled ? std::string("notitle") : fmt::format("title '{}'", ser.name));
      titled = true;
    }
  }
  return b;
}

// computation_time.png (Fig. 5), when there are times to plot.
std::optional<std::string> PlotComputationTime(const OutputDirectory& out,
                                               const OptGapSettings& settings,
                                               const std::vector<OptGapInstance>& instances) {
  const TimeBoxes boxes = ComputationTimeBoxes(instances, settings.max_vp);
  if (boxes.plot.empty()) return std::nullopt;
  std::string script = boxes.data + kGnuplotTerminal;
  script +=
      fmt::format("set output {}\n", GnuplotQuoted(out.File("computation_time.png").string()));
  script +=
      fmt::format("set title {} noenhanced\n",
                  GnuplotQuoted(fmt::format("CPU time per robot, {} at {} robots/lane/s, {} "
                                            "streams of {} s, {} instances",
                                            settings.scenario, settings.rate, settings.streams,
                                            settings.duration_s, instances.size())));
  script += "set xlabel '|V_p| (robots in the coordinated phase)'\n";
  script += "set ylabel 'CPU time per robot'\nset logscale y\nset format y '%.0s %cs'\n";
  script += fmt::format("set xrange [0.4:{}.6]\nset xtics 1\n", settings.max_vp);
  script += "set style boxplot outliers pointtype 7\nset pointsize 0.5\nset style fill solid 0.3\n";
  script += "set boxwidth 0.22\n";
  script += boxes.plot + "\n";
  fs::path work = out.File("work");
  fs::create_directories(work);
  std::optional<std::string> problem = RunGnuplot(script, work);
  fs::remove_all(work);
  return problem;
}

}  // namespace

std::optional<std::string> WriteOptGap(const OutputDirectory& out, const OptGapSettings& settings,
                                       const std::vector<OptGapInstance>& instances) {
  WriteTextFile(out.File("instances.csv"), InstancesCsv(instances));
  WriteTextFile(out.File("table.csv"), TableCsv(instances, settings.max_vp));
  WriteTextFile(out.File("optgap.json"), OptGapJson(settings, instances.size()).dump(2) + "\n");
  return PlotComputationTime(out, settings, instances);
}

}  // namespace intman
