#include "lab/lab_backend.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include <nlohmann/json.hpp>

#include "link_protocol.h"
#include "network/swept_area.hpp"
#include "util/hex.hpp"
#include "util/input_error.hpp"
#include "util/interrupt.hpp"
#include "util/valid_utf8.hpp"

namespace intman::lab {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kMinCruise = 0.05;  // slower than this [m/s], a robot asks to enter stopped
constexpr double kAtEntry = 0.005;   // a stopped robot this close to the entry asks [m]
constexpr double kOnPath = 0.08;     // a body this close to a path is on it [m]
constexpr double kLookAhead = 1.5;   // the ring rule looks this far along a path [m]
constexpr double kMergeWatch = 0.6;  // robots this close to their RoI end are about to merge [m]
constexpr double kPingPeriod = 1.0;  // [s]
constexpr double kZoneHysteresis = 0.02;  // a robot this far into a merge zone is in it [m]
constexpr int kSamples = intman_link::kMaxSetpoints;

void Append(std::vector<uint8_t>& datagram, const intman_link::Message& m) {
  uint8_t frame[intman_link::kMaxFrameSize];
  const size_t n = intman_link::Encode(m, frame, sizeof(frame));
  datagram.insert(datagram.end(), frame, frame + n);
}

}  // namespace

struct LabBackend::Robot {
  LabRobotConfig cfg;
  int lane = 0, next_lane = 0;  // the current leg
  double leg_base = 0.0;        // circuit coordinate X at the leg's RoI entry
  double x = 0.0;               // measured front on the leg (path coordinate)
  bool seen = false;
  double last_fix_t = -kInf;            // transport time
  std::optional<PlanePose> mocap_pose;  // the body as the mocap saw it last (front, heading)
  double v_cmd = 0.0;                   // the speed commanded for now
  Stage stage = Stage::kRing;
  RobotParams crossing;  // id 0: none reserved
  double t_entry = 0.0, v_entry = 0.0;
  // The link.
  double last_heard = -kInf;  // transport time of the last message from it
  uint8_t flags = 0;
  bool have_odometry = false;
  double odometry_offset = 0.0;  // its odometry s minus the circuit coordinate X [m]
  bool have_clock = false;
  double clock_offset_ms = 0.0;  // its clock minus ours [ms]
  double best_round_trip_s = kInf;
  intman_link::State state{};  // the last it reported
  bool state_new = false;      // not yet used for the odometry offset
  double last_ping = -kInf;
  uint16_t sequence = 0;
  // Safety.
  bool held = false;
  bool stalled = false;        // a stall fault on the ring (StallBody): brakes, then stands
  double stall_x = 0.0;        // ... at this x of its leg
  bool stall_settled = false;  // at rest, stall_x where it stopped
  std::string fault;           // why it is held; empty when held because of another
  int held_by = 0;             // the held robot it is held behind or around
  double v_at_hold = 0.0;
  int crossings = 0;
  double max_tracking_error_m = 0.0;
  double still_since = -kInf;  // e-stop: when it last moved
  double still_x = 0.0;

  const LanePathShape& leg(const LabCircuit& c) const { return c.Leg(lane, next_lane); }
  double to_entry(const LabCircuit& c) const { return c.LegEnd(lane, next_lane) - x; }
  double X(const LabCircuit& c, double leg_x) const { return leg_base + leg_x - c.RoiStart(lane); }
};

LabBackend::LabBackend(const LabConfig& config, const Geometry& geometry,
                       std::shared_ptr<const LabCircuit> circuit, const LabRobotParams& params,
                       std::unique_ptr<LabTransport> transport, double step_s,
                       const LabStartup& startup)
    : config_(config),
      geometry_(geometry),
      circuit_owner_(std::move(circuit)),
      circuit_(*circuit_owner_),
      params_(params),
      transport_(std::move(transport)),
      step_s_(step_s),
      rng_(params.seed) {
  std::vector<mocap::TrackedRobot> tracked;
  const auto lanes = circuit_.lanes();
  CheckPlacement(config_, circuit_, params_.length_m, params_.width_m);
  for (const LabRobotConfig& rc : config_.robots) {
    auto r = std::make_unique<Robot>();
    r->cfg = rc;
    const LabCircuit::RingPlace place = circuit_.BeforeEntry(rc.next_lane, rc.before_entry_m);
    r->lane = place.lane;
    r->next_lane = rc.next_lane;
    r->x = place.x;
    tracked.push_back({rc.id, rc.rigid_body, &r->leg(circuit_), config_.mocap.body_to_front_m});
    robots_.push_back(std::move(r));
  }
  mocap::TrackerSettings ts;
  ts.stale_after_s = config_.mocap_stale_s;
  mocap::MotiveToNetwork frame;
  frame.z_up = config_.mocap.z_up;
  frame.yaw_deg = config_.mocap.yaw_deg;
  frame.offset = {config_.mocap.offset_x_m, config_.mocap.offset_y_m};
  tracker_ = std::make_unique<mocap::MocapTracker>(tracked, ts, frame);
  for (int k : lanes) merge_holder_[k] = 0;
  if (!startup.log_dir.empty()) SetLogDirectory(startup.log_dir);
  ConnectOrStop(startup.connect_timeout_s, startup.interrupted);
}

// A start-up that does not finish (an interrupt, a robot that does not
// answer) stops every robot before it throws: those that answered have
// heard from the run.
void LabBackend::ConnectOrStop(double timeout_s, const volatile std::sig_atomic_t* interrupted) {
  try {
    Connect(timeout_s, interrupted);
  } catch (...) {
    try {
      SendStop();
      log_.flush();
    } catch (...) {  // NOLINT(bugprone-empty-catch): the start-up's error is the one to report
    }
    throw;
  }
}

