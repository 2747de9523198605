#include "compare/compare_runner.hpp"

#include <fcntl.h>
#include <malloc.h>
#include <poll.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iostream>
#include <map>
#include <optional>
#include <set>
#include <sstream>
#include <thread>

#include <fmt/format.h>

#include "compare/compare_inputs.hpp"
#include "compare/compare_plots.hpp"
#include "compare/compare_tables.hpp"
#include "compare/stream_check.hpp"
#include "compare/work_dirs.hpp"
#include "compare/worker_pipe.hpp"
#include "intman/policy_registry.hpp"
#include "intman_check/checker.hpp"
#include "run/prepared_run.hpp"
#include "run/run_loop.hpp"
#include "run/run_outputs.hpp"
#include "run/scenario_capacity.hpp"
#include "run/world_registry.hpp"
#include "scenario/policy_context.hpp"
#include "scenario/scenario.hpp"
#include "util/data_paths.hpp"
#include "util/input_error.hpp"
#include "util/interrupt.hpp"
#include "util/output_directory.hpp"
#include "util/output_file.hpp"

namespace intman {
namespace {

namespace fs = std::filesystem;

// The files of a comparison directory (compare_runner.hpp), each a regular
// file when it is there.
constexpr const char* kComparisonFiles[] = {
    "compare.json", "streams.csv",          "timings.csv",        "failures.csv",
    "tables.csv",   "junction_streams.csv", "junction_tables.csv"};

// The scenario of one job, as `intman run` gets it from Command(): the
// comparison's policy, rate and seed over the scenario's own values.
ScenarioConfig JobScenario(ScenarioConfig sc, const CompareJob& job) {
  sc.policy = RegistrySpecText(job.policy);
  if (job.rate >= 0) {
    sc.traffic.mode = TrafficMode::kHomogeneous;
    sc.traffic.rate_per_lane = job.rate;
  }
  sc.seed = job.seed;
  sc.source_path += job.rate >= 0 ? fmt::format(" (with intman compare --rates {})", job.rate)
                                  : std::string(" (with intman compare's settings)");
  return sc;
}

// Precedence and solve times of each coordinated phase.
class PhaseTimes final : public RunObserver {
 public:
  void OnCoordination(double, const CoordinationStats& s) override {
    if (s.n_provisional == 0) return;
    ++phases;
    precedence_sum += s.precedence_s;
    precedence_max = std::max(precedence_max, s.precedence_s);
    solve_sum += s.solve_s;
  }
  int phases = 0;
  double precedence_sum = 0, precedence_max = 0, solve_sum = 0;
};

// One stream, in the worker's process: the run as `intman run` makes it, its
// directory checked by intman-check (its rows from memory), then removed.
// On a network of several junctions, `junction_rows` gets each junction's figures.
StreamRow RunJob(const CompareJob& job, const CompareSettings& settings, NetworkCache& networks,
                 const fs::path& work_dir, StreamTimings& timings,
                 std::vector<JunctionStreamRow>& junction_rows) {
  const auto start = std::chrono::steady_clock::now();
  const ScenarioConfig sc = JobScenario(LoadScenario(ResolveScenarioPath(job.scenario)), job);
  sc.Validate();
  RunConfig config;
  config.world = settings.backend;
  if (job.rate >= 0) config.rates_option = "--rates";
  PreparedRun run = PrepareRun(sc, config, settings.Worlds(), networks);
  OutputDirectory out((work_dir / fmt::format("stream{}", job.index)).string(), OutputKind::kRun);
  std::unique_ptr<Backend> backend = StartBackend(run);
  ScopedShutdown shutdown(*backend);
  // trajectories.csv is checked from memory (stream_check.hpp), not written.
  const auto outputs = RunFileOutputs(out, run.spec, {.trajectories_csv = false});
  PhaseTimes phase_times;
  TrajectoryRowsObserver trajectory_rows;
  std::vector<RunObserver*> observers{&phase_times, &trajectory_rows};
  for (const auto& o : outputs) observers.push_back(o.get());
  const RunResult r = RunPrepared(run, *backend, observers);
  shutdown.Now();
  out.Commit();
  const intman_check::CheckReport check =
      intman_check::CheckRunDirectory(out.target(), trajectory_rows.rows());
  std::error_code ignored;
  fs::remove_all(out.target(), ignored);  // a run directory it has just written

  StreamRow row = StreamRow::Of(job);
  row.objective = r.metrics.objective;
  row.ttc_weighted = r.metrics.ttc_weighted;
  row.throughput = r.metrics.throughput;
  row.counted_robots = r.metrics.counted_robots;
  row.counted_exited = r.metrics.counted_exited;
  row.robots_admitted = r.robots_admitted;
  row.completed = r.completed;
  row.monitor_violations = r.safety_violations;
  row.check_violations = static_cast<long>(check.total_violations());
  row.world_collisions = r.world_collisions;
  row.solver_failures = r.solver.failures;
  if (r.junctions.size() > 1)
    for (const JunctionResult& j : r.junctions) {
      JunctionStreamRow& jr = junction_rows.emplace_back();
      jr.index = job.index;
      jr.scenario = job.scenario;
      jr.policy = job.policy;
      jr.rate = job.rate;
      jr.stream = job.stream;
      jr.seed = job.seed;
      jr.junction = j.junction;
      jr.objective = j.metrics.objective;
      jr.ttc_weighted = j.metrics.ttc_weighted;
      jr.throughput = j.metrics.throughput;
      jr.counted_robots = j.metrics.counted_robots;
      jr.counted_exited = j.metrics.counted_exited;
    }
  timings.index = job.index;
  timings.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  timings.phases = phase_times.phases;
  timings.precedence_mean_s =
      phase_times.phases > 0 ? phase_times.precedence_sum / phase_times.phases : 0.0;
  timings.precedence_max_s = phase_times.precedence_max;
  timings.solve_s = phase_times.solve_sum;
  return row;
}

std::string OneLine(std::string text) {
  std::replace(text.begin(), text.end(), '\n', ' ');
  std::replace(text.begin(), text.end(), '\t', ' ');
  return text;
}

// Reads job indices, one per line, until the parent closes `jobs_fd`, and
// answers each with
//   [J <junction row>\n ...] R <row>\n T <timings>\n [F <message>\n] D\n
// then closes both pipes.
void ServeJobs(int jobs_fd, int results_fd, const std::vector<CompareJob>& jobs,
               const CompareSettings& settings, const fs::path& work_dir) {
  NetworkCache networks;  // each network prepared once per worker
  FILE* in = fdopen(jobs_fd, "r");
  char* line = nullptr;
  size_t capacity = 0;
  while (getline(&line, &capacity, in) > 0) {
    const long index = std::strtol(line, nullptr, 10);
    const CompareJob& job = jobs.at(static_cast<size_t>(index));
    StreamTimings timings;
    std::string message;
    StreamRow row;
    std::vector<JunctionStreamRow> junction_rows;
    try {
      row = RunJob(job, settings, networks, work_dir, timings, junction_rows);
    } catch (const Interrupted&) {  // an in-process stream's Python policy: no row, it runs again
      break;
    } catch (const std::exception& e) {
      message = OneLine(e.what());
      row = StreamRow::Of(job);
      row.status = "failed";
      timings.index = job.index;
      junction_rows.clear();
    }
    std::string answer;
    for (const JunctionStreamRow& j : junction_rows) answer += "J " + j.ToCsv() + "\n";
    answer += "R " + row.ToCsv() + "\nT " + timings.ToCsv() + "\n";
    if (!message.empty()) answer += "F " + message + "\n";
    WriteAllOrExit(results_fd, answer + "D\n");
  }
  std::free(line);
  std::fclose(in);
  ::close(results_fd);
}

// A worker process.
[[noreturn]] void Worker(int jobs_fd, int results_fd, const std::vector<CompareJob>& jobs,
                         const CompareSettings& settings, const fs::path& work_dir) {
  std::signal(SIGINT, SIG_IGN);   // the parent decides; it ends us with SIGTERM,
  std::signal(SIGTERM, SIG_DFL);  // whatever handler it had when it forked us
  prctl(PR_SET_PDEATHSIG, SIGTERM);
  if (getppid() == 1) _exit(3);  // the parent died before prctl
  // A stream allocates and frees tens of megabytes (its rows, twice): keep
  // them in the heap for the next stream instead of returning them to the
  // kernel and faulting them in again (about 15 MB of page faults a stream).
  mallopt(M_MMAP_THRESHOLD, 512 << 20);
  mallopt(M_TRIM_THRESHOLD, 1024 << 20);
  ServeJobs(jobs_fd, results_fd, jobs, settings, work_dir);
  std::fflush(nullptr);
  _exit(0);
}

// The text of one of the comparison's files without a last line cut short
// (the program was killed while writing it), which is dropped from the file.
std::string WithoutCutLine(const fs::path& file, bool drop_cut_line = true) {
  std::error_code ec;
  const fs::file_status st = fs::status(file, ec);
  if (!fs::exists(st)) return {};
  if (!fs::is_regular_file(st))
    throw InputError(
        fmt::format("{}: not a file (a comparison keeps its rows there)", file.string()));
  std::ifstream in(file, std::ios::binary);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const size_t complete = text.rfind('\n') == std::string::npos ? 0 : text.rfind('\n') + 1;
  if (complete < text.size()) {
    if (drop_cut_line) fs::resize_file(file, complete);
    text.resize(complete);
  }
  return text;
}

// The rows already in streams.csv.
std::map<long, StreamRow> ReadDoneRows(const fs::path& file, const std::vector<CompareJob>& jobs,
                                       bool drop_cut_line = true) {
  std::map<long, StreamRow> rows;
  std::istringstream lines(WithoutCutLine(file, drop_cut_line));
  std::string line;
  long number = 0;
  while (std::getline(lines, line)) {
    ++number;
    if (number == 1) {
      if (line != StreamRow::CsvHeader())
        throw InputError(
            fmt::format("{}:1: not the header of intman compare's rows", file.string()));
      continue;
    }
    StreamRow r;
    try {
      r = StreamRow::FromCsv(line);
    } catch (const std::invalid_argument& e) {
      throw InputError(fmt::format("{}:{}: {}", file.string(), number, e.what()));
    }
    if (r.index < 0 || r.index >= static_cast<long>(jobs.size()) ||
        jobs[static_cast<size_t>(r.index)].policy != r.policy ||
        jobs[static_cast<size_t>(r.index)].seed != r.seed)
      throw InputError(fmt::format("{}:{}: a row of another comparison", file.string(), number));
    rows[r.index] = r;
  }
  return rows;
}

// Rewrites `file` with its header and data lines sorted by their first field
// (the job index), atomically.
void SortByIndex(const fs::path& file) {
  std::error_code ec;
  if (!fs::exists(file, ec)) return;
  std::ifstream in(file);
  std::string header, line;
  std::getline(in, header);
  std::map<long, std::string> by_index;
  while (std::getline(in, line))
    if (!line.empty()) by_index[std::strtol(line.c_str(), nullptr, 10)] = line;
  std::string text = header + "\n";
  for (const auto& [index, l] : by_index) text += l + "\n";
  OutputFile sorted(file, "", /*overwrite=*/true);  // a hidden file of its own beside it
  sorted.stream() << text;
  sorted.Commit();
}

FILE* OpenAppend(const fs::path& file, const std::string& header) {
  std::error_code ec;
  const bool fresh = !fs::exists(file, ec) || fs::file_size(file, ec) == 0;
  FILE* f = std::fopen(file.c_str(), "a");
  if (!f) throw InputError(fmt::format("{}: cannot write", file.string()));
  if (fresh) std::fprintf(f, "%s\n", header.c_str());
  std::fflush(f);
  return f;
}

// Ends the workers of an interrupted comparison within a second: SIGTERM,
// and SIGKILL for any still there 0.3 s later (a worker in a long solve, or
// one whose SUMO caught SIGTERM). What they leave in .runs is removed after.
template <class Child>
void EndWorkers(const std::vector<Child>& children) {
  for (const Child& c : children) ::kill(c.pid, SIGTERM);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(300);
  for (const Child& c : children) {
    while (std::chrono::steady_clock::now() < deadline) {
      siginfo_t info{};
      if (::waitid(P_PID, static_cast<id_t>(c.pid), &info, WEXITED | WNOHANG | WNOWAIT) != 0 ||
          info.si_pid != 0)
        break;  // it has ended (reaped by the caller)
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    ::kill(c.pid, SIGKILL);  // (a no-op on one that has ended but is not reaped)
  }
}

std::string Duration(double s) {
  const long t = std::lround(s);
  return t >= 3600 ? fmt::format("{}h{:02}m", t / 3600, t / 60 % 60)
                   : fmt::format("{}m{:02}s", t / 60, t % 60);
}

}  // namespace

namespace {

// Each file of a comparison in DIR is a file, and .runs a directory, where
// they are there: else one line naming it, before anything is written.
void CheckComparisonFiles(const fs::path& dir) {
  std::error_code ec;
  for (const char* name : kComparisonFiles) {
    const fs::file_status st = fs::status(dir / name, ec);
    if (fs::exists(st) && !fs::is_regular_file(st))
      throw InputError(fmt::format(
          "{}: not a file (intman compare keeps its {} there); move it away, or give another --out",
          (dir / name).string(), name));
  }
  const fs::file_status runs = fs::symlink_status(dir / ".runs", ec);
  if (fs::exists(runs) && !fs::is_directory(runs))
    throw InputError(fmt::format(
        "{}: not a directory (intman compare runs its streams there); move it away, or give "
        "another --out",
        (dir / ".runs").string()));
}

// The comparison DIR/compare.json records; throws InputError unless it is one
// of `settings`.
nlohmann::json ReadRecordedComparison(const fs::path& dir, const CompareSettings& settings) {
  const fs::path file = dir / "compare.json";
  nlohmann::json found;
  try {
    found = nlohmann::json::parse(std::ifstream(file));
  } catch (const nlohmann::json::exception&) {
    throw InputError(fmt::format("{}: not intman compare's settings", file.string()));
  }
  if (!found.is_object() || found.value("program", "") != "intman compare")
    throw InputError(fmt::format("{}: not intman compare's settings", file.string()));
  nlohmann::json recorded_settings = found;
  recorded_settings.erase("inputs");
  const nlohmann::json wanted = settings.ToJson();
  if (recorded_settings != wanted) {
    std::string differs;
    for (const auto& [key, value] : wanted.items())
      if (!recorded_settings.contains(key) || recorded_settings[key] != value)
        differs += (differs.empty() ? "" : ", ") + key;
    throw InputError(fmt::format(
        "{}: holds a comparison with other settings ({}); give another --out, or the same "
        "settings to resume it",
        dir.string(), differs.empty() ? "keys it has and these do not" : differs));
  }
  return found;
}

// Every job as its worker will run it: each scenario loads (once), takes the
// rates, its policies load their files, and every stream's scenario passes
// Validate() (its bounds on rates, durations and robots) before any stream
// starts.
void CheckEveryJob(const CompareSettings& settings) {
  std::map<std::string, ScenarioConfig> loaded;
  for (const std::string& name : settings.scenarios) {
    ScenarioConfig sc = LoadScenario(ResolveScenarioPath(name));
    if (!sc.routes.empty() && !settings.rates.empty())
      throw InputError(fmt::format(
          "--rates: the robots of scenario {} come from its route file {}; generate scenarios "
          "with other rates instead (intman scenario generate)",
          name, sc.routes));
    // Learned policies load their files (the scenario's, without file=).
    for (const std::string& policy : settings.policies) {
      if (settings.Worlds().IsWorldDriven(policy)) continue;
      try {
        BuiltinPolicies().MakeStrategy(PolicySpec::Parse(RegistrySpecText(policy)),
                                       ScenarioPolicyContext(sc, settings.first_seed));
      } catch (const std::invalid_argument& e) {
        throw InputError(fmt::format("--policies {} on scenario {}: {}", policy, name, e.what()));
      }
    }
    loaded.emplace(name, std::move(sc));
  }
  for (const CompareJob& job : PlanJobs(settings))
    JobScenario(loaded.at(job.scenario), job).Validate();
}

}  // namespace

void PrepareComparisonDirectory(const CompareSettings& settings, const fs::path& dir) {
  settings.Validate();
  std::error_code ec;
  const fs::path settings_file = dir / "compare.json";
  std::optional<nlohmann::json> found;  // the comparison DIR holds
  if (fs::exists(dir, ec)) {
    if (!fs::is_directory(dir, ec))
      throw InputError(fmt::format("{}: not a directory", dir.string()));
    CheckComparisonFiles(dir);
    if (fs::exists(settings_file, ec))
      found = ReadRecordedComparison(dir, settings);
    else if (!fs::is_empty(dir, ec))
      throw InputError(
          fmt::format("{}: exists and holds no comparison of intman compare (nothing was changed)",
                      dir.string()));
  }
  CheckEveryJob(settings);
  // A resumed comparison is the same comparison: its streams would come out
  // as its rows did.
  const nlohmann::json inputs = ComparisonInputs(settings);
  if (found)
    if (const auto why =
            InputsChange(found->contains("inputs") ? (*found)["inputs"] : nlohmann::json(), inputs))
      throw InputError(fmt::format(
          "{}: holds a comparison whose streams would not come out as its rows did: {}; give "
          "another --out, or restore what changed to resume it",
          dir.string(), *why));
  fs::create_directories(dir, ec);
  if (ec) throw InputError(fmt::format("{}: cannot create: {}", dir.string(), ec.message()));
  if (!found) {
    nlohmann::json wanted = settings.ToJson();
    wanted["inputs"] = inputs;
    WriteTextFile(settings_file, wanted.dump(2) + "\n");
  }
}

namespace {

// A worker process as the parent sees it: its two pipes, the job it is
// running, and the part of its answer read so far.
struct WorkerChild {
  pid_t pid = -1;      // a worker process, or -1 for
  std::thread thread;  // the worker thread of a comparison run in this process
  int jobs_fd = -1, results_fd = -1;
  std::string buffer;
  bool busy = false;
  long job = -1;
};

// Whether a policy of the comparison lives in this process (a Python
// callable, PolicyEntry::in_process): its streams then run here, on one
// thread, since a forked interpreter could deadlock.
bool RunsInProcess(const CompareSettings& settings) {
  const PolicyRegistry registry = BuiltinPolicies();
  for (const std::string& policy : settings.policies) {
    if (settings.Worlds().IsWorldDriven(policy)) continue;
    const PolicyEntry* e = registry.Find(PolicySpec::Parse(RegistrySpecText(policy)).name);
    if (e && e->in_process) return true;
  }
  return false;
}

// Forks `n_workers` workers, each running its streams under work_dir/wN
// (one thread instead when RunsInProcess).
std::vector<WorkerChild> StartWorkers(int n_workers, const std::vector<CompareJob>& jobs,
                                      const CompareSettings& settings, const fs::path& work_dir) {
  const bool in_process = RunsInProcess(settings);
  if (in_process) n_workers = 1;
  std::vector<WorkerChild> children(static_cast<size_t>(n_workers));
  std::fflush(nullptr);  // nothing buffered is written twice, by a child too
  for (int w = 0; w < n_workers; ++w) {
    int to_child[2], from_child[2];
    if (pipe2(to_child, O_CLOEXEC) != 0 || pipe2(from_child, O_CLOEXEC) != 0)
      throw std::runtime_error("cannot create a pipe to a worker");
    if (in_process) {
      WorkerChild& c = children[static_cast<size_t>(w)];
      c.thread = std::thread(ServeJobs, to_child[0], from_child[1], std::cref(jobs),
                             std::cref(settings), work_dir / fmt::format("w{}", w));
      c.jobs_fd = to_child[1];
      c.results_fd = from_child[0];
      continue;
    }
    const pid_t pid = fork();
    if (pid < 0) throw std::runtime_error("cannot start a worker process");
    if (pid == 0) {
      ::close(to_child[1]);
      ::close(from_child[0]);
      for (const WorkerChild& c : children) {  // the other workers' pipes
        if (c.jobs_fd >= 0) ::close(c.jobs_fd);
        if (c.results_fd >= 0) ::close(c.results_fd);
      }
      Worker(to_child[0], from_child[1], jobs, settings, work_dir / fmt::format("w{}", w));
    }
    ::close(to_child[0]);
    ::close(from_child[1]);
    WorkerChild& c = children[static_cast<size_t>(w)];
    c.pid = pid;
    c.jobs_fd = to_child[1];
    c.results_fd = from_child[0];
  }
  return children;
}

// The files a comparison appends its streams' answers to, as they come.
struct AnswerFiles {
  FILE* rows = nullptr;
  FILE* times = nullptr;
  FILE* failures = nullptr;
  // junction_streams.csv, opened at the first stream on a network.
  fs::path junctions_file;
  FILE* junctions = nullptr;
  FILE* Junctions() {
    if (!junctions) junctions = OpenAppend(junctions_file, JunctionStreamRow::CsvHeader());
    return junctions;
  }
  void Close() {
    for (FILE* f : {rows, times, failures, junctions})
      if (f) std::fclose(f);
    rows = times = failures = junctions = nullptr;
  }
};

// The progress line: what it says besides the report's counts.
struct ProgressLine {
  bool shown = false;
  const std::string& label;
  std::chrono::steady_clock::time_point start;
};

// The parent's side of the streams: hands the pending jobs to the workers
// one at a time and writes each answer into the comparison's files as it
// comes, the row last-flushed-first so that a resumed comparison never
// misses one.
class StreamDispatch {
 public:
  StreamDispatch(const std::vector<CompareJob>& jobs, const CompareSettings& settings,
                 const std::vector<long>& pending, const std::atomic<bool>& stop,
                 const ProgressLine& progress, AnswerFiles& files, CompareReport& report)
      : jobs_(jobs),
        settings_(settings),
        pending_(pending),
        stop_(stop),
        progress_(progress),
        files_(files),
        report_(report) {}

