#include "compare/stream_check.hpp"

#include <fmt/format.h>

#include "run/run_outputs.hpp"

namespace intman {

void TrajectoryRowsObserver::OnStart(const RunStart& start) {
  // The columns of TrajectoriesCsv's header.
  rows_.has_x_plan = start.world_state;
  rows_.has_pose = start.world_state;
  has_plans_ = start.has_plans;
  network_ = start.network != nullptr;
  rows_.rows.clear();
}

void TrajectoryRowsObserver::OnStep(const StepSample& s) {
  const double t = TrajectoryNumberAsRead(s.t);
  for (const StepRobot& robot : *s.robots) {
    const RobotReport& o = *robot.report;
    intman_check::TrajectoryRow& row = rows_.rows.emplace_back();
    row.t = t;
    row.robot = o.id;
    row.lane = fmt::format_int(o.lane).str();
    row.x = TrajectoryNumberAsRead(o.state.x);
    row.v = TrajectoryNumberAsRead(o.state.v);
    row.u = TrajectoryNumberAsRead(robot.u);
    row.coordinated = robot.record->phase == Phase::kCoordinated;
    if (network_) row.junction = o.junction;
    if (rows_.has_x_plan && has_plans_) row.x_plan = TrajectoryNumberAsRead(robot.planned.x);
    if (rows_.has_pose && o.pose) {
      row.pos_x = TrajectoryNumberAsRead(o.pose->x_m);
      row.pos_y = TrajectoryNumberAsRead(o.pose->y_m);
      row.angle = TrajectoryNumberAsRead(o.pose->heading_deg);
    }
  }
}

}  // namespace intman
