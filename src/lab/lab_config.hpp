#pragma once
// The lab configuration (`intman run --backend lab --lab-config FILE`): which
// robots take part and how to reach them, where the motion capture is, the
// adaptations of paper §VI, the perimeter ring, the safety limits, and, for
// tests without hardware, the fleet emulator to run in lock step instead.
// Defaults are the paper's lab parameters (§VII.A). lab/README.md describes
// every key.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace intman::lab {

struct LabRobotConfig {
  int id = 0;           // robot id on the link (1..255)
  int rigid_body = 0;   // Motive's rigid-body id
  std::string address;  // its XBee: "HOST:PORT" (UDP); unused by the emulator
  // Where the operator put it: on the perimeter ring, its front this far
  // before the RoI entry of the lane it enters first.
  int next_lane = 0;
  double before_entry_m = 0.0;
  int source_line = 0;  // its [[robot]] table's line in the file (0: unknown), for messages
};

struct MocapConfig {
  std::string server = "127.0.0.1";
  int command_port = 1510;
  bool multicast = false;  // false: unicast with keep-alives
  bool z_up = true;        // Motive's up axis (z up; false: y up)
  double yaw_deg = 0.0;    // Motive's frame to the network's, counter-clockwise
  double offset_x_m = 0.0, offset_y_m = 0.0;
  double body_to_front_m = 0.05;  // the rigid body's origin to the robot's front
};

// The fleet emulator in lock step (src/fleet): the run's world then is the
// emulated lab, stepped by the run, and the network is not used.
struct EmulatorConfig {
  // Its link and mocap noise streams; unset: the run's seed (--seed), so that
  // repeated runs of one configuration differ by their seed alone.
  std::optional<uint64_t> seed;
  double delay_s = 0.005;  // each way
  double jitter_s = 0.0;   // uniform on top
  double loss = 0.0;       // per datagram, each way
  double duplication = 0.0;
  double mocap_noise_m = 0.001;  // standard deviation per coordinate
  double motor_lag_s = 0.05;
  double saturation_mps = 0.4;
  double step_s = 0.01;  // the robots' control period, in [kMinEmulatorStep_s, kMaxEmulatorStep_s]
  // Fault injection: from cut_at_s on, every datagram to and from robot
  // cut_robot is lost (0: none).
  int cut_robot = 0;
  double cut_at_s = 0.0;
};

struct LabConfig {
  std::string source_path;  // for messages
  // The file's settings as JSON (comments and layout aside): what a recorded
  // session was run with (lab/lab_session.hpp).
  std::string settings_json;
  // §VI and §VII.A.
  double tracking_error_bound_m = 0.075;  // b: the controller plans with L + 2b
  double vmax_mps = 0.25;
  double coordination_period_s = 3.0;  // T_c
  double horizon_s = 20.0;             // T_h
  // Pre-computation (§VI): a provisional trajectory is computed
  // provisional_s + link_delay_s before its robot enters; the k-th
  // coordinated phase at kT_c - max_provisional_robots * coordinated_per_robot_s
  // - link_delay_s, from predicted states.
  double provisional_s = 0.1;            // Δ_p
  double coordinated_per_robot_s = 0.2;  // Δ_c
  int max_provisional_robots = 4;        // N_p
  double link_delay_s = 0.0;             // δ (merged into b when small, as the paper does)
  // The perimeter ring.
  double ring_spur_m = 0.55;  // from the farthest lane end out to the ring (3 robots queue on it)
  double ring_speed_mps = 0.25;  // cruise speed outside the RoI
  double ring_brake_mps2 = 0.5;  // the ring's speed rule plans with this deceleration
  double ring_gap_m = 0.15;  // kept between a robot's front and the next body, round corners too
  // Snapshot experiments (paper §VII.B): after this many crossings a robot
  // parks before its next entry (0: it loops for as long as the run lasts).
  int crossings_per_robot = 0;
  int entry_queue = 3;  // robots routed to one lane's entry at a time (fits on the spur)
  // Safety.
  double link_timeout_s = 0.3;       // no state from a robot for this long: it has lost its link
  double mocap_stale_s = 0.1;        // no good fix for this long
  double setpoint_horizon_s = 0.35;  // the samples each setpoints message carries
  std::string estop_file;            // e-stop when this file appears (besides SIGUSR1)
  MocapConfig mocap;
  std::vector<LabRobotConfig> robots;
  std::optional<EmulatorConfig> emulator;
};

// The emulator's control period: at least a tick of the robots' millisecond
// clock, at most their state period (each step's state reaches the PC).
inline constexpr double kMinEmulatorStep_s = 0.001;
inline constexpr double kMaxEmulatorStep_s = 0.05;
// The robots report their state every this often (firmware/sketch): a link
// timeout no longer than it holds every robot at once.
inline constexpr double kStatePeriod_s = 0.05;

// Reads and validates a lab configuration file; throws InputError
// "FILE:LINE: field: problem".
LabConfig LoadLabConfig(const std::string& path);

// "HOST:PORT" with an IPv4 host and a port in 1..65535, or nullopt.
struct Ipv4Endpoint {
  std::string host;
  int port = 0;
};
std::optional<Ipv4Endpoint> ParseIpv4Endpoint(const std::string& text);
bool IsIpv4Address(const std::string& text);

// "FILE:LINE" of a robot's table (or "FILE"), for messages.
std::string RobotSource(const LabConfig& config, const LabRobotConfig& robot);

}  // namespace intman::lab
