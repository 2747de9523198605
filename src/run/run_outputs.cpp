#include "run/run_outputs.hpp"

#include "run/fault_costs.hpp"
#include "run/fault_injection.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>

#include "instances/problem_io.hpp"
#include "network/geometry_json.hpp"

// A number of the run outputs: the shortest decimal form that keeps 1e-11 m
// resolution (no "-0"); the same value always prints the same way, so equal
// runs give byte-identical files. Formatted in place, without a string.
struct Num {
  double v;
};
// An optional number: empty when absent.
struct Opt {
  std::optional<double> v;
};
template <>
struct fmt::formatter<Num> {
  constexpr auto parse(fmt::format_parse_context& ctx) { return ctx.begin(); }
  template <typename Context>
  auto format(Num n, Context& ctx) const {
    // std::to_chars is printf's %.12g, several times faster than fmt's {:.12g}.
    char buf[32];
    const auto r = std::to_chars(buf, buf + sizeof buf, n.v == 0.0 ? 0.0 : n.v,
                                 std::chars_format::general, 12);
    return std::copy(buf, r.ptr, ctx.out());
  }
};
template <>
struct fmt::formatter<Opt> {
  constexpr auto parse(fmt::format_parse_context& ctx) { return ctx.begin(); }
  template <typename Context>
  auto format(const Opt& n, Context& ctx) const {
    return n.v ? fmt::format_to(ctx.out(), "{}", Num{*n.v}) : ctx.out();
  }
};

namespace intman {

// The fields of trajectories.csv, which has a row per robot and simulation
// step, are formatted by hand from integers, since general-purpose float
// formatting would cost more than the whole simulation. A number is written
// rounded to 1e-11 (as fixed point, trailing zeros dropped): the resolution Num
// keeps for positions, deterministic, and read back by any CSV reader. Values
// beyond 1e7 in magnitude fall back to Num's form.
char* FormatTrajectoryNumber(double v, char* buf) {
  char* end = buf;
  if (!(std::abs(v) < 1e7)) {
    return std::to_chars(buf, buf + kTrajectoryNumberChars, v, std::chars_format::general, 12).ptr;
  }
  constexpr long long kScale = 100000000000LL;  // 1e11
  long long q = std::llround(v * 1e11);
  // A sign only for q < 0, which then has a nonzero digit: never "-0".
  if (q < 0) {
    *end++ = '-';
    q = -q;
  }
  end = std::to_chars(end, buf + kTrajectoryNumberChars, q / kScale).ptr;
  if (const long long frac = q % kScale; frac != 0) {
    // The 11 fraction digits: frac with its leading zeros, trailing ones dropped.
    char digits[24];
    const int len =
        static_cast<int>(std::to_chars(digits, digits + sizeof digits, frac).ptr - digits);
    int last = len;
    while (digits[last - 1] == '0') --last;
    *end++ = '.';
    for (int i = len; i < 11; ++i) *end++ = '0';
    end = std::copy(digits, digits + last, end);
  }
  return end;
}

double TrajectoryNumberAsRead(double v) {
  // The text is q * 1e-11 for q = llround(v * 1e11); where q and 1e11 are
  // exact doubles, the correctly rounded division is the nearest double to
  // that decimal, which is what a correct reader (from_chars) returns.
  constexpr double kExact = 9007199254740992.0;  // 2^53
  if (std::abs(v) < 1e7) {
    const double q = static_cast<double>(std::llround(v * 1e11));
    if (std::abs(q) < kExact) return q / 1e11;
  }
  char buf[kTrajectoryNumberChars];
  char* end = FormatTrajectoryNumber(v, buf);
  double value = 0.0;
  std::from_chars(buf, end, value);
  return value;
}

namespace {

class CsvFile {
 public:
  explicit CsvFile(const std::filesystem::path& path) : path_(path), out_(path) {
    if (!out_) throw std::runtime_error(path.string() + ": cannot open for writing");
  }
  void Line(std::string_view line) {
    out_.write(line.data(), static_cast<std::streamsize>(line.size()));
    out_.put('\n');
  }
  // One row, formatted into a reused buffer (trajectories.csv has one per robot
  // and simulation step: the run's largest output).
  template <typename... Args>
  void Row(fmt::format_string<Args...> format, Args&&... args) {
    buffer_.clear();
    fmt::format_to(fmt::appender(buffer_), format, std::forward<Args>(args)...);
    buffer_.push_back('\n');
    out_.write(buffer_.data(), static_cast<std::streamsize>(buffer_.size()));
  }
  // A number of trajectories.csv (FormatTrajectoryNumber).
  CsvFile& Number(double v) {
    Separate();
    char buf[kTrajectoryNumberChars];
    buffer_.append(buf, FormatTrajectoryNumber(v, buf));
    return *this;
  }
  CsvFile& Number(const std::optional<double>& v) {
    if (v) return Number(*v);
    Separate();
    return *this;
  }
  CsvFile& Integer(long long v) {
    Separate();
    char buf[24];
    const auto r = std::to_chars(buf, buf + sizeof buf, v);
    buffer_.append(buf, r.ptr);
    return *this;
  }
  CsvFile& Text(std::string_view v) {
    Separate();
    buffer_.append(v.data(), v.data() + v.size());
    return *this;
  }
  void EndRow() {
    buffer_.push_back('\n');
    out_.write(buffer_.data(), static_cast<std::streamsize>(buffer_.size()));
    buffer_.clear();
    first_field_ = true;
  }
  void Close() {
    out_.close();
    if (!out_) throw std::runtime_error(path_.string() + ": write failed");
  }

