#include "robot_core.h"

namespace intman_robot {
namespace {

using namespace intman_link;

float Clamp(float v, float lo, float hi) { return v < lo ? lo : (v > hi ? hi : v); }

// Sequence numbers wrap: b is newer than a when it is less than half the
// range ahead.
bool Newer(uint16_t b, uint16_t a) { return static_cast<uint16_t>(b - a) - 1u < 0x7fffu; }

}  // namespace

RobotCore::RobotCore(const CoreConfig& config) : config_(config) {
  horizon_.count = 0;
  horizon_.t0_ms = 0;
}

size_t RobotCore::OnFrame(const uint8_t* frame, size_t size, uint32_t now_ms, uint8_t* reply,
                          size_t capacity) {
  Message m;
  if (Decode(frame, size, &m) != kOk || m.robot != config_.robot_id) {
    ++rejected_;
    return 0;
  }
  switch (m.type) {
    case kSetpoints:
      if (have_sequence_ && !Newer(m.sequence, last_sequence_)) return 0;  // old or repeated
      have_sequence_ = true;
      last_sequence_ = m.sequence;
      horizon_ = m.setpoints;
      have_horizon_ = true;
      break;
    case kHeartbeat:
      if (m.heartbeat.mode == kEStop) {
        estop_ = true;
        if (m.heartbeat.latch) estop_latched_ = true;
      } else if (!estop_latched_) {
        estop_ = false;
      }
      mode_ = m.heartbeat.mode;
      break;
    case kRoute:
      next_lane_ = m.route.next_lane;
      break;
    case kPing: {
      Message pong;
      pong.type = kPong;
      pong.robot = config_.robot_id;
      pong.sequence = m.sequence;
      pong.pong.nonce = m.ping.nonce;
      pong.pong.t_host_ms = m.ping.t_host_ms;
      pong.pong.t_robot_ms = now_ms;
      last_message_ms_ = now_ms;
      heard_ = true;
      return Encode(pong, reply, capacity);
    }
    default:
      ++rejected_;  // robot -> PC messages are not for a robot
      return 0;
  }
  last_message_ms_ = now_ms;
  heard_ = true;
  return 0;
}

bool RobotCore::Target(uint32_t now_ms, float* s_m, float* v_mps) const {
  if (!have_horizon_ || horizon_.count == 0) return false;
  // Time since t0 in ms, signed (the horizon may start in the future).
  const int32_t dt = static_cast<int32_t>(now_ms - horizon_.t0_ms);
  const Setpoint* p = horizon_.samples;
  const uint8_t n = horizon_.count;
  if (dt < static_cast<int32_t>(p[0].dt_ms)) {  // before the first sample: hold it
    *s_m = static_cast<float>(p[0].s_um) * 1e-6f;
    *v_mps = 0.0f;
    return true;
  }
  for (uint8_t i = 0; i + 1 < n; ++i) {
    const int32_t a = p[i].dt_ms, b = p[i + 1].dt_ms;
    if (dt <= b && b > a) {
      const float f = static_cast<float>(dt - a) / static_cast<float>(b - a);
      *s_m = (static_cast<float>(p[i].s_um) + f * static_cast<float>(p[i + 1].s_um - p[i].s_um)) *
             1e-6f;
      *v_mps = (static_cast<float>(p[i].v_mmps) +
                f * static_cast<float>(p[i + 1].v_mmps - p[i].v_mmps)) *
               1e-3f;
      return true;
    }
  }
  return false;  // past the last sample
}

float RobotCore::Step(uint32_t now_ms, float s_measured_m, float dt_s) {
  s_ = s_measured_m;
  timed_out_ = heard_ && static_cast<uint32_t>(now_ms - last_message_ms_) > config_.link_timeout_ms;
  if (!heard_) timed_out_ = false;
  float s_target = 0.0f, v_target = 0.0f;
  const bool on_horizon = Target(now_ms, &s_target, &v_target);
  horizon_over_ = have_horizon_ && !on_horizon;
  if (estop_) {
    command_ = 0.0f;  // at once
    integral_ = 0.0f;
    return command_;
  }
  if (mode_ != kRun || timed_out_ || !on_horizon) {
    // Hold, the watchdog, or the horizon ran out: brake to a stop.
    command_ = Clamp(command_ - config_.brake_mps2 * dt_s, 0.0f, config_.vmax_mps);
    integral_ = 0.0f;
    return command_;
  }
  const float error = s_target - s_measured_m;
  integral_ =
      Clamp(integral_ + error * dt_s, -config_.integral_limit_m_s, config_.integral_limit_m_s);
  command_ = Clamp(v_target + config_.kp_per_s * error + config_.ki_per_s2 * integral_, 0.0f,
                   config_.vmax_mps);
  return command_;
}

uint8_t RobotCore::status() const {
  uint8_t s = 0;
  if (mode_ == kHold) s |= kStatusHolding;
  if (estop_) s |= kStatusEStop;
  if (estop_latched_) s |= kStatusEStopLatched;
  if (timed_out_) s |= kStatusLinkTimeout;
  if (horizon_over_ || !have_horizon_) s |= kStatusNoSetpoints;
  return s;
}

size_t RobotCore::StateFrame(uint32_t now_ms, uint8_t* out, size_t capacity) {
  Message m;
  m.type = kState;
  m.robot = config_.robot_id;
  m.sequence = state_sequence_++;
  m.state.t_ms = now_ms;
  m.state.s_um = static_cast<int32_t>(s_ * 1e6f);
  m.state.v_mmps = static_cast<int16_t>(command_ * 1e3f);
  m.state.flags = status();
  return Encode(m, out, capacity);
}

}  // namespace intman_robot