void CheckPlacement(const LabConfig& config, const LabCircuit& circuit, double length_m,
                    double width_m) {
  const auto lanes = circuit.lanes();
  std::vector<PlanePose> fronts;
  for (const LabRobotConfig& rc : config.robots) {
    const std::string where = RobotSource(config, rc);
    if (std::find(lanes.begin(), lanes.end(), rc.next_lane) == lanes.end())
      ThrowInputError(where, fmt::format("robot {}: next_lane: the network has no lane {}", rc.id,
                                         rc.next_lane));
    LabCircuit::RingPlace place;
    try {
      place = circuit.BeforeEntry(rc.next_lane, rc.before_entry_m);
    } catch (const std::invalid_argument& e) {
      ThrowInputError(where, fmt::format("robot {}: before_entry_m: {}", rc.id, e.what()));
    }
    fronts.push_back(circuit.Leg(place.lane, rc.next_lane).PoseAt(place.x, length_m));
  }
  // Every pair, not only neighbours on one leg: legs share the spurs, and a
  // place on one side of a ring corner may reach round it.
  for (size_t j = 0; j < fronts.size(); ++j)
    for (size_t i = 0; i < j; ++i) {
      if (!FootprintsOverlap(fronts[i], fronts[j], length_m, width_m)) continue;
      const LabRobotConfig& a = config.robots[i];
      const LabRobotConfig& b = config.robots[j];
      ThrowInputError(
          RobotSource(config, b),
          fmt::format("robot {}: before_entry_m: {} m before the entry of lane {} puts it on robot "
                      "{} ({} m before the entry of lane {}): {} m x {} m robots overlap there",
                      b.id, b.before_entry_m, b.next_lane, a.id, a.before_entry_m, a.next_lane,
                      length_m, width_m));
    }
}

bool FootprintsOverlap(const PlanePose& a, const PlanePose& b, double length_m, double width_m) {
  const auto area = [&](const PlanePose& p) {
    const double h = p.heading_deg * std::numbers::pi / 180.0;
    const Point2 front{p.x_m, p.y_m};
    const Point2 rear{p.x_m - length_m * std::sin(h), p.y_m - length_m * std::cos(h)};
    SweptArea s;
    s.AddPiece({rear, front}, 0.5 * width_m);
    return s;
  };
  return area(a).Overlaps(area(b), 1e-9);
}

void CheckEmulatorFits(const LabConfig& config, double length_m, const std::string& whose) {
  const MocapConfig& m = config.mocap;
  const auto fail = [&](const std::string& message) {
    ThrowInputError(config.source_path, "mocap." + message);
  };
  constexpr const char* kFrame = "the fleet emulator streams the network's frame";
  if (!m.z_up) fail(fmt::format("z_up: false, but {}, z up", kFrame));
  if (m.yaw_deg != 0.0) fail(fmt::format("yaw_deg: {}, but {} (0)", m.yaw_deg, kFrame));
  if (m.offset_x_m != 0.0 || m.offset_y_m != 0.0)
    fail(fmt::format("offset_m: [{}, {}], but {} ([0, 0])", m.offset_x_m, m.offset_y_m, kFrame));
  const double centre = 0.5 * length_m;
  if (std::abs(m.body_to_front_m - centre) > 1e-9)
    fail(
        fmt::format("body_to_front_m: {} m, but the fleet emulator carries each rigid body at its "
                    "robot's centre, {} m behind the front of {} {} m robots (body_to_front_m = {} "
                    "would find them)",
                    m.body_to_front_m, centre, whose, length_m, centre));
}

LabBackend::~LabBackend() {
  try {
    Shutdown();
  } catch (...) {  // NOLINT(bugprone-empty-catch): nothing to report to from a destructor
  }
}

std::string LabBackend::name() const { return "lab (" + transport_->name() + ")"; }

double LabBackend::RunTime() const { return transport_->Now() - origin_; }
double LabBackend::now_s() const { return RunTime(); }

double LabBackend::RobotClockMs(const Robot& r, double transport_t) const {
  return transport_t * 1000.0 + r.clock_offset_ms;
}

const LabBackend::Robot* LabBackend::Find(int id) const {
  for (const auto& r : robots_)
    if (r->cfg.id == id) return r.get();
  return nullptr;
}

LabBackend::Robot* LabBackend::FindVisit(int visit) {
  for (auto& r : robots_)
    if (r->crossing.id == visit) return r.get();
  return nullptr;
}

void LabBackend::Log(const std::string& line) {
  if (log_.is_open()) log_ << line << '\n';
}

// A datagram sent at `t_s`; `stage` (connect, shutdown) where it is not the run's.
void LabBackend::LogDatagram(double t_s, int robot, const std::vector<uint8_t>& d,
                             const char* stage) {
  if (!log_.is_open()) return;
  Log(stage ? fmt::format(R"({{"t":{:.4f},"to":{},"hex":"{}","stage":"{}"}})", t_s, robot, ToHex(d),
                          stage)
            : fmt::format(R"({{"t":{:.4f},"to":{},"hex":"{}"}})", t_s, robot, ToHex(d)));
}

void LabBackend::SetLogDirectory(const std::filesystem::path& dir) {
  log_.open(dir / "lab_log.jsonl");
  poses_.open(dir / "world_poses.csv");
  visits_.open(dir / "lab_visits.csv");
  robots_csv_.open(dir / "lab_robots.csv");
  if (!log_ || !poses_ || !visits_ || !robots_csv_)
    throw std::runtime_error(fmt::format("{}: cannot write the lab logs", dir.string()));
  poses_ << "t,robot,pos_x,pos_y,angle,length,width,lane,x,held\n";
  visits_ << "robot,lab_robot,rigid_body,lane,t_entry,v_entry\n";
  robots_csv_ << "lab_robot,rigid_body,crossings,max_tracking_error_m,held,fault\n";
}

