// The robot's firmware core (firmware/core/robot_core.h) on the host, in a
// loop with a robot whose speed lags its command (first order, 0.1 s) and a PC
// that sends an 8-sample horizon and a run heartbeat every 100 ms: it tracks
// the trajectory, rides through lost messages, stops on its own when the link
// goes quiet, stops at once on an e-stop and stays stopped when it is
// latched, ignores stale and foreign messages, and answers pings.
#include "robot_core.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <functional>

namespace intman_robot {
namespace {

using namespace intman_link;

// The reference: from rest, 0.5 m/s^2 up to 0.3 m/s.
double RefS(double t) {
  const double ta = 0.6;
  return t < ta ? 0.25 * t * t : 0.25 * ta * ta + 0.3 * (t - ta);
}
double RefV(double t) { return std::min(0.5 * t, 0.3); }

struct Loop {
  RobotCore core{[] {
    CoreConfig c;
    c.robot_id = 7;
    return c;
  }()};
  double s = 0, v = 0;
  uint16_t seq = 0;
  uint8_t frame[kMaxFrameSize];
  uint8_t reply[kMaxFrameSize];
  double max_error_after_2s = 0;
  std::function<bool(double)> link_up = [](double) { return true; };
  std::function<bool(int)> drop_setpoints = [](int) { return false; };
  int sent = 0;