 private:
  void Separate() {
    if (!first_field_) buffer_.push_back(',');
    first_field_ = false;
  }
  std::filesystem::path path_;
  std::ofstream out_;
  fmt::memory_buffer buffer_;
  bool first_field_ = true;
};

std::string_view PhaseName(Phase phase) {
  return phase == Phase::kCoordinated ? "coordinated" : "provisional";
}

// A text field as a CSV reader takes it back: as it is, or quoted with its
// quotes doubled where it holds a separator or a quote. SUMO's own ids never
// do (it refuses them), but a network written by hand may.
std::string CsvText(std::string_view text) {
  if (text.find_first_of(",\"\r\n") == std::string_view::npos) return std::string(text);
  std::string quoted = "\"";
  for (const char c : text) {
    if (c == '"') quoted += '"';
    quoted += c;
  }
  return quoted + '"';
}

// trajectories.csv: one row per robot of the RoI and step.
class TrajectoriesCsv final : public RunObserver {
 public:
  explicit TrajectoriesCsv(const OutputDirectory& out) : file_(out.File("trajectories.csv")) {}
  void OnStart(const RunStart& start) override {
    // Worlds that simulate or measure on their own also get the plan and the
    // plane pose next to what they report (docs/design.md §10.2: x_plan; poses for the checker).
    world_state_ = start.world_state;
    has_plans_ = start.has_plans;
    // On a network, the junction whose region the robot is in: lane and x are its.
    network_ = start.network != nullptr;
    file_.Line(std::string(world_state_ ? "t,robot,lane,x,v,u,phase,x_plan,v_plan,pos_x,pos_y,angle"
                                        : "t,robot,lane,x,v,u,phase") +
               (network_ ? ",junction" : ""));
  }
  void OnStep(const StepSample& s) override {
    for (const StepRobot& robot : *s.robots) {
      const RobotReport& o = *robot.report;
      file_.Number(s.t).Integer(o.id).Integer(o.lane).Number(o.state.x).Number(o.state.v);
      // A phase computed ahead (the lab) begins at its t_coord.
      const RobotRecord& r = *robot.record;
      const bool coordinated =
          r.phase == Phase::kCoordinated && (!r.t_coord || s.t >= *r.t_coord - 1e-9);
      file_.Number(robot.u).Text(
          PhaseName(coordinated ? Phase::kCoordinated : Phase::kProvisional));
      if (world_state_) {
        const PlanePose pose = o.pose.value_or(PlanePose{});
        auto pose_field = [&](double value) {
          return o.pose ? std::optional(value) : std::nullopt;
        };
        if (has_plans_) {
          file_.Number(robot.planned.x).Number(robot.planned.v);
        } else {  // no plan: the world's own logic drives the robot (sumo-native)
          file_.Number(std::nullopt).Number(std::nullopt);
        }
        file_.Number(pose_field(pose.x_m)).Number(pose_field(pose.y_m));
        file_.Number(pose_field(pose.heading_deg));
      }
      if (network_) file_.Text(CsvText(o.junction));
      file_.EndRow();
    }
  }
  void OnFinish(const std::map<int, RobotRecord>&, const RunResult&) override { file_.Close(); }