// Every robot must answer a ping (its clock), report its state (its
// odometry) and be seen by the mocap where the configuration puts it.
void LabBackend::Connect(double timeout_s, const volatile std::sig_atomic_t* interrupted) {
  const double t0 = transport_->Now();
  const double deadline = t0 + timeout_s;
  for (;;) {
    ThrowIfInterrupted(interrupted);
    bool all = true;
    for (auto& rp : robots_) {
      Robot& r = *rp;
      const bool ready = r.have_clock && r.have_odometry && r.seen;
      all = all && ready;
      if (ready) continue;
      const double now = transport_->Now();
      if (now - r.last_ping >= 0.1) {
        std::vector<uint8_t> d;
        intman_link::Message m{};
        m.type = intman_link::kPing;
        m.robot = static_cast<uint8_t>(r.cfg.id);
        m.sequence = r.sequence++;
        m.ping.nonce = ping_nonce_++;
        m.ping.t_host_ms = static_cast<uint32_t>(std::llround(now * 1000.0));
        Append(d, m);
        intman_link::Message hb{};
        hb.type = intman_link::kHeartbeat;
        hb.robot = m.robot;
        hb.sequence = r.sequence++;
        hb.heartbeat.mode = intman_link::kHold;
        Append(d, hb);
        // Before the run's t = 0: the transport's own clock.
        LogDatagram(now, r.cfg.id, d, "connect");
        transport_->SendToRobot(r.cfg.id, d);
        r.last_ping = now;
      }
    }
    if (all) break;
    if (transport_->Now() >= deadline) {
      for (const auto& r : robots_) {
        if (!r->have_clock || r->last_heard == -kInf)
          throw WorldError(
              fmt::format("lab: robot {} does not answer on its link ({}) within {} s", r->cfg.id,
                          r->cfg.address.empty() ? "emulator" : r->cfg.address, timeout_s));
        if (!r->seen)
          throw WorldError(fmt::format(
              "lab: robot {}: the mocap does not see rigid body {} on its path, {} m before "
              "the entry of lane {}, within {} s",
              r->cfg.id, r->cfg.rigid_body, r->cfg.before_entry_m, r->cfg.next_lane, timeout_s));
        if (!r->have_odometry)
          throw WorldError(fmt::format("lab: robot {} reports no state on its link within {} s",
                                       r->cfg.id, timeout_s));
      }
    }
    transport_->AdvanceTo(transport_->Now() + step_s_);
    Receive();
    UpdateFixes();
    UpdateOdometry();
  }
  // The circuit coordinate starts at each robot's leg; its odometry offset
  // comes from the state it reported and where the mocap saw it.
  for (auto& rp : robots_) {
    Robot& r = *rp;
    const double expected = circuit_.BeforeEntry(r.cfg.next_lane, r.cfg.before_entry_m).x;
    if (std::abs(r.x - expected) > 0.05)
      throw WorldError(fmt::format(
          "lab: robot {} is {:.3f} m from where the configuration puts it ({} m before the entry "
          "of lane {})",
          r.cfg.id, r.x - expected, r.cfg.before_entry_m, r.cfg.next_lane));
  }
}

void LabBackend::Receive() {
  const double now = transport_->Now();
  for (const LinkDatagram& d : transport_->ReceiveFromRobots()) {
    Robot* r = nullptr;
    for (auto& rp : robots_)
      if (rp->cfg.id == d.robot) r = rp.get();
    if (log_.is_open())
      Log(fmt::format(R"({{"t":{:.4f},"from":{},"hex":"{}"{}}})", now - origin_, d.robot,
                      ToHex(d.bytes), started_ ? "" : R"(,"stage":"connect")"));
    if (!r) continue;
    intman_link::FrameReader reader;
    for (uint8_t byte : d.bytes) {
      if (!reader.Push(byte) || reader.overflowed() || reader.size() == 0) continue;
      intman_link::Message m;
      if (intman_link::Decode(reader.frame(), reader.size(), &m) != intman_link::kOk ||
          m.robot != r->cfg.id)
        continue;
      if (m.type == intman_link::kPong) {
        const double sent = m.pong.t_host_ms / 1000.0;
        const double round_trip = now - sent;
        if (round_trip >= 0 && round_trip <= r->best_round_trip_s) {
          r->best_round_trip_s = round_trip;
          r->clock_offset_ms = m.pong.t_robot_ms - 1000.0 * (sent + now) / 2.0;
          r->have_clock = true;
        }
        r->last_heard = now;
      } else if (m.type == intman_link::kState) {
        r->last_heard = now;
        r->flags = m.state.flags;
        r->state = m.state;
        r->state_new = true;
      }
    }
  }
}

// Its odometry when it reported, carried at its speed to the time of its
// last mocap fix, against that fix: the offset between the robot's s and the
// circuit coordinate.
void LabBackend::UpdateOdometry() {
  const double now = transport_->Now();
  for (auto& rp : robots_) {
    Robot& r = *rp;
    if (!r.state_new || !r.have_clock || !r.seen || now - r.last_fix_t > config_.mocap_stale_s)
      continue;
    r.state_new = false;
    const double age_s = (RobotClockMs(r, r.last_fix_t) - r.state.t_ms) / 1000.0;
    const double s_now = r.state.s_um * 1e-6 + r.state.v_mmps * 1e-3 * age_s;
    const double offset = s_now - r.X(circuit_, r.x);
    if (!r.have_odometry) {
      r.odometry_offset = offset;
      r.have_odometry = true;
    } else {
      r.odometry_offset += 0.05 * (offset - r.odometry_offset);
    }
  }
}

void LabBackend::UpdateFixes() {
  const mocap::MotiveToNetwork frame_map{config_.mocap.z_up,
                                         config_.mocap.yaw_deg,
                                         {config_.mocap.offset_x_m, config_.mocap.offset_y_m}};
  for (const natnet::FrameOfData& f : transport_->ReceiveFrames()) {
    const double now = transport_->Now();
    const auto fixes = tracker_->Update(f, now);
    for (size_t i = 0; i < fixes.size(); ++i) {
      Robot& r = *robots_[i];
      if (fixes[i].status != mocap::FixStatus::kGood) continue;
      r.x = fixes[i].x_m;
      r.seen = true;
      r.last_fix_t = now;
      for (const natnet::RigidBody& b : f.rigid_bodies) {
        if (b.id != r.cfg.rigid_body) continue;
        const Point2 c = frame_map.Map(b.position);
        const double h = frame_map.Heading(b.orientation);
        const double to_front = config_.mocap.body_to_front_m;
        r.mocap_pose = PlanePose{c.x + to_front * std::cos(h), c.y + to_front * std::sin(h),
                                 std::fmod(90.0 - h * 180.0 / std::numbers::pi + 720.0, 360.0)};
      }
    }
  }
}