  // Until every worker is idle with no job left, or `stop` is set.
  void Run(std::vector<WorkerChild>& children) {
    for (WorkerChild& c : children) Dispatch(c);
    while (true) {
      std::vector<pollfd> fds;
      std::vector<WorkerChild*> owners;
      for (WorkerChild& c : children)
        if (c.busy) {
          fds.push_back({c.results_fd, POLLIN, 0});
          owners.push_back(&c);
        }
      if (fds.empty()) break;
      if (stop_) break;
      const int ready = ::poll(fds.data(), fds.size(), 200);
      if (ready < 0 && errno == EINTR) continue;
      for (size_t i = 0; i < fds.size(); ++i)
        if (fds[i].revents & (POLLIN | POLLHUP | POLLERR)) Read(*owners[i]);
    }
  }

 private:
  // The next pending job to worker `c`; with none (or stopped), its end.
  void Dispatch(WorkerChild& c) {
    if (next_ < pending_.size() && !stop_) {
      c.job = pending_[next_++];
      const std::string line = fmt::format("{}\n", c.job);
      if (::write(c.jobs_fd, line.data(), line.size()) != static_cast<ssize_t>(line.size()))
        throw std::runtime_error("a worker process ended early");
      c.busy = true;
    } else if (c.jobs_fd >= 0) {
      ::close(c.jobs_fd);  // no more work: the worker exits
      c.jobs_fd = -1;
    }
  }