 private:
  CsvFile file_;
  bool world_state_ = false;
  bool has_plans_ = true;
  bool network_ = false;
};

// phases.csv: one row per coordination instant.
class PhasesCsv final : public RunObserver {
 public:
  explicit PhasesCsv(const OutputDirectory& out) : file_(out.File("phases.csv")) {}
  void OnStart(const RunStart& start) override {
    // docs/design.md §10.2's columns, then Σ J of the robots the phase scheduled and the
    // strategy's upper bound on it (combined:bound=1), empty when it has none; on a
    // network, last, the junction whose phase the row is.
    network_ = start.network != nullptr;
    file_.Line(
        "k,t,n_provisional,n_scheduled,n_deferred,precedence_s,solve_s,objective_m,upper_bound_m" +
        std::string(network_ ? ",junction" : ""));
  }
  void OnCoordination(double t, const CoordinationStats& stats) override {
    const std::string junction =
        network_ ? "," + std::string(CsvText(stats.junction)) : std::string();
    file_.Row("{},{},{},{},{},{:.9f},{:.9f},{},{}{}", stats.k, Num{t}, stats.n_provisional,
              stats.n_scheduled, stats.n_deferred, stats.precedence_s, stats.solve_s,
              Num{stats.objective}, Opt{stats.upper_bound}, junction);
  }
  void OnFinish(const std::map<int, RobotRecord>&, const RunResult&) override { file_.Close(); }

 private:
  CsvFile file_;
  bool network_ = false;
};

// collisions.csv: the collisions the world registered.
class CollisionsCsv final : public RunObserver {
 public:
  explicit CollisionsCsv(const OutputDirectory& out) : file_(out.File("collisions.csv")) {
    file_.Line("t,robot,other,type,lane");
  }
  void OnCollision(const WorldCollision& c) override {
    file_.Row("{},{},{},{},{}", Num{c.t}, c.robot, c.other, c.type, c.lane);
  }
  void OnFinish(const std::map<int, RobotRecord>&, const RunResult&) override { file_.Close(); }