WorldSample LabBackend::Start(const RunClock& clock) {
  // The run's t = 0 is now on the transport's clock, in either kind: the
  // backend's times then come from the transport alone, so that a replay
  // (lab_session.hpp) gives them back exactly. The run clock started a few
  // microseconds before; in steady mode the run's lateness includes them.
  origin_ = transport_->Now();
  started_ = true;
  WorldSample s;
  s.t_s = clock.kind() == ClockKind::kSimulated ? 0.0 : RunTime();
  UpdateMerges();
  s.entry_requests = Requests(0.0);
  LogPoses();
  s.ended_early = transport_->EndedEarly();
  return s;
}

RobotReport LabBackend::Admit(const RobotParams&, RobotState, const std::vector<RouteLeg>&) {
  throw std::logic_error("lab: robots enter on their own (EntryRequest), not through Admit");
}

int LabBackend::ChooseNextLane(const Robot& r) {
  // A robot done with its crossings parks before its next entry: behind
  // every robot that still has to cross there, or it would block them.
  const bool done = config_.crossings_per_robot > 0 && r.crossings >= config_.crossings_per_robot;
  std::vector<int> open;
  for (int m : circuit_.lanes()) {
    int routed = 0;
    bool behind_all = true;
    for (const auto& o : robots_) {
      if (o.get() == &r || o->next_lane != m) continue;
      ++routed;
      const bool pending = o->crossings < config_.crossings_per_robot;
      if (done && pending && o->stage != Stage::kInRoi &&
          o->to_entry(circuit_) + config_.ring_gap_m + params_.length_m >=
              circuit_.LegEnd(r.lane, m) - r.x)
        behind_all = false;
    }
    if (routed < config_.entry_queue && behind_all && !blocked_lanes_.count(m)) open.push_back(m);
  }
  if (open.empty()) return r.lane;
  std::uniform_int_distribution<size_t> pick(0, open.size() - 1);
  return open[pick(rng_)];
}

// How far along its leg a robot outside the RoI may go and still stop
// (path coordinate): before its entry, before the body ahead on its path,
// before a merge that a robot coming out of the RoI is about to take.
double LabBackend::StopPoint(const Robot& r) const {
  double s = std::min(circuit_.LegEnd(r.lane, r.next_lane), BodiesAhead(r));
  // Merges ahead that it does not hold: it stops before their zone.
  for (int k : circuit_.lanes()) {
    const auto zone = MergeZone(r, k);
    if (!zone || merge_holder_.at(k) == r.cfg.id) continue;
    if (zone->first - r.x < kLookAhead) s = std::min(s, zone->first);
  }
  return s;
}

// How far along its leg a robot may go before the body ahead of it on its
// path (+inf: none within the look-ahead).
double LabBackend::BodiesAhead(const Robot& r) const {
  double s = kInf;
  const LanePathShape& leg = r.leg(circuit_);
  for (const auto& op : robots_) {
    const Robot& o = *op;
    if (&o == &r || !o.seen) continue;
    const PlanePose front = o.leg(circuit_).PoseAt(o.x, params_.length_m);
    const double h = front.heading_deg * std::numbers::pi / 180.0;
    const Point2 centre{front.x_m - 0.5 * params_.length_m * std::sin(h),
                        front.y_m - 0.5 * params_.length_m * std::cos(h)};
    LanePathShape::Projection p = leg.Project(centre);
    // A leg back to its own lane ends where it began: a body at that entry
    // projects onto the leg's start, behind the robot, yet stands ahead.
    if (r.next_lane == r.lane && p.x < r.x - 0.01)
      p.x += circuit_.LegEnd(r.lane, r.next_lane) - circuit_.RoiStart(r.lane);
    if (p.distance_m < kOnPath && p.x > r.x - 0.01 && p.x - r.x < kLookAhead)
      s = std::min(s, p.x - 0.5 * params_.length_m - config_.ring_gap_m);
  }
  return s;
}

// Where the merge of lane k's exit onto the ring lies on a robot's leg: the
// zone [first, second] of front positions in which its body is within
// ring_gap_m of a body at the merge, or nothing when its leg does not pass
// there or it has cleared it.
std::optional<std::pair<double, double>> LabBackend::MergeZone(const Robot& r, int k) const {
  const LanePathShape::Projection m = r.leg(circuit_).Project(circuit_.Merge(k));
  if (m.distance_m > 1e-6) return std::nullopt;
  const double half = 0.5 * params_.width_m + config_.ring_gap_m;
  const std::pair<double, double> zone{m.x - half, m.x + half + params_.length_m};
  if (r.x > zone.second) return std::nullopt;
  return zone;
}

// Each merge is held by at most one robot at a time, which alone may have
// its body in the merge's zone: the one already in it, else a robot coming
// out of the RoI there (it follows a plan and should not wait), else the
// ring robot nearest to it, and a ring robot only when no robot is about to
// come out there. The holder lets go once its body is past the zone.
void LabBackend::UpdateMerges() {
  for (int k : circuit_.lanes()) {
    int& holder = merge_holder_[k];
    if (holder != 0) {
      const Robot* h = Find(holder);
      if (!h || !MergeZone(*h, k)) holder = 0;
    }
    if (holder != 0) continue;
    const double end = circuit_.RoiEnd(k);
    bool exit_coming = false;
    for (const auto& o : robots_)
      if (o->lane == k && o->x >= end - kMergeWatch && MergeZone(*o, k)) exit_coming = true;
    const Robot* best = nullptr;
    int best_rank = 3;
    double best_distance = kInf;
    for (const auto& op : robots_) {
      const Robot& o = *op;
      const auto zone = MergeZone(o, k);
      if (!zone || o.stalled) continue;           // a stalled robot takes no merge
      const double distance = zone->first - o.x;  // < 0: in the zone
      const bool exiting = o.lane == k;
      const double v = std::max(o.v_cmd, config_.ring_speed_mps);
      const double ask = v * v / (2.0 * config_.ring_brake_mps2) + v * 0.2 + 0.05;
      if (distance > ask) continue;
      const int rank = distance < -kZoneHysteresis ? 0 : exiting ? 1 : 2;
      if (rank == 2 && exit_coming) continue;
      // A ring robot takes a merge only when the body ahead leaves it room to
      // clear it: standing in it, it would close the exit (a robot stalled
      // ahead on the ring).
      if (rank == 2 && BodiesAhead(o) < zone->second) continue;
      if (rank < best_rank || (rank == best_rank && distance < best_distance)) {
        best = &o;
        best_rank = rank;
        best_distance = distance;
      }
    }
    if (best) {
      holder = best->cfg.id;
      Log(fmt::format(R"({{"t":{:.4f},"event":"merge","lane":{},"lab_robot":{}}})", RunTime(), k,
                      holder));
    }
  }
}

