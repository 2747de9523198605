#pragma once
// The lab backend: the paper's lab robots (§VII) as a world of the run loop.
// The robots loop on the lab circuit (network/lab_circuit.hpp); the backend
// sees them through the motion capture (mocap/mocap_tracker.hpp), talks to
// them over the robot link (firmware/link), and drives them itself outside
// the RoI, on the perimeter ring:
//
// - On the ring a robot cruises at ring_speed_mps, keeps ring_gap_m behind
//   any body ahead on its path and can always stop before its next lane's
//   RoI entry. Where an exit spur joins the ring, one robot at a time holds
//   the merge and alone may have its body in it: the one already in it, else
//   one coming out of the RoI there (it follows a plan and should not wait),
//   else the nearest ring robot (UpdateMerges).
// - Ahead of the entry it asks the run loop to enter at a later step, with
//   the speed it will have (EntryRequest; paper §VI: its provisional plan is
//   computed before it gets there); granted, it goes on at that speed and
//   follows its plan from the entry; refused, it stops before the entry and
//   asks again. At most `entry_queue` robots are routed to one entry; the
//   next lane is drawn at random among the others (kRoute tells the robot).
// - In the RoI each crossing is a robot of the run (its own id; lab_visits.csv
//   maps it to the lab robot) and follows its plan: the setpoints carry the
//   next samples of it in the robot's odometry, corrected by the mocap.
// - Safety: a robot whose link is silent for link_timeout_s, whose mocap fix
//   is stale, or whose tracking error exceeds b, is held, and the others
//   treat it as a stopped body: on the ring their rule stops them behind it;
//   in the RoI the robots behind it on its lane, and those of conflicting
//   lanes while it is in the intersection, are held too (HoldAround), and no
//   robot enters the lanes it blocks; the others go on. An e-stop (the
//   flag, or estop_file appearing) sends a latched e-stop to every robot, and
//   the run ends (WorldSample::ended) once the mocap sees them all stopped.
//
// An interrupt or a failure ends the run early (EndEarly; docs/design.md §9.6):
// every robot is sent the stop of Shutdown at once, and the session is
// marked there, so that its replay ends at the same step.
//
// Logs (SetLogDirectory): lab_log.jsonl, every datagram to and from the
// robots (hex), those of the start-up ("stage":"connect") and of the
// shutdown ("stage":"shutdown") included, and every decision (grant,
// refusal, route, fault, e-stop, the early end);
// world_poses.csv, every robot's mocap pose at every step, for the checker;
// lab_visits.csv, which lab robot each crossing was; lab_robots.csv, each lab
// robot's crossings, largest tracking error and fault.
#include <csignal>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <optional>
#include <random>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "lab/lab_config.hpp"
#include "lab/lab_transport.hpp"
#include "mocap/mocap_tracker.hpp"
#include "network/lab_circuit.hpp"
#include "world/backend.hpp"

namespace intman::lab {

// What the crossings' robots are (the run's scenario).
struct LabRobotParams {
  double length_m = 0.1;
  double width_m = 0.097;
  double umin_mps2 = -0.5, umax_mps2 = 0.5;
  double vmax_mps = 0.25;
  std::vector<double> priorities{1.0};
  std::vector<double> priority_probabilities{1.0};
  uint64_t seed = 1;  // priorities and routes
};

// Every robot's place (next_lane, before_entry_m) lies on the circuit, and
// no two robots of `length_m` x `width_m` stand on each other there (their
// footprints, posed on their legs round the ring's corners, overlap); throws
// InputError naming the configuration file, the robot's line and the field.
void CheckPlacement(const LabConfig& config, const LabCircuit& circuit, double length_m,
                    double width_m);

// Whether the footprints (length x width, behind the front, along the
// heading) of two robots whose fronts are posed at `a` and `b` overlap;
// footprints that only touch do not.
bool FootprintsOverlap(const PlanePose& a, const PlanePose& b, double length_m, double width_m);

// The fleet emulator (in lock step, or intman-fleet) streams the network's own
// frame, z up, and carries each rigid body at its robot's centre: the mocap
// table must map no other frame (z_up, yaw_deg, offset_m), and its
// body_to_front_m must be half the robots' length, else the run would find
// no robot where the configuration puts it. Throws InputError naming the
// file and field.
// `whose` robots they are, for the message ("the scenario's").
void CheckEmulatorFits(const LabConfig& config, double length_m, const std::string& whose);

// What the backend's start-up, its connection to every robot, may use.
struct LabStartup {
  double connect_timeout_s = 3.0;
  // Where the logs go from the first datagram on (SetLogDirectory); empty:
  // nowhere yet.
  std::filesystem::path log_dir;
  // Polled while it connects (set by a signal handler); null: never.
  const volatile std::sig_atomic_t* interrupted = nullptr;
};

class LabBackend : public Backend {
 public:
  // `geometry` is the controller's (its zone_entry_offset maps the controller's
  // x to the path's) and outlives the backend; `circuit` the lab circuit of
  // the same network. Connects: every robot must answer a ping and be seen
  // by the mocap at its configured start within `startup.connect_timeout_s`,
  // or a WorldError names it; an interrupt meanwhile throws Interrupted.
  // Either way every robot is sent the stop of Shutdown first.
  LabBackend(const LabConfig& config, const Geometry& geometry,
             std::shared_ptr<const LabCircuit> circuit, const LabRobotParams& params,
             std::unique_ptr<LabTransport> transport, double step_s,
             const LabStartup& startup = {});
  ~LabBackend() override;

