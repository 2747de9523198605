#include "records.hpp"

#include <fmt/format.h>

#include <charconv>
#include <cmath>
#include <limits>
#include <optional>
#include <stdexcept>

#include "run/run_outputs.hpp"

namespace intman::python {
namespace {

constexpr double kBlank = std::numeric_limits<double>::quiet_NaN();

double Parsed(const char* begin, const char* end) {
  double value = 0.0;
  std::from_chars(begin, end, value);
  return value;
}

// The columns of each file, in its order (run/run_outputs.cpp).
Table RobotsTable() {
  return Table::Of({"robot:i", "lane:i", "priority:f", "vmax:f", "length:f", "t_tentative:f",
                    "t_arrival:f", "v_arrival:f", "t_coord:f", "t_enter:f", "t_exit:f",
                    "provisional_phases:i", "width:f"});
}

Table TrajectoriesTable(bool world_state) {
  std::vector<std::string> specs = {"t:f", "robot:i", "lane:i", "x:f", "v:f", "u:f", "phase:s"};
  if (world_state)
    for (const char* name : {"x_plan:f", "v_plan:f", "pos_x:f", "pos_y:f", "angle:f"})
      specs.emplace_back(name);
  return Table::Of(specs);
}

// A value of trajectories.csv as read back (run_outputs.hpp), blank: NaN.
double TrajectoryValue(std::optional<double> v) { return v ? TrajectoryNumberAsRead(*v) : kBlank; }
double Optional(const std::optional<double>& v) { return v ? AsWritten(*v) : kBlank; }

// Appends one row; `values` in the table's column order.
class RowWriter {
 public:
  explicit RowWriter(Table& table) : table_(table) {}
  RowWriter& Integer(int64_t v) {
    Next(ColumnKind::kInteger).integers.push_back(v);
    return *this;
  }
  RowWriter& Number(double v) {
    Next(ColumnKind::kNumber).numbers.push_back(v);
    return *this;
  }
  RowWriter& Text(std::string v) {
    Next(ColumnKind::kText).texts.push_back(std::move(v));
    return *this;
  }