// The commanded circuit coordinate X and speed of a robot at each time.
std::vector<double> LabBackend::CommandProfile(Robot& r, const PlanTable& plans,
                                               const std::vector<double>& times) const {
  std::vector<double> X;
  const double now = RunTime();
  auto from_plan = [&](const Trajectory& plan, int lane, double base, double t) {
    const double a = geometry_.lane(lane).zone_entry_offset_m;
    return base + (plan.At(t).x - a) - circuit_.RoiStart(lane);
  };
  if (r.held || estop_t_) {
    for (size_t k = 0; k < times.size(); ++k) X.push_back(r.X(circuit_, r.x));
    r.v_cmd = 0.0;
    return X;
  }
  if (r.stage == Stage::kInRoi) {
    const Trajectory* plan = plans.Find(r.crossing.id);
    for (double t : times)
      X.push_back(plan ? from_plan(*plan, r.lane, r.leg_base, t) : r.X(circuit_, r.x));
    r.v_cmd = plan ? plan->At(now + step_s_).v : 0.0;
    return X;
  }
  if (r.stage == Stage::kGranted) {
    const Trajectory* plan = plans.Find(r.crossing.id);
    const double next_base =
        r.leg_base + circuit_.LegEnd(r.lane, r.next_lane) - circuit_.RoiStart(r.lane);
    for (double t : times) {
      if (t < r.t_entry || !plan)
        X.push_back(next_base - r.v_entry * std::max(0.0, r.t_entry - t));
      else
        X.push_back(from_plan(*plan, r.crossing.lane, next_base, t));
    }
    r.v_cmd = r.v_entry;
    return X;
  }
  if (r.stalled) {  // braking at its bound to a standstill, then standing there
    double x = std::min(r.x, r.stall_x), v = r.v_cmd, t_prev = now, v_next_step = v;
    for (double t : times) {
      const double dt = t - t_prev;
      const double v1 = std::max(0.0, v + params_.umin_mps2 * dt);
      x = std::min(r.stall_x, x + 0.5 * (v + v1) * dt);
      v = v1;
      if (t <= now + step_s_ + 1e-9) v_next_step = v;
      t_prev = t;
      X.push_back(r.X(circuit_, x));
    }
    // At rest, where the mocap saw it stop (never commanded back from there).
    if (r.v_cmd == 0.0 && !r.stall_settled) {
      r.stall_x = std::max(r.stall_x, r.x);
      r.stall_settled = true;
    }
    r.v_cmd = v_next_step;
    return X;
  }
  // The ring: cruise, and brake in time for the stop point.
  const double stop = StopPoint(r);
  double x = std::min(r.x, stop), v = r.v_cmd;
  double t_prev = now;
  double v_next_step = v;
  for (double t : times) {
    const double dt = t - t_prev;
    if (dt > 0) {
      const double room = std::max(0.0, stop - x);
      const double v1 = std::min({config_.ring_speed_mps, v + params_.umax_mps2 * dt,
                                  std::sqrt(2.0 * config_.ring_brake_mps2 * room)});
      x = std::min(stop, x + 0.5 * (v + v1) * dt);
      v = v1;
      if (t <= now + step_s_ + 1e-9) v_next_step = v;
    }
    t_prev = t;
    X.push_back(r.X(circuit_, std::max(x, r.x)));
  }
  r.v_cmd = v_next_step;
  return X;
}

void LabBackend::SendCommands(const PlanTable& plans) {
  const double t_transport = transport_->Now();
  const double now = RunTime();
  const double dt = config_.setpoint_horizon_s / (kSamples - 1);
  std::vector<double> times;
  for (int k = 0; k < kSamples; ++k) times.push_back(now + k * dt);
  for (auto& rp : robots_) {
    Robot& r = *rp;
    const std::vector<double> X = CommandProfile(r, plans, times);
    std::vector<uint8_t> d;
    const uint8_t id = static_cast<uint8_t>(r.cfg.id);
    intman_link::Message sp{};
    sp.type = intman_link::kSetpoints;
    sp.robot = id;
    sp.sequence = r.sequence++;
    sp.setpoints.t0_ms = static_cast<uint32_t>(std::llround(RobotClockMs(r, t_transport)));
    sp.setpoints.count = kSamples;
    for (int k = 0; k < kSamples; ++k) {
      // Within what the link's mm/s field holds (a profile's first step may jump).
      const double v =
          std::clamp(k + 1 < kSamples ? (X[k + 1] - X[k]) / dt : (X[k] - X[k - 1]) / dt, 0.0, 30.0);
      sp.setpoints.samples[k] = {
          static_cast<uint16_t>(std::llround(k * dt * 1000.0)),
          static_cast<int32_t>(std::llround((X[k] + r.odometry_offset) * 1e6)),
          static_cast<int16_t>(std::llround(v * 1000.0))};
    }
    Append(d, sp);
    intman_link::Message route{};
    route.type = intman_link::kRoute;
    route.robot = id;
    route.sequence = r.sequence++;
    route.route.next_lane = static_cast<uint8_t>(r.next_lane);
    Append(d, route);
    intman_link::Message hb{};
    hb.type = intman_link::kHeartbeat;
    hb.robot = id;
    hb.sequence = r.sequence++;
    hb.heartbeat.mode = estop_t_ ? intman_link::kEStop
                        : r.held ? intman_link::kHold
                                 : intman_link::kRun;
    hb.heartbeat.latch = estop_t_ ? 1 : 0;
    Append(d, hb);
    if (t_transport - r.last_ping >= kPingPeriod) {
      intman_link::Message ping{};
      ping.type = intman_link::kPing;
      ping.robot = id;
      ping.sequence = r.sequence++;
      ping.ping.nonce = ping_nonce_++;
      ping.ping.t_host_ms = static_cast<uint32_t>(std::llround(t_transport * 1000.0));
      Append(d, ping);
      r.last_ping = t_transport;
    }
    LogDatagram(now, r.cfg.id, d, nullptr);
    transport_->SendToRobot(r.cfg.id, d);
  }
}