  void Show() const {
    if (!progress_.shown) return;
    const double s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - progress_.start).count();
    const double rate = s > 0 ? static_cast<double>(finished_now_) / s : 0.0;
    const long left = static_cast<long>(pending_.size()) - finished_now_;
    std::cerr << fmt::format(
                     "\r{}: {}/{} streams ({:.1f} %), {:.2f} streams/s, ETA {}, failed {}  ",
                     progress_.label, report_.done_before + finished_now_, report_.jobs,
                     100.0 * static_cast<double>(report_.done_before + finished_now_) /
                         static_cast<double>(report_.jobs),
                     rate, rate > 0 ? Duration(static_cast<double>(left) / rate) : "?",
                     report_.failed)
              << std::flush;
  }

  // What worker `c` has written, its complete lines handled.
  void Read(WorkerChild& c) {
    char chunk[65536];
    const ssize_t n = ::read(c.results_fd, chunk, sizeof chunk);
    if (n <= 0 && stop_) {  // an in-process stream ended by the interrupt, without its row
      c.busy = false;
      return;
    }
    if (n <= 0)  // the worker died in the middle of a stream
      throw std::runtime_error(
          fmt::format("a worker process ended while running stream {} (reproduce: {})", c.job,
                      Job(c).Command(settings_.backend)));
    c.buffer.append(chunk, static_cast<size_t>(n));
    size_t eol;
    while ((eol = c.buffer.find('\n')) != std::string::npos) {
      const std::string line = c.buffer.substr(0, eol);
      c.buffer.erase(0, eol + 1);
      OnAnswerLine(c, line);
    }
  }