 private:
  CsvFile file_;
};

// Observed event times only: a robot still in the RoI at the drain limit has
// a planned t_exit (or t_enter) after the end, which the run never saw.
std::optional<double> ObservedByEnd(const std::optional<double>& t, const RunResult& result) {
  return t && *t <= result.end_time_s ? t : std::nullopt;
}

// robots.csv: one row per robot, written at the end.
class RobotsCsv final : public RunObserver {
 public:
  RobotsCsv(const OutputDirectory& out, double robot_width_m)
      : file_(out.File("robots.csv")), robot_width_m_(robot_width_m) {}
  void OnStart(const RunStart& start) override {
    geometry_ = start.geometry;
    network_ = start.network;
  }
  void OnFinish(const std::map<int, RobotRecord>& robots, const RunResult& result) override {
    file_.Line(
        "robot,lane,priority,vmax,length,t_tentative,t_arrival,v_arrival,t_coord,t_enter,t_exit,"
        "provisional_phases,width");
    // On a network a robot's lane is its first leg's, at that leg's junction.
    std::map<int, const Geometry*> entered;
    if (network_)
      for (const LegTimes& leg : result.legs)
        if (const SumoIntersection* j = network_->Find(leg.junction))
          entered.try_emplace(leg.robot, &j->geometry);
    for (const auto& [id, r] : robots) {
      const auto at = entered.find(id);
      const Geometry& geometry = at == entered.end() ? *geometry_ : *at->second;
      const double width =
          robot_width_m_ > 0 ? robot_width_m_ : geometry.lane(r.params.lane).width_m;
      file_.Row("{},{},{},{},{},{},{},{},{},{},{},{},{}", id, r.params.lane, Num{r.params.priority},
                Num{r.params.vmax_mps}, Num{r.params.length_m}, Num{r.t_tentative},
                Num{r.t_arrival}, Num{r.arrival_state.v}, Opt{r.t_coord},
                Opt{ObservedByEnd(r.t_enter, result)}, Opt{ObservedByEnd(r.t_exit, result)},
                r.provisional_phases, Num{width});
    }
    file_.Close();
  }

 private:
  CsvFile file_;
  double robot_width_m_;
  const Geometry* geometry_ = nullptr;
  const Network* network_ = nullptr;  // on a network of several junctions
};

// legs.csv: one row per robot and managed junction it crossed, its times
// there as robots.csv has them (RunResult::legs).
class LegsCsv final : public RunObserver {
 public:
  explicit LegsCsv(const OutputDirectory& out) : file_(out.File("legs.csv")) {}
  void OnFinish(const std::map<int, RobotRecord>&, const RunResult& result) override {
    file_.Line("robot,junction,lane,t_arrival,t_enter,t_exit,t_coord");
    for (const LegTimes& leg : result.legs)
      file_.Row("{},{},{},{},{},{},{}", leg.robot, CsvText(leg.junction), leg.lane,
                Num{leg.t_arrival}, Opt{ObservedByEnd(leg.t_enter, result)},
                Opt{ObservedByEnd(leg.t_exit, result)}, Opt{leg.t_coord});
    file_.Close();
  }

 private:
  CsvFile file_;
};

// faults.csv: one row per fault, as it happened (docs/design.md §17).
class FaultsCsv final : public RunObserver {
 public:
  FaultsCsv(const OutputDirectory& out, std::shared_ptr<const FaultInjection> faults,
            std::shared_ptr<const FaultCosts> costs)
      : file_(out.File("faults.csv")), faults_(std::move(faults)), costs_(std::move(costs)) {}
  void OnSupervision(double t, const Supervision& s) override {
    for (int id : s.off_plan) off_plan_[id].push_back(t);
  }
  void OnFinish(const std::map<int, RobotRecord>&, const RunResult&) override {
    file_.Line(
        "fault,kind,robot,lane,region,t_begin,t_end,t_known,announced,fraction,origin,t_detected,"
        "robots_delayed,delayed,delay_s,recovery_s,distance_lost_m,throughput_lost,lab_robot");
    for (const FaultRecord& r : faults_->records()) {
      std::string region;
      for (const LaneStretch& s : r.region)
        region += fmt::format("{}{}:{}:{}", region.empty() ? "" : " ", s.lane, Num{s.from_m},
                              Num{s.to_m});
      file_.Row("{},{},{},{},{},{},{},{},{},{},{},{},{},{}", r.fault, to_string(r.kind),
                r.robot ? std::to_string(*r.robot) : "", r.lane ? std::to_string(*r.lane) : "",
                region, Opt{r.begin_s}, Opt{r.end_s}, Opt{r.known_s}, r.announced ? 1 : 0,
                Num{r.fraction}, CsvText(r.origin), Opt{Detected(r)}, Costs(r.fault),
                r.lab_robot ? std::to_string(*r.lab_robot) : "");
    }
    file_.Close();
  }