// `now` is the step's time on the run's grid (entries come on the grid).
std::vector<EntryRequest> LabBackend::Requests(double now) {
  std::vector<EntryRequest> out;
  if (estop_t_) return out;
  const double lead = config_.provisional_s + config_.link_delay_s;
  for (auto& rp : robots_) {
    Robot& r = *rp;
    if (r.held || r.stalled || (r.stage != Stage::kRing && r.stage != Stage::kHolding)) continue;
    if (config_.crossings_per_robot > 0 && r.crossings >= config_.crossings_per_robot) continue;
    if (blocked_lanes_.count(r.next_lane)) continue;  // a held robot is in its way
    if (r.stage == Stage::kRing && r.x < circuit_.RoiEnd(r.lane)) continue;
    const double d = r.to_entry(circuit_);
    // Only the first of the robots waiting for this entry asks.
    bool first = true;
    for (const auto& o : robots_)
      if (o.get() != &r && o->next_lane == r.next_lane && o->stage != Stage::kGranted &&
          o->stage != Stage::kInRoi && o->to_entry(circuit_) < d)
        first = false;
    if (!first) continue;
    double t_entry = 0.0, v_entry = 0.0;
    const long long lead_steps =
        std::max<long long>(1, std::llround(std::ceil(lead / step_s_ - 1e-9)));
    if (r.stage == Stage::kRing && r.v_cmd >= kMinCruise) {
      // Early enough to stop if refused, and to have its plan in time.
      const double time_to_entry = d / r.v_cmd;
      if (time_to_entry > r.v_cmd / config_.ring_brake_mps2 + lead + step_s_) continue;
      const long long n =
          std::max(lead_steps, std::llround(std::ceil(time_to_entry / step_s_ - 1e-9)));
      t_entry = now + static_cast<double>(n) * step_s_;
      v_entry = d / (static_cast<double>(n) * step_s_);
    } else if (r.v_cmd < kMinCruise && d < kAtEntry + 1e-9 && r.v_cmd < 0.02) {
      t_entry = now + static_cast<double>(lead_steps) * step_s_;
      v_entry = 0.0;
    } else {
      continue;
    }
    if (r.crossing.id == 0) {
      r.crossing.id = next_visit_++;
      r.crossing.lane = r.next_lane;
      r.crossing.length_m = params_.length_m;
      r.crossing.vmax_mps = params_.vmax_mps;
      r.crossing.umin_mps2 = params_.umin_mps2;
      r.crossing.umax_mps2 = params_.umax_mps2;
      std::discrete_distribution<size_t> pick(params_.priority_probabilities.begin(),
                                              params_.priority_probabilities.end());
      r.crossing.priority = params_.priorities.at(pick(rng_));
    }
    r.stage = Stage::kRequested;
    r.t_entry = t_entry;
    r.v_entry = v_entry;
    const double entry_x = -geometry_.lane(r.next_lane).approach_length_m;
    out.push_back({r.crossing, t_entry, {entry_x, v_entry}});
  }
  return out;
}

void LabBackend::AnswerEntry(int visit, bool granted) {
  Robot* r = FindVisit(visit);
  if (!r || r->stage != Stage::kRequested) return;
  r->stage = granted ? Stage::kGranted : Stage::kHolding;
  Log(fmt::format(
      R"({{"t":{:.4f},"event":"{}","robot":{},"lab_robot":{},"lane":{},"t_entry":{:.4f},"v_entry":{:.4f}}})",
      RunTime(), granted ? "grant" : "refusal", visit, r->cfg.id, r->crossing.lane, r->t_entry,
      r->v_entry));
  if (granted && visits_.is_open())
    visits_ << fmt::format("{},{},{},{},{:.4f},{:.4f}\n", visit, r->cfg.id, r->cfg.rigid_body,
                           r->crossing.lane, r->t_entry, r->v_entry);
}

// A stall on the ring (docs/design.md §17.2): only where, standing, it
// closes no exit of the RoI (not on its exit spur, not in a merge's zone)
// and has no entry granted; in the RoI its plan carries the stall.
bool LabBackend::StallBody(int body, bool stalled) {
  Robot* r = nullptr;
  for (auto& rp : robots_)
    if (rp->cfg.id == body) r = rp.get();
  if (!r) return false;
  if (!stalled) {
    if (r->stalled)
      Log(fmt::format(R"({{"t":{:.4f},"event":"stall_end","lab_robot":{}}})", RunTime(), body));
    r->stalled = false;
    return true;
  }
  if (r->stalled) return false;  // stalled already: the next stall waits for this one's end
  if (r->stage != Stage::kRing && r->stage != Stage::kHolding) return false;
  for (const auto& [lane, holder] : merge_holder_)
    if (holder == body) return false;  // about to take a merge: it would close an exit
  const double x_stop = r->x + r->v_cmd * r->v_cmd / (2.0 * -params_.umin_mps2);
  for (int k : circuit_.lanes()) {
    const auto zone = MergeZone(*r, k);
    if (!zone) continue;
    if (k == r->lane) return false;  // on its exit spur, or in its merge
    if (x_stop >= zone->first && r->x <= zone->second) return false;
  }
  r->stalled = true;
  r->stall_x = x_stop;
  r->stall_settled = false;
  Log(fmt::format(R"({{"t":{:.4f},"event":"stall","lab_robot":{},"x":{:.4f}}})", RunTime(), body,
                  r->x));
  return true;
}