  // One line of Worker's answer: J <junction row>, R <row>, T <timings>, F
  // <message> or D.
  void OnAnswerLine(WorkerChild& c, const std::string& line) {
    if (line.rfind("J ", 0) == 0) {
      std::fprintf(files_.Junctions(), "%s\n", line.c_str() + 2);
    } else if (line.rfind("R ", 0) == 0) {
      std::fprintf(files_.rows, "%s\n", line.c_str() + 2);
      if (line.find(",failed,") != std::string::npos) ++report_.failed;
    } else if (line.rfind("T ", 0) == 0) {
      std::fprintf(files_.times, "%s\n", line.c_str() + 2);
    } else if (line.rfind("F ", 0) == 0) {
      const std::string command = Job(c).Command(settings_.backend);
      std::fprintf(files_.failures, "%ld,%s,%s\n", c.job, DoubledQuoted(command, '"').c_str(),
                   DoubledQuoted(line.substr(2), '"').c_str());
      std::fflush(files_.failures);
      std::cerr << fmt::format("{}compare: stream {} failed: {} (reproduce: {})\n",
                               progress_.shown ? "\r" : "", c.job, line.substr(2), command);
    } else if (line == "D") {
      // The row last, so that a resumed comparison never misses one (a
      // junction's rows without their stream's row are dropped).
      if (files_.junctions) std::fflush(files_.junctions);
      std::fflush(files_.times);
      std::fflush(files_.rows);
      c.busy = false;
      ++finished_now_;
      ++report_.ran;
      Show();
      Dispatch(c);
    }
  }