  void Send(const Message& m, uint32_t now_ms) {
    const size_t n = Encode(m, frame, sizeof(frame));
    ASSERT_GT(n, 0u);
    core.OnFrame(frame, n - 1, now_ms, reply, sizeof(reply));
  }
  void Heartbeat(uint8_t mode, uint8_t latch, uint32_t now_ms) {
    Message m;
    m.type = kHeartbeat;
    m.robot = 7;
    m.sequence = seq++;
    m.heartbeat = {mode, latch};
    Send(m, now_ms);
  }
  void Horizon(double t, uint32_t now_ms) {
    Message m;
    m.type = kSetpoints;
    m.robot = 7;
    m.sequence = seq++;
    m.setpoints.t0_ms = now_ms;
    m.setpoints.count = kMaxSetpoints;
    for (int k = 0; k < kMaxSetpoints; ++k) {
      const double tk = t + 0.1 * k;
      m.setpoints.samples[k] = {static_cast<uint16_t>(100 * k),
                                static_cast<int32_t>(std::lround(RefS(tk) * 1e6)),
                                static_cast<int16_t>(std::lround(RefV(tk) * 1e3))};
    }
    if (!drop_setpoints(sent++)) Send(m, now_ms);
  }
  // Runs from t0 to t1 in steps of 10 ms; the PC talks every 100 ms.
  void Run(double t0, double t1) {
    for (int i = static_cast<int>(std::lround(t0 * 100)); i < std::lround(t1 * 100); ++i) {
      const double t = i * 0.01;
      const auto now = static_cast<uint32_t>(i * 10);
      if (i % 10 == 0 && link_up(t)) {
        Horizon(t, now);
        Heartbeat(kRun, 0, now);
      }
      const double cmd = core.Step(now, static_cast<float>(s), 0.01f);
      v += (cmd - v) * 0.01 / 0.1;  // motor lag
      s += v * 0.01;
      if (t > 2.0 && link_up(t))
        max_error_after_2s = std::max(max_error_after_2s, std::abs(s - RefS(t)));
    }
  }
};

TEST(RobotCore, TracksTheHorizonAndRidesThroughLostMessages) {
  Loop loop;
  loop.drop_setpoints = [](int k) { return k == 30 || k == 31 || k == 45; };  // 3 lost
  loop.Run(0.0, 8.0);
  std::printf("largest tracking error after 2 s: %.4f m\n", loop.max_error_after_2s);
  EXPECT_LT(loop.max_error_after_2s, 0.01);
  EXPECT_EQ(loop.core.status() & (kStatusLinkTimeout | kStatusNoSetpoints), 0);
  EXPECT_GT(loop.core.command_mps(), 0.25f);
}

TEST(RobotCore, StopsOnItsOwnWhenTheLinkGoesQuiet) {
  Loop loop;
  loop.link_up = [](double t) { return t < 4.0; };
  loop.Run(0.0, 4.0);
  EXPECT_GT(loop.v, 0.25);
  // 300 ms of silence, then braking at 1 m/s^2 from 0.3 m/s: 0.3 s more.
  loop.Run(4.0, 4.65);
  EXPECT_EQ(loop.core.command_mps(), 0.0f);
  EXPECT_NE(loop.core.status() & kStatusLinkTimeout, 0);
  loop.Run(4.65, 5.5);
  EXPECT_LT(loop.v, 1e-3);
}

TEST(RobotCore, StopsAtOnceOnAnEStopAndStaysStoppedWhenLatched) {
  Loop loop;
  loop.Run(0.0, 3.0);
  ASSERT_GT(loop.core.command_mps(), 0.25f);
  loop.Heartbeat(kEStop, 0, 3000);
  EXPECT_EQ(loop.core.Step(3000, static_cast<float>(loop.s), 0.01f), 0.0f);
  loop.Heartbeat(kRun, 0, 3010);  // unlatched: run resumes
  loop.Horizon(3.01, 3010);
  EXPECT_GT(loop.core.Step(3010, static_cast<float>(loop.s), 0.01f), 0.0f);
  loop.Heartbeat(kEStop, 1, 3020);  // latched
  EXPECT_EQ(loop.core.Step(3020, static_cast<float>(loop.s), 0.01f), 0.0f);
  loop.Run(3.03, 5.0);  // run heartbeats and horizons keep coming
  EXPECT_EQ(loop.core.command_mps(), 0.0f);
  EXPECT_NE(loop.core.status() & kStatusEStopLatched, 0);
}

TEST(RobotCore, IgnoresStaleAndForeignMessagesAndAnswersPings) {
  Loop loop;
  loop.Heartbeat(kRun, 0, 0);
  Message m;
  std::memset(&m, 0, sizeof(m));
  m.type = kSetpoints;
  m.robot = 7;
  m.sequence = 10;
  m.setpoints.t0_ms = 0;
  m.setpoints.count = 2;
  m.setpoints.samples[0] = {0, 1000000, 100};
  m.setpoints.samples[1] = {1000, 2000000, 100};
  loop.Send(m, 0);
  m.sequence = 9;  // older: ignored
  m.setpoints.samples[1] = {1000, 5000000, 100};
  loop.Send(m, 0);
  float s = 0, v = 0;
  ASSERT_TRUE(loop.core.Target(500, &s, &v));
  EXPECT_NEAR(s, 1.5f, 1e-5f);
  EXPECT_NEAR(v, 0.1f, 1e-6f);
  EXPECT_FALSE(loop.core.Target(1001, &s, &v));  // past the horizon
  m.robot = 8;                                   // another robot's
  m.sequence = 11;
  loop.Send(m, 0);
  EXPECT_EQ(loop.core.rejected_frames(), 1);
  // A ping: the pong echoes the nonce and the host's clock, with the robot's.
  Message ping;
  ping.type = kPing;
  ping.robot = 7;
  ping.sequence = 1;
  ping.ping = {0xdeadbeef, 1234};
  uint8_t frame[kMaxFrameSize], reply[kMaxFrameSize];
  const size_t n = Encode(ping, frame, sizeof(frame));
  const size_t r = loop.core.OnFrame(frame, n - 1, 777, reply, sizeof(reply));
  ASSERT_GT(r, 0u);
  Message pong;
  ASSERT_EQ(Decode(reply, r - 1, &pong), kOk);
  EXPECT_EQ(pong.type, kPong);
  EXPECT_EQ(pong.pong.nonce, 0xdeadbeefu);
  EXPECT_EQ(pong.pong.t_host_ms, 1234u);
  EXPECT_EQ(pong.pong.t_robot_ms, 777u);
  // And the state it reports.
  loop.core.Step(800, 1.25f, 0.01f);
  const size_t sn = loop.core.StateFrame(800, frame, sizeof(frame));
  Message state;
  ASSERT_EQ(Decode(frame, sn - 1, &state), kOk);
  EXPECT_EQ(state.type, kState);
  EXPECT_EQ(state.state.s_um, 1250000);
}

TEST(RobotCore, KeepsTheLaneItIsRoutedToForTheRingsNextBranch) {
  Loop l;
  EXPECT_EQ(l.core.next_lane(), 0);  // none yet: it stays on the ring
  Message m;
  std::memset(&m, 0, sizeof(m));
  m.type = kRoute;
  m.robot = 7;
  m.route.next_lane = 3;
  l.Send(m, 10);
  EXPECT_EQ(l.core.next_lane(), 3);
  m.robot = 8;  // another robot's route
  m.route.next_lane = 2;
  l.Send(m, 20);
  EXPECT_EQ(l.core.next_lane(), 3);
}

}  // namespace
}  // namespace intman_robot