  std::string name() const override;
  ClockKind clock() const override { return transport_->clock(); }
  bool reports_world_state() const override { return true; }
  WorldSample Start(const RunClock& clock) override;
  RobotReport Admit(const RobotParams& params, RobotState state,
                    const std::vector<RouteLeg>& route) override;
  WorldSample Step(const PlanTable& plans, double until_s) override;
  void AnswerEntry(int robot, bool granted) override;
  bool StallBody(int body, bool stalled) override;
  // Marks the session's end there and shuts down at once: every robot is
  // stopped even if the marking throws. Bytes of `reason` that are not UTF-8
  // are logged and marked as U+FFFD.
  void EndEarly(const std::string& reason) override;
  void Shutdown() override;

  void SetLogDirectory(const std::filesystem::path& dir);
  // The id of the junction that the circuit surrounds, which the reports carry.
  void SetJunction(std::string junction) { junction_ = std::move(junction); }
  // Set (by a signal handler) to trigger an e-stop.
  void SetEStopFlag(const volatile std::sig_atomic_t* flag) { estop_flag_ = flag; }
  void TriggerEStop() { estop_requested_ = true; }

  // For tests and summaries.
  struct RobotStatus {
    int id = 0;
    int lane = 0, next_lane = 0;
    int visit = 0;  // the run's robot id while it crosses (0: none)
    int crossings = 0;
    bool held = false;
    std::string fault;
    double max_tracking_error_m = 0.0;
    double x = 0.0;                 // measured front on its leg [m]
    bool on_ring = false;           // outside the RoI and not granted an entry
    int held_by = 0;                // held behind or around this held robot
    std::optional<double> t_entry;  // granted an entry it has not reached: when [s]
  };
  std::vector<RobotStatus> robots() const;
  double now_s() const;  // on the run's clock
  std::optional<double> estop_time_s() const { return estop_t_; }
  const LabTransport& transport() const { return *transport_; }

 private:
  enum class Stage { kRing, kRequested, kHolding, kGranted, kInRoi };
  struct Robot;
  void Connect(double timeout_s, const volatile std::sig_atomic_t* interrupted);
  void ConnectOrStop(double timeout_s, const volatile std::sig_atomic_t* interrupted);
  void SendStop();
  void LogDatagram(double t_s, int robot, const std::vector<uint8_t>& d, const char* stage);
  void Receive();
  void UpdateFixes();
  void UpdateOdometry();
  void Advance(double until_s);
  void SendCommands(const PlanTable& plans);
  std::vector<double> CommandProfile(Robot& r, const PlanTable& plans,
                                     const std::vector<double>& times) const;
  double StopPoint(const Robot& r) const;
  double BodiesAhead(const Robot& r) const;
  std::optional<std::pair<double, double>> MergeZone(const Robot& r, int lane) const;
  void UpdateMerges();
  std::vector<RobotReport> Reports() const;
  std::vector<EntryRequest> Requests(double now);
  int ChooseNextLane(const Robot& r);
  void Fault(Robot& r, const std::string& why);
  void HoldAround();
  void Log(const std::string& json_line);
  void LogPoses();
  double RunTime() const;
  double RobotClockMs(const Robot& r, double transport_t) const;
  const Robot* Find(int id) const;
  Robot* FindVisit(int visit);

  LabConfig config_;
  const Geometry& geometry_;
  std::shared_ptr<const LabCircuit> circuit_owner_;
  const LabCircuit& circuit_;
  LabRobotParams params_;
  std::unique_ptr<LabTransport> transport_;
  double step_s_;
  std::vector<std::unique_ptr<Robot>> robots_;
  std::unique_ptr<mocap::MocapTracker> tracker_;
  std::mt19937_64 rng_;
  double origin_ = 0.0;  // transport time of the run's t = 0
  bool started_ = false, shut_down_ = false;
  int next_visit_ = 1;
  std::map<int, int> merge_holder_;  // by exit lane: the lab robot in its merge (0: none)
  std::set<int> blocked_lanes_;      // lanes no robot may enter: a held robot is in the way
  const volatile std::sig_atomic_t* estop_flag_ = nullptr;
  std::string junction_;  // RobotReport::junction
  bool estop_requested_ = false;
  std::optional<double> estop_t_;
  double last_step_t_ = 0.0;  // the run's time at the end of the last step [s]
  std::ofstream log_, poses_, visits_, robots_csv_;
  uint32_t ping_nonce_ = 1;
};

}  // namespace intman::lab
