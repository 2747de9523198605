#pragma once
// The contents of a run directory as the checker reads them (internal).
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

#include "intman_check/checker.hpp"

namespace intman_check::detail {

struct Lane {
  std::string id;
  double approach = 0.0;        // d
  double intersection = 0.0;    // w
  double exit = 0.0;            // e
  std::vector<int> conflicts;   // lane indices
  std::optional<double> width;  // lane = robot width [m], when geometry.json gives it
};

struct Robot {
  std::int64_t id = 0;
  std::string lane_name;
  int lane = -1;  // index into lanes, negative when the geometry has no such lane
  double priority = 1.0;
  double vmax = 0.0;
  double length = 0.0;
  double t_tentative = 0.0;
  double t_arrival = 0.0;
  double v_arrival = 0.0;
  std::optional<double> t_coord, t_enter, t_exit;
  std::optional<double> width;  // body width [m], when robots.csv gives it (else the lane's)
  unsigned line = 0;            // line in robots.csv
  // On a network: this is one leg of the robot, which came into the
  // junction's region from the junction behind (not at its RoI entry).
  bool handed_over = false;
};

struct Row {
  double t = 0.0, x = 0.0, v = 0.0, u = 0.0;
  std::int64_t k = 0;         // step index, filled in by the checker
  std::int64_t robot_id = 0;  // as written
  int robot = -1;             // index into robots, -1 when robots.csv has no such robot
  int lane = -1;              // index into lanes, negative when unknown
  int junction = -1;          // on a network: index into RunData::junction_index's
  bool coordinated = false;
  // Optional columns; NaN where the file has no such column or the field is empty.
  double x_plan = std::numeric_limits<double>::quiet_NaN();  // planned x [m]
  double pos_x = std::numeric_limits<double>::quiet_NaN();   // front bumper centre [m]
  double pos_y = std::numeric_limits<double>::quiet_NaN();   // front bumper centre [m]
  double angle = std::numeric_limits<double>::quiet_NaN();   // navigational heading [deg]
  bool has_pose() const { return !std::isnan(pos_x); }
};

// A row of world_poses.csv: where the world saw one body at one time.
struct WorldPose {
  double t = 0.0;
  std::int64_t body = 0;
  double pos_x = 0.0, pos_y = 0.0, angle = 0.0;  // front, navigational degrees
  double length = 0.0, width = 0.0;
  unsigned line = 0;
};

struct Summary {
  std::optional<double> umin, umax, plan_step, sim_step;
  std::string umin_from = "umin", umax_from = "umax";  // the keys they came from
  std::optional<double> end_time;  // "end_time_s": the last instant the run observed
  // What the run says it recorded, to tell a complete run from a truncated one.
  std::optional<std::int64_t> robots_admitted;  // rows robots.csv must have
  std::optional<std::int64_t> robots_exited;    // robots.csv rows with a t_exit
  std::optional<std::int64_t> robot_steps;      // rows trajectories.csv must have
  std::string backend;                          // "sumo" and "lab" record poses; "" when not given
  // "fault_tolerance" (docs/design.md §12); absent: not enabled.
  bool fault_tolerance_given = false, fault_tolerance_enabled = false;
  std::optional<double> off_plan_tolerance_m, rear_end_margin_m, crossing_margin_s;
};

// One stretch of a closure's region: lane LANE, fronts in (from, to).
struct Stretch {
  std::string lane_name;
  int lane = -1;  // index into lanes
  double from = 0.0, to = 0.0;
};

// A row of faults.csv (docs/design.md §17.3); blank fields are nullopt.
struct Fault {
  std::int64_t id = 0;
  std::string kind;  // stall, lag, closure
  std::optional<std::int64_t> robot;
  std::string lane, region_text, origin;
  std::vector<Stretch> region;
  std::optional<double> t_begin, t_end, t_known, t_detected, fraction;
  bool announced = false;
  unsigned line = 0;
};

struct RunData {
  // On a network (junctions.json): the junctions by name, for the rows'
  // junction column; empty otherwise.
  std::unordered_map<std::string, int> junction_index;
  std::vector<Lane> lanes;
  std::unordered_map<std::string, int> lane_index;
  std::vector<Robot> robots;
  std::unordered_map<std::int64_t, int> robot_index;
  std::vector<Row> rows;
  bool has_x_plan = false;  // trajectories.csv has the column x_plan
  bool has_pose = false;    // ... and the columns pos_x, pos_y, angle
  // Lane names that the geometry lacks get negative indices -2, -3, ...
  std::unordered_map<std::string, int> unknown_lane_index;
  Summary summary;
  std::vector<WorldPose> world_poses;  // in file order (by time)
  bool has_world_poses = false;
  std::vector<Fault> faults;  // faults.csv, in file order
  bool has_faults = false;    // the run directory has faults.csv
};

// One robot's crossing of one junction of a network (legs.csv).
struct Leg {
  std::int64_t robot = 0;
  std::string junction, lane;
  double t_arrival = 0.0;
  std::optional<double> t_enter, t_exit, t_coord;
  unsigned line = 0;
};

// A link of a network (junctions.json): lane `from_lane` of junction `from`
// goes on as lane `to_lane` of `to`; x_to = x_from - offset, and the regions
// meet at x_from = split.
struct Link {
  int from = 0, to = 0;
  std::string from_lane, to_lane;
  double offset = 0.0, split = 0.0;
};

// junctions.json: each junction's lanes (as geometry.json), and the links.
struct NetworkData {
  std::vector<std::string> ids;
  std::vector<RunData> junctions;  // lanes and lane_index only
  std::vector<Link> links;
};

// Each throws InputError naming the file (and line) on missing or malformed input.
void ReadGeometry(const std::filesystem::path& file, RunData& data);
NetworkData ReadJunctions(const std::filesystem::path& file);
std::vector<Leg> ReadLegs(const std::filesystem::path& file);
void ReadSummary(const std::filesystem::path& file, RunData& data);
void ReadRobots(const std::filesystem::path& file, RunData& data);  // after ReadGeometry
int LaneIndex(RunData& data, const std::string& name);              // negative if not in geometry
void ReadTrajectories(const std::filesystem::path& file, RunData& data);  // after ReadRobots
// world_poses.csv: t, robot, pos_x, pos_y, angle, length, width (extra columns ignored).
void ReadWorldPoses(const std::filesystem::path& file, RunData& data);
// faults.csv (after ReadGeometry): columns by header name, extra ones ignored.
void ReadFaults(const std::filesystem::path& file, RunData& data);
// The same from rows held in memory (after ReadRobots).
void TakeTrajectories(const TrajectoryRows& trajectories, RunData& data);

}  // namespace intman_check::detail