  const CompareJob& Job(const WorkerChild& c) const { return jobs_[static_cast<size_t>(c.job)]; }

  const std::vector<CompareJob>& jobs_;
  const CompareSettings& settings_;
  const std::vector<long>& pending_;
  const std::atomic<bool>& stop_;
  const ProgressLine& progress_;
  AnswerFiles& files_;
  CompareReport& report_;
  size_t next_ = 0;  // in pending_
  long finished_now_ = 0;
};

// The jobs of this shard that streams.csv has no row of yet, in order.
std::vector<long> PendingJobs(const std::vector<CompareJob>& jobs, const CompareSettings& settings,
                              const std::map<long, StreamRow>& done) {
  std::vector<long> pending;
  for (const CompareJob& j : jobs)
    if (settings.RunsJob(j.index) && !done.count(j.index)) pending.push_back(j.index);
  return pending;
}

// Runs the pending jobs on up to `workers` processes, appending their answers
// to DIR's files; sets report.interrupted when `stop` ended it early.
void RunPendingJobs(const fs::path& dir, const std::vector<CompareJob>& jobs,
                    const CompareSettings& settings, const std::vector<long>& pending, int workers,
                    const ProgressLine& progress, const std::atomic<bool>& stop,
                    CompareReport& report) {
  const fs::path work_dir = dir / ".runs";
  fs::create_directories(work_dir);
  AnswerFiles files{OpenAppend(dir / "streams.csv", StreamRow::CsvHeader()),
                    OpenAppend(dir / "timings.csv", StreamTimings::CsvHeader()),
                    OpenAppend(dir / "failures.csv", "index,command,error"),
                    dir / "junction_streams.csv"};
  const int n_workers = std::max(1, std::min<int>(workers, static_cast<int>(pending.size())));
  std::vector<WorkerChild> children = StartWorkers(n_workers, jobs, settings, work_dir);
  try {
    StreamDispatch(jobs, settings, pending, stop, progress, files, report).Run(children);
  } catch (...) {
    for (WorkerChild& c : children) {
      if (c.jobs_fd >= 0) ::close(c.jobs_fd);  // no more jobs: a thread ends after its stream
      c.jobs_fd = -1;
    }
    if (!children.empty() && children.front().pid > 0) EndWorkers(children);
    for (WorkerChild& c : children) {
      if (c.pid > 0) ::waitpid(c.pid, nullptr, 0);
      if (c.thread.joinable()) c.thread.join();
      ::close(c.results_fd);
    }
    files.Close();
    throw;
  }
  report.interrupted = static_cast<bool>(stop);
  for (WorkerChild& c : children)
    if (c.jobs_fd >= 0) ::close(c.jobs_fd);
  // A worker thread ends after its stream (it cannot be killed).
  const bool processes = !children.empty() && children.front().pid > 0;
  if (report.interrupted && processes) EndWorkers(children);
  for (WorkerChild& c : children) {
    int status = 0;
    if (c.pid > 0) ::waitpid(c.pid, &status, 0);
    if (c.thread.joinable()) c.thread.join();
    ::close(c.results_fd);
  }
  files.Close();
  if (progress.shown) std::cerr << "\n";
}

// junction_streams.csv's lines by (job, junction), of the streams `done` has
// an ok row of: a line of a stream killed before its row was written, or
// written again when it ran again, counts once.
std::map<std::pair<long, std::string>, std::string> JunctionLines(
    const fs::path& file, const std::map<long, StreamRow>& done) {
  std::map<std::pair<long, std::string>, std::string> lines;
  std::istringstream in(WithoutCutLine(file, /*drop_cut_line=*/false));
  std::string line;
  std::getline(in, line);  // header
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    JunctionStreamRow r;
    try {
      r = JunctionStreamRow::FromCsv(line);
    } catch (const std::exception& e) {
      throw InputError(
          fmt::format("{}: not a row of intman compare ({}): {}", file.string(), e.what(), line));
    }
    const auto it = done.find(r.index);
    if (it != done.end() && it->second.status == "ok") lines[{r.index, r.junction}] = line;
  }
  return lines;
}

// junction_streams.csv with only JunctionLines, sorted, and its tables; nothing
// where no stream ran on a network.
void FinishJunctionRows(const fs::path& dir, const std::map<long, StreamRow>& done,
                        const std::string& base_policy) {
  const fs::path file = dir / "junction_streams.csv";
  std::error_code ec;
  if (!fs::exists(file, ec)) return;
  std::string text = JunctionStreamRow::CsvHeader() + "\n";
  std::vector<JunctionStreamRow> rows;
  for (const auto& [key, line] : JunctionLines(file, done)) {
    text += line + "\n";
    rows.push_back(JunctionStreamRow::FromCsv(line));
  }
  OutputFile sorted(file, "", /*overwrite=*/true);
  sorted.stream() << text;
  sorted.Commit();
  WriteJunctionTables(rows, base_policy, dir / "junction_tables.csv");
}

// The files of a finished comparison: its rows sorted, the report's totals
// over every row, the tables and the plots.
void FinishComparison(const fs::path& dir, const CompareSettings& settings,
                      const std::vector<CompareJob>& jobs, CompareReport& report) {
  const fs::path rows_file = dir / "streams.csv";
  SortByIndex(rows_file);
  SortByIndex(dir / "timings.csv");
  SortByIndex(dir / "failures.csv");
  const std::map<long, StreamRow> done = ReadDoneRows(rows_file, jobs);
  std::vector<StreamRow> all;
  for (auto& [index, row] : done) {
    all.push_back(row);
    report.check_violations += row.check_violations;
    report.world_collisions += row.world_collisions;
  }
  report.failed = static_cast<long>(
      std::count_if(all.begin(), all.end(), [](const StreamRow& r) { return r.status != "ok"; }));
  WriteTables(all, settings.base_policy, dir / "tables.csv",
              ScenarioCapacities(settings.scenarios));
  FinishJunctionRows(dir, done, settings.base_policy);
  report.plots_problem = WritePlots(dir, settings);
}

double SecondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace

CompareReport RunComparison(const CompareSettings& settings, const fs::path& dir, int workers,
                            bool progress, const std::atomic<bool>& stop,
                            const std::string& progress_label) {
  const auto start = std::chrono::steady_clock::now();
  PrepareComparisonDirectory(settings, dir);
  const std::vector<CompareJob> jobs = PlanJobs(settings);
  // A comparison killed while writing leaves a cut line: dropped, its stream
  // runs again.
  const std::map<long, StreamRow> done = ReadDoneRows(dir / "streams.csv", jobs);
  for (const char* name : {"timings.csv", "failures.csv", "junction_streams.csv"})
    WithoutCutLine(dir / name);
  CompareReport report;
  report.done_before = static_cast<long>(done.size());
  const std::vector<long> pending = PendingJobs(jobs, settings, done);
  report.jobs = static_cast<long>(pending.size() + done.size());  // this shard's

  const fs::path work_dir = dir / ".runs";
  RemoveRunLeftovers(work_dir);  // of a comparison that was killed; a user's files stay
  if (!pending.empty())
    RunPendingJobs(dir, jobs, settings, pending, workers, {progress, progress_label, start}, stop,
                   report);
  RemoveRunLeftovers(work_dir);  // our run directories, checked or cut short
  if (!report.interrupted) FinishComparison(dir, settings, jobs, report);
  report.wall_s = SecondsSince(start);
  return report;
}

namespace {

// What the shards read so far add up to.
struct MergedShards {
  std::optional<CompareSettings> whole;  // the settings, unsharded
  int count = 0;                         // N of the shards K/N
  std::map<int, fs::path> by_shard;
  std::map<long, std::string> rows, timings, failures;  // each file's lines by job index
  std::map<std::pair<long, std::string>, std::string> junction_rows;  // by job and junction
  nlohmann::json inputs;  // what the streams of the first shard depended on
};

// Shard DIR's compare.json, read as settings.
nlohmann::json ReadShardSettings(const fs::path& dir) {
  const fs::path file = dir / "compare.json";
  try {
    return nlohmann::json::parse(std::ifstream(file));
  } catch (const nlohmann::json::exception&) {
    throw InputError(fmt::format("{}: not the settings of intman compare", file.string()));
  }
}

// Shard DIR (settings `s`, compare.json `j`) is one of the comparison of the
// shards before it (the first of them `first`), with the same inputs, and
// not given twice; throws InputError otherwise.
void CheckShardBelongs(const fs::path& dir, const fs::path& first, const CompareSettings& s,
                       const nlohmann::json& j, MergedShards& m) {
  CompareSettings unsharded = s;
  unsharded.shard_index = unsharded.shard_count = 1;
  if (!m.whole) m.whole = unsharded;
  if (m.whole->ToJson() != unsharded.ToJson())
    throw InputError(
        fmt::format("{}: a shard of another comparison than {}", dir.string(), first.string()));
  if (m.by_shard.empty()) m.inputs = j.value("inputs", nlohmann::json());
  if (j.value("inputs", nlohmann::json()) != m.inputs)
    throw InputError(fmt::format(
        "{}: a shard of the same settings as {} but other inputs (another build of intman, or "
        "a scenario or policy file that changed in between)",
        dir.string(), first.string()));
  if (!m.by_shard.emplace(s.shard_index, dir).second)
    throw InputError(fmt::format("--merge: shard {}/{} given twice ({} and {})", s.shard_index,
                                 s.shard_count, m.by_shard[s.shard_index].string(), dir.string()));
  if (m.count == 0) m.count = s.shard_count;
  if (s.shard_count != m.count)
    throw InputError(fmt::format("{}: shard {}/{} among shards of {}", dir.string(), s.shard_index,
                                 s.shard_count, m.count));
}

// Shard DIR's rows (every one of its jobs: else InputError), timings and
// failures, into `m`.
void AddShardLines(const fs::path& dir, const CompareSettings& s, MergedShards& m) {
  const std::vector<CompareJob> jobs = PlanJobs(s);
  const std::map<long, StreamRow> done =
      ReadDoneRows(dir / "streams.csv", jobs, /*drop_cut_line=*/false);
  long expected = 0;
  for (const CompareJob& job : jobs) expected += s.RunsJob(job.index);
  if (static_cast<long>(done.size()) != expected)
    throw InputError(
        fmt::format("{}: shard {}/{} is not finished ({} of {} streams; run it "
                    "again to finish it)",
                    dir.string(), s.shard_index, s.shard_count, done.size(), expected));
  for (const auto& [index, row] : done) m.rows[index] = row.ToCsv();
  m.junction_rows.merge(JunctionLines(dir / "junction_streams.csv", done));
  for (const char* name : {"timings.csv", "failures.csv"}) {
    std::ifstream in(dir / name);
    std::string line;
    std::getline(in, line);  // header
    while (std::getline(in, line))
      if (!line.empty())
        (std::string(name) == "timings.csv" ? m.timings
                                            : m.failures)[std::strtol(line.c_str(), nullptr, 10)] =
            line;
  }
}

// Every shard of `shards` read and checked, in their order.
MergedShards ReadShards(const std::vector<fs::path>& shards, const WorldRegistry& worlds) {
  MergedShards m;
  for (const fs::path& dir : shards) {
    const nlohmann::json j = ReadShardSettings(dir);
    const CompareSettings s = CompareSettings::FromJson(j, (dir / "compare.json").string(), worlds);
    CheckShardBelongs(dir, shards.front(), s, j, m);
    AddShardLines(dir, s, m);
  }
  if (static_cast<int>(m.by_shard.size()) != m.count)
    throw InputError(fmt::format("--merge: {} of the {} shards given", m.by_shard.size(), m.count));
  return m;
}

// A hidden directory beside the merge's target, removed unless it was moved
// into place.
struct StagedMerge {
  fs::path target, staging;
  bool moved = false;
  ~StagedMerge() {
    std::error_code ignored;
    if (!moved) fs::remove_all(staging, ignored);  // made by mkdtemp: ours alone
  }
};

// The merged comparison's files in `staging`, as one unsharded run writes
// them; the report's totals.
CompareReport WriteMerged(const fs::path& staging, const MergedShards& m) {
  auto write = [&](const char* name, const std::string& header,
                   const std::map<long, std::string>& lines) {
    std::string text = header + "\n";
    for (const auto& [index, line] : lines) text += line + "\n";
    WriteTextFile(staging / name, text);
  };
  nlohmann::json settings_json = m.whole->ToJson();
  if (!m.inputs.is_null()) settings_json["inputs"] = m.inputs;
  WriteTextFile(staging / "compare.json", settings_json.dump(2) + "\n");
  write("streams.csv", StreamRow::CsvHeader(), m.rows);
  write("timings.csv", StreamTimings::CsvHeader(), m.timings);
  write("failures.csv", "index,command,error", m.failures);
  if (!m.junction_rows.empty()) {
    std::string text = JunctionStreamRow::CsvHeader() + "\n";
    std::vector<JunctionStreamRow> rows;
    for (const auto& [key, line] : m.junction_rows) {
      text += line + "\n";
      rows.push_back(JunctionStreamRow::FromCsv(line));
    }
    WriteTextFile(staging / "junction_streams.csv", text);
    WriteJunctionTables(rows, m.whole->base_policy, staging / "junction_tables.csv");
  }
  std::vector<StreamRow> all;
  CompareReport report;
  for (const auto& [index, line] : m.rows) {
    all.push_back(StreamRow::FromCsv(line));
    report.check_violations += all.back().check_violations;
    report.world_collisions += all.back().world_collisions;
    report.failed += all.back().status != "ok";
  }
  WriteTables(all, m.whole->base_policy, staging / "tables.csv",
              ScenarioCapacities(m.whole->scenarios));
  report.plots_problem = WritePlots(staging, *m.whole);
  report.jobs = static_cast<long>(all.size());
  report.done_before = report.jobs;
  return report;
}

}  // namespace

CompareReport MergeShards(const std::vector<fs::path>& shards, const fs::path& out,
                          const WorldRegistry& worlds, const std::atomic<bool>* stop) {
  if (shards.empty()) throw InputError("--merge: give the shard directories");
  std::error_code ec;
  if (fs::exists(out, ec) && !(fs::is_directory(out, ec) && fs::is_empty(out, ec)))
    throw InputError(
        fmt::format("{}: exists and is not empty (merge into a new directory)", out.string()));
  const MergedShards merged = ReadShards(shards, worlds);
  // Written apart and renamed into place: an interrupted or failed merge
  // leaves no half-merged `out`.
  fs::path target = out.lexically_normal();
  if (target.filename().empty()) target = target.parent_path();
  const fs::path parent = target.has_parent_path() ? target.parent_path() : fs::path(".");
  fs::create_directories(parent, ec);
  if (ec) throw InputError(fmt::format("{}: cannot create: {}", parent.string(), ec.message()));
  StagedMerge staged{target, MakeHiddenDirectory(parent, target.filename().string() + ".partial")};
  const CompareReport report = WriteMerged(staged.staging, merged);
  if (stop && *stop) throw Interrupted(SIGINT);
  // Onto a missing or empty directory (rename(2) replaces an empty one).
  if (::rename(staged.staging.c_str(), target.c_str()) != 0)
    throw InputError(fmt::format("{}: cannot write the merged comparison there: {}",
                                 target.string(), std::strerror(errno)));
  staged.moved = true;
  return report;
}

}  // namespace intman