 private:
  Column& Next(ColumnKind kind) {
    Column& c = table_.columns.at(index_++);
    if (c.kind != kind) throw std::logic_error("records: column " + c.name + " of another kind");
    return c;
  }
  Table& table_;
  size_t index_ = 0;
};

}  // namespace

size_t Column::size() const {
  switch (kind) {
    case ColumnKind::kInteger:
      return integers.size();
    case ColumnKind::kNumber:
      return numbers.size();
    case ColumnKind::kText:
      return texts.size();
  }
  return 0;
}

Table Table::Of(const std::vector<std::string>& specs) {
  Table t;
  for (const std::string& spec : specs) {
    Column c;
    c.name = spec.substr(0, spec.size() - 2);
    const char kind = spec.back();
    c.kind = kind == 'i'   ? ColumnKind::kInteger
             : kind == 's' ? ColumnKind::kText
                           : ColumnKind::kNumber;
    t.columns.push_back(std::move(c));
  }
  return t;
}

double AsWritten(double v) {
  char buf[32];
  const auto r =
      std::to_chars(buf, buf + sizeof buf, v == 0.0 ? 0.0 : v, std::chars_format::general, 12);
  return Parsed(buf, r.ptr);
}

double AsWrittenFixed9(double v) {
  char buf[64];
  const auto end = fmt::format_to_n(buf, sizeof buf, "{:.9f}", v);
  return Parsed(buf, end.out);
}

void RunRecords::OnStart(const RunStart& start) {
  geometry_ = start.geometry;
  robot_width_m_ = start.spec->robot_width_m;
  world_state_ = start.world_state;
  has_plans_ = start.has_plans;
  robots = RobotsTable();
  legs = Table::Of(
      {"robot:i", "junction:s", "lane:i", "t_arrival:f", "t_enter:f", "t_exit:f", "t_coord:f"});
  trajectories = TrajectoriesTable(world_state_);
  phases = Table::Of({"k:i", "t:f", "n_provisional:i", "n_scheduled:i", "n_deferred:i",
                      "precedence_s:f", "solve_s:f", "objective_m:f", "upper_bound_m:f"});
  collisions = Table::Of({"t:f", "robot:i", "other:i", "type:s", "lane:s"});
}

void RunRecords::OnCoordination(double t, const CoordinationStats& s) {
  RowWriter(phases)
      .Integer(s.k)
      .Number(AsWritten(t))
      .Integer(s.n_provisional)
      .Integer(s.n_scheduled)
      .Integer(s.n_deferred)
      .Number(AsWrittenFixed9(s.precedence_s))
      .Number(AsWrittenFixed9(s.solve_s))
      .Number(AsWritten(s.objective))
      .Number(Optional(s.upper_bound));
}

void RunRecords::OnStep(const StepSample& s) {
  for (const StepRobot& robot : *s.robots) {
    const RobotReport& o = *robot.report;
    const RobotRecord& r = *robot.record;
    // As trajectories.csv: a phase computed ahead (the lab) begins at its t_coord.
    const bool coordinated =
        r.phase == Phase::kCoordinated && (!r.t_coord || s.t >= *r.t_coord - 1e-9);
    RowWriter row(trajectories);
    row.Number(TrajectoryValue(s.t))
        .Integer(o.id)
        .Integer(o.lane)
        .Number(TrajectoryValue(o.state.x))
        .Number(TrajectoryValue(o.state.v))
        .Number(TrajectoryValue(robot.u))
        .Text(coordinated ? "coordinated" : "provisional");
    if (!world_state_) continue;
    const auto plan = [&](double v) { return has_plans_ ? std::optional(v) : std::nullopt; };
    const auto pose = [&](double v) { return o.pose ? std::optional(v) : std::nullopt; };
    const PlanePose p = o.pose.value_or(PlanePose{});
    row.Number(TrajectoryValue(plan(robot.planned.x)))
        .Number(TrajectoryValue(plan(robot.planned.v)))
        .Number(TrajectoryValue(pose(p.x_m)))
        .Number(TrajectoryValue(pose(p.y_m)))
        .Number(TrajectoryValue(pose(p.heading_deg)));
  }
}

void RunRecords::OnCollision(const WorldCollision& c) {
  RowWriter(collisions)
      .Number(AsWritten(c.t))
      .Integer(c.robot)
      .Integer(c.other)
      .Text(c.type)
      .Text(c.lane);
}

void RunRecords::OnFinish(const std::map<int, RobotRecord>& records, const RunResult& result) {
  // Observed event times only, as robots.csv.
  const auto observed = [&](const std::optional<double>& t) {
    return t && *t <= result.end_time_s ? t : std::nullopt;
  };
  for (const auto& [id, r] : records) {
    const double width =
        robot_width_m_ > 0 ? robot_width_m_ : geometry_->lane(r.params.lane).width_m;
    RowWriter(robots)
        .Integer(id)
        .Integer(r.params.lane)
        .Number(AsWritten(r.params.priority))
        .Number(AsWritten(r.params.vmax_mps))
        .Number(AsWritten(r.params.length_m))
        .Number(AsWritten(r.t_tentative))
        .Number(AsWritten(r.t_arrival))
        .Number(AsWritten(r.arrival_state.v))
        .Number(Optional(r.t_coord))
        .Number(Optional(observed(r.t_enter)))
        .Number(Optional(observed(r.t_exit)))
        .Integer(r.provisional_phases)
        .Number(AsWritten(width));
    // As legs.csv of a run on one junction: one leg per robot; the junction id unquoted.
    RowWriter(legs)
        .Integer(id)
        .Text(r.junction)
        .Integer(r.params.lane)
        .Number(AsWritten(r.t_arrival))
        .Number(Optional(observed(r.t_enter)))
        .Number(Optional(observed(r.t_exit)))
        .Number(Optional(r.t_coord));
  }
}

}  // namespace intman::python