void LabBackend::Fault(Robot& r, const std::string& why) {
  if (r.held) return;
  r.held = true;
  r.fault = why;
  r.v_at_hold = r.v_cmd;
  Log(fmt::format(R"({{"t":{:.4f},"event":"fault","lab_robot":{},"why":"{}"}})", RunTime(),
                  r.cfg.id, why));
}

// A held robot in the RoI is a stopped body there: every robot behind it on
// its lane is held too, and while it is (or, braking, will be) in the
// intersection, so is every robot of a conflicting lane that has not crossed
// yet; again for the robots so held, until nothing changes. The others go on
// with their plans, which that body does not touch. No robot enters on the
// held robot's lane (its leader's plan would not be what it does), nor on a
// lane it blocks in the intersection.
void LabBackend::HoldAround() {
  auto in_roi = [](const Robot& r) {
    return r.stage == Stage::kInRoi || r.stage == Stage::kGranted;
  };
  auto lane_of = [](const Robot& r) { return r.stage == Stage::kInRoi ? r.lane : r.crossing.lane; };
  // The controller's x of its front (granted: before the entry).
  auto x_of = [&](const Robot& r) {
    const int lane = lane_of(r);
    return r.stage == Stage::kInRoi
               ? r.x + geometry_.lane(lane).zone_entry_offset_m
               : -geometry_.lane(lane).approach_length_m - r.to_entry(circuit_);
  };
  blocked_lanes_.clear();
  for (bool changed = true; changed;) {
    changed = false;
    for (const auto& hp : robots_) {
      const Robot& h = *hp;
      if (!h.held || !in_roi(h)) continue;
      const int hl = lane_of(h);
      const double hx = x_of(h);
      const double w = geometry_.lane(hl).intersection_length_m;
      // Braking at the core's hold deceleration (1 m/s^2) from its speed then.
      const double reach = h.v_at_hold * h.v_at_hold / 2.0 + 0.01;
      const bool in_zone = hx + reach > 0.0 && hx - params_.length_m < w;
      blocked_lanes_.insert(hl);
      if (in_zone)
        for (int k : circuit_.lanes())
          if (geometry_.Conflict(k, hl)) blocked_lanes_.insert(k);
      for (const auto& rp : robots_) {
        Robot& r = *rp;
        if (r.held || !in_roi(r)) continue;
        const int rl = lane_of(r);
        const double rx = x_of(r);
        const bool behind = rl == hl && rx < hx;
        const bool crossing = in_zone && geometry_.Conflict(rl, hl) &&
                              rx - params_.length_m < geometry_.lane(rl).intersection_length_m;
        if (!behind && !crossing) continue;
        r.held = true;
        r.v_at_hold = r.v_cmd;
        r.held_by = h.cfg.id;
        changed = true;
        Log(fmt::format(R"({{"t":{:.4f},"event":"hold","lab_robot":{},"behind":{},"why":"{}"}})",
                        RunTime(), r.cfg.id, h.cfg.id, behind ? "same lane" : "conflicting lane"));
      }
    }
  }
}

std::vector<RobotReport> LabBackend::Reports() const {
  std::vector<RobotReport> out;
  for (const auto& rp : robots_) {
    const Robot& r = *rp;
    if (r.stage != Stage::kInRoi) continue;
    RobotReport rep;
    rep.id = r.crossing.id;
    rep.lane = r.lane;
    rep.junction = junction_;
    rep.body = r.cfg.id;
    rep.state.x = r.x + geometry_.lane(r.lane).zone_entry_offset_m;
    rep.state.v = r.v_cmd;
    rep.pose = r.mocap_pose ? *r.mocap_pose : r.leg(circuit_).PoseAt(r.x, params_.length_m);
    out.push_back(rep);
  }
  // In admission order (the run loop's convention: a lane's leader first).
  std::sort(out.begin(), out.end(),
            [](const RobotReport& a, const RobotReport& b) { return a.id < b.id; });
  return out;
}

void LabBackend::LogPoses() {
  if (!poses_.is_open()) return;
  const double t = RunTime();
  for (const auto& rp : robots_) {
    const Robot& r = *rp;
    const PlanePose p =
        r.mocap_pose ? *r.mocap_pose : r.leg(circuit_).PoseAt(r.x, params_.length_m);
    poses_ << fmt::format("{:.4f},{},{:.6f},{:.6f},{:.4f},{},{},{},{:.6f},{}\n", t, r.cfg.id, p.x_m,
                          p.y_m, p.heading_deg, params_.length_m, params_.width_m, r.lane, r.x,
                          r.held ? 1 : 0);
  }
}