 private:
  // When the controller first found the fault's robot off its plan, from the
  // fault's begin on (docs/design.md §17.4).
  // What it cost (docs/design.md §17.5): blank where it was not measured.
  std::string Costs(int fault) const {
    const FaultCost* c = costs_ ? costs_->cost(fault) : nullptr;
    if (!c) return ",,,,,";
    std::string ids;
    for (int id : c->delayed) ids += (ids.empty() ? "" : " ") + std::to_string(id);
    return fmt::format("{},{},{},{},{},{}", c->delayed.size(), ids, Num{c->delay_s},
                       Opt{c->recovery_s}, Num{c->distance_lost_m}, Num{c->throughput_lost});
  }
  std::optional<double> Detected(const FaultRecord& r) const {
    if (!r.robot || !r.begin_s) return std::nullopt;
    const auto it = off_plan_.find(*r.robot);
    if (it == off_plan_.end()) return std::nullopt;
    for (double t : it->second)
      if (t >= *r.begin_s - 1e-9 && (!r.end_s || t <= *r.end_s + 1e-9)) return t;
    return std::nullopt;
  }
  CsvFile file_;
  std::shared_ptr<const FaultInjection> faults_;
  std::shared_ptr<const FaultCosts> costs_;
  std::map<int, std::vector<double>> off_plan_;  // robot -> when found off its plan
};

// supervision.csv: what the controller did about robots off their plans and
// closures (docs/design.md §17.4), a row per robot and action; written when it
// did anything or the run has faults, so that a run without either has the
// files it always had.
class SupervisionCsv final : public RunObserver {
 public:
  SupervisionCsv(const OutputDirectory& out, bool has_faults)
      : path_(out.File("supervision.csv")), has_faults_(has_faults) {}
  void OnSupervision(double t, const Supervision& s) override {
    for (const auto& [action, ids] : {std::pair{"off_plan", &s.off_plan},
                                      {"held", &s.held},
                                      {"replanned", &s.replanned},
                                      {"released", &s.released}})
      for (int id : *ids) rows_.push_back({t, id, action});
  }
  void OnFinish(const std::map<int, RobotRecord>&, const RunResult&) override {
    if (rows_.empty() && !has_faults_) return;
    CsvFile file(path_);
    file.Line("t,robot,action");
    for (const Row& r : rows_) file.Row("{},{},{}", Num{r.t}, r.robot, r.action);
    file.Close();
  }

 private:
  struct Row {
    double t;
    int robot;
    const char* action;
  };
  std::filesystem::path path_;
  bool has_faults_;
  std::vector<Row> rows_;
};

// junctions.json, on a network of several junctions (docs/design.md §10.2):
// each junction's lanes as geometry.json has them, in the regions the run
// plans in, and the links, so that a checker can judge every junction and
// the lanes across them.
std::string JunctionsJson(const Network& network, const std::vector<ChainedLink>& links) {
  nlohmann::json out;
  out["junctions"] = nlohmann::json::array();
  for (const SumoIntersection& j : network.junctions) {
    nlohmann::json junction = GeometryToJsonValue(j.geometry);
    junction["id"] = j.junction_id;
    out["junctions"].push_back(std::move(junction));
  }
  out["links"] = nlohmann::json::array();
  for (const ChainedLink& l : links)
    out["links"].push_back({{"lane", l.lane},
                            {"from_junction", l.from_junction},
                            {"from_lane", l.from_path},
                            {"to_junction", l.to_junction},
                            {"to_lane", l.to_path},
                            {"offset", l.offset_m},
                            {"split", l.split_m}});
  return out.dump(2) + '\n';
}

// geometry.json and network.net.xml, at the start; summary.json, at the end.
class JsonFiles final : public RunObserver {
 public:
  explicit JsonFiles(const OutputDirectory& out)
      : geometry_(out.File("geometry.json")),
        network_(out.File("network.net.xml")),
        junctions_(out.File("junctions.json")),
        summary_(out.File("summary.json")) {}
  void OnStart(const RunStart& start) override {
    WriteTextFile(geometry_, GeometryToJson(*start.geometry));
    if (start.network) WriteTextFile(junctions_, JunctionsJson(*start.network, *start.links));
    if (!start.spec->net_file.empty()) {
      std::error_code ec;
      std::filesystem::copy_file(start.spec->net_file, network_,
                                 std::filesystem::copy_options::overwrite_existing, ec);
      if (ec)
        throw std::runtime_error(
            fmt::format("{}: cannot copy the network there: {}", network_.string(), ec.message()));
    }
  }
  void OnFinish(const std::map<int, RobotRecord>&, const RunResult& result) override {
    // Replaced, not thrown on: a lab run's ended_early is an exception's message.
    WriteTextFile(
        summary_,
        result.summary.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + '\n');
  }

 private:
  std::filesystem::path geometry_, network_, junctions_, summary_;
};

// problems.jsonl: the solves that `which` (failed, slow, all) selects.
class ProblemsJsonl final : public RunObserver {
 public:
  ProblemsJsonl(const OutputDirectory& out, std::string which)
      : path_(out.File("problems.jsonl")), out_(path_), which_(std::move(which)) {
    if (!out_) throw std::runtime_error(path_.string() + ": cannot open");
  }
  void OnSolve(const TrajectoryProblem& p, const SolveResult& r) override {
    const bool keep = which_ == "all" || !r.ok() || (which_ == "slow" && r.solve_time_s > 1.0);
    if (keep) out_ << SolveRecordToJson(p, r).dump() << '\n';
  }
  void OnFinish(const std::map<int, RobotRecord>&, const RunResult&) override {
    out_.close();
    if (!out_) throw std::runtime_error(path_.string() + ": write failed");
  }

 private:
  std::filesystem::path path_;
  std::ofstream out_;
  std::string which_;
};

// A line on stderr every 30 s of simulated time.
class ProgressLines final : public RunObserver {
 public:
  void OnStep(const StepSample& s) override {
    if (s.t < next_) return;
    std::cerr << fmt::format("[{:>6.1f} s] {} robots admitted, {} in the RoI\n", s.t,
                             s.robots_admitted, s.robots->size());
    next_ = s.t + 30.0 - 1e-9;
  }

 private:
  double next_ = 0.0;
};

}  // namespace

std::vector<std::unique_ptr<RunObserver>> RunFileOutputs(const OutputDirectory& out,
                                                         const RunSpec& spec,
                                                         FileOutputChoice choice) {
  std::vector<std::unique_ptr<RunObserver>> outputs;
  outputs.push_back(std::make_unique<JsonFiles>(out));
  if (choice.trajectories_csv) outputs.push_back(std::make_unique<TrajectoriesCsv>(out));
  outputs.push_back(std::make_unique<CollisionsCsv>(out));
  outputs.push_back(std::make_unique<PhasesCsv>(out));
  outputs.push_back(std::make_unique<RobotsCsv>(out, spec.robot_width_m));
  outputs.push_back(std::make_unique<LegsCsv>(out));
  if (spec.faults)
    outputs.push_back(std::make_unique<FaultsCsv>(out, spec.faults, spec.fault_costs));
  outputs.push_back(std::make_unique<SupervisionCsv>(out, spec.faults != nullptr));
  if (spec.save_problems != "none")
    outputs.push_back(std::make_unique<ProblemsJsonl>(out, spec.save_problems));
  if (spec.show_progress) outputs.push_back(std::make_unique<ProgressLines>());
  return outputs;
}

}  // namespace intman