WorldSample LabBackend::Step(const PlanTable& plans, double until_s) {
  if (!started_) throw std::logic_error("lab: Step before Start");
  if (!estop_t_ && transport_->OperatorEStop(estop_requested_ || (estop_flag_ && *estop_flag_) ||
                                             (!config_.estop_file.empty() &&
                                              std::filesystem::exists(config_.estop_file)))) {
    estop_t_ = RunTime();
    Log(fmt::format(R"({{"t":{:.4f},"event":"estop"}})", *estop_t_));
  }
  // A request the run loop did not answer is refused.
  for (auto& r : robots_)
    if (r->stage == Stage::kRequested) r->stage = Stage::kHolding;
  SendCommands(plans);
  transport_->AdvanceTo(origin_ + until_s);
  Receive();
  UpdateFixes();
  UpdateOdometry();
  const double now = RunTime();
  const double t_transport = transport_->Now();
  for (auto& rp : robots_) {
    Robot& r = *rp;
    // Into the RoI at its granted time: the next leg begins.
    if (r.stage == Stage::kGranted && now >= r.t_entry - 1e-9) {
      r.leg_base += circuit_.LegEnd(r.lane, r.next_lane) - circuit_.RoiStart(r.lane);
      r.x = r.x - circuit_.LegEnd(r.lane, r.next_lane) + circuit_.RoiStart(r.next_lane);
      r.lane = r.next_lane;
      r.next_lane = r.lane;  // until chosen, just below
      r.next_lane = ChooseNextLane(r);
      r.stage = Stage::kInRoi;
      ++r.crossings;
      tracker_->SetPath(r.cfg.id, &r.leg(circuit_), r.x);
      Log(fmt::format(R"({{"t":{:.4f},"event":"route","lab_robot":{},"lane":{},"next_lane":{}}})",
                      now, r.cfg.id, r.lane, r.next_lane));
      continue;
    }
    if (r.stage == Stage::kInRoi) {
      if (const Trajectory* plan = plans.Find(r.crossing.id)) {
        const double err =
            std::abs(r.x + geometry_.lane(r.lane).zone_entry_offset_m - plan->At(now).x);
        r.max_tracking_error_m = std::max(r.max_tracking_error_m, err);
        if (err > config_.tracking_error_bound_m)
          Fault(r, fmt::format("tracking error {:.3f} m exceeds b = {} m", err,
                               config_.tracking_error_bound_m));
      }
      if (r.x >= circuit_.RoiEnd(r.lane)) {
        r.stage = Stage::kRing;
        r.crossing = RobotParams{};
      }
    }
    if (t_transport - r.last_heard > config_.link_timeout_s)
      Fault(r, fmt::format("no message for {:.3f} s (link lost)", t_transport - r.last_heard));
    if (t_transport - r.last_fix_t > config_.mocap_stale_s)
      Fault(r, fmt::format("no good mocap fix for {:.3f} s", t_transport - r.last_fix_t));
  }
  HoldAround();
  UpdateMerges();
  LogPoses();
  WorldSample s;
  if (estop_t_) {
    // Ended once the mocap sees every robot stand still: within 5 mm (the
    // mocap's noise) of where it was 0.2 s before.
    bool all_still = true;
    for (auto& rp : robots_) {
      Robot& r = *rp;
      const double X = r.X(circuit_, r.x);
      if (std::abs(X - r.still_x) > 0.005) {
        r.still_x = X;
        r.still_since = now;
      }
      all_still = all_still && now - r.still_since >= 0.2;
    }
    double moved_until = *estop_t_;
    for (const auto& r : robots_) moved_until = std::max(moved_until, r->still_since);
    if (all_still)
      s.ended = fmt::format("lab: e-stop at t = {:.2f} s: every robot stood still {:.3f} s later",
                            *estop_t_, moved_until - *estop_t_);
  }

  s.t_s = clock() == ClockKind::kSimulated ? until_s : now;
  s.robots = Reports();
  s.entry_requests = Requests(until_s);
  last_step_t_ = now;
  s.ended_early = transport_->EndedEarly();
  return s;
}

// Holds every robot (the latched e-stop after an e-stop), a few times over
// (a datagram may be lost). The log has each datagram at the time read
// after its round: the transport is called as it always was, so that
// sessions recorded before the log had them replay the same.
void LabBackend::SendStop() {
  for (int i = 0; i < 3; ++i) {
    std::vector<std::pair<int, std::vector<uint8_t>>> sent;
    for (auto& rp : robots_) {
      Robot& r = *rp;
      std::vector<uint8_t> d;
      intman_link::Message hb{};
      hb.type = intman_link::kHeartbeat;
      hb.robot = static_cast<uint8_t>(r.cfg.id);
      hb.sequence = r.sequence++;
      hb.heartbeat.mode = estop_t_ ? intman_link::kEStop : intman_link::kHold;
      hb.heartbeat.latch = estop_t_ ? 1 : 0;
      Append(d, hb);
      transport_->SendToRobot(r.cfg.id, d);
      if (log_.is_open()) sent.emplace_back(r.cfg.id, std::move(d));
    }
    const double now = transport_->Now();
    for (const auto& [robot, d] : sent) LogDatagram(now - origin_, robot, d, "shutdown");
    transport_->AdvanceTo(now + step_s_);
  }
}

// The mark comes before the stop, where the replay meets it; whatever fails
// in marking, every robot is stopped all the same.
void LabBackend::EndEarly(const std::string& reason) {
  if (shut_down_) return;
  try {
    const std::string why = ValidUtf8(reason);
    // At the last step's time: reading the clock now would be an event of the
    // session that its replay, which met the mark already, does not make.
    Log(fmt::format(R"({{"t":{:.4f},"event":"ended_early","why":{}}})", last_step_t_,
                    nlohmann::json(why).dump()));
    transport_->MarkEndedEarly(why);
  } catch (...) {
    Shutdown();
    throw;
  }
  Shutdown();
}

void LabBackend::Shutdown() {
  if (shut_down_) return;
  shut_down_ = true;
  SendStop();
  for (const auto& r : robots_) {
    Log(fmt::format(
        R"({{"event":"summary","lab_robot":{},"crossings":{},"max_tracking_error_m":{:.6f},"fault":"{}"}})",
        r->cfg.id, r->crossings, r->max_tracking_error_m, r->fault));
    if (robots_csv_.is_open())
      robots_csv_ << fmt::format("{},{},{},{:.6f},{},\"{}\"\n", r->cfg.id, r->cfg.rigid_body,
                                 r->crossings, r->max_tracking_error_m, r->held ? 1 : 0, r->fault);
  }
  robots_csv_.flush();
  log_.flush();
  poses_.flush();
  visits_.flush();
  transport_->Close();
}

std::vector<LabBackend::RobotStatus> LabBackend::robots() const {
  std::vector<RobotStatus> out;
  for (const auto& r : robots_)
    out.push_back({r->cfg.id, r->lane, r->next_lane, r->stage == Stage::kInRoi ? r->crossing.id : 0,
                   r->crossings, r->held, r->fault, r->max_tracking_error_m, r->x,
                   r->stage == Stage::kRing || r->stage == Stage::kHolding, r->held_by,
                   r->stage == Stage::kGranted ? std::optional<double>(r->t_entry) : std::nullopt});
  return out;
}

}  // namespace intman::lab
