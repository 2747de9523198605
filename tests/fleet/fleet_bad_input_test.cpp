// intman-fleet against bad input (issue 31): one line "intman-fleet: error:
// ...", exit status 2, nothing written and no socket served, for every option.
// Rule 8: NaN, infinite, negative and out-of-range values of every option,
// robots started on each other (--lanes, --x0, a lab configuration) and
// ports that cannot be; rule 1: huge values refused at once, against bounds
// the help states; rule 9: argument errors are one line with the prefix,
// exit 2, no DBL_MAX; rule 2: what once reached a socket's error (exit 1).
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cstdlib>
#include <map>
#include <string>
#include <vector>

#include "bad_input.hpp"
#include "run_helpers.hpp"

namespace {

using intman::testing::BadInputCase;
using intman::testing::ExpectCleanRefusals;
using intman::testing::RunCommand;
using intman::testing::Slurp;
using intman::testing::SourceDir;

// INTMAN_TEST_FLEET_EXE points the test at another build (to show that it
// fails on the code before a fix).
std::string FleetExe() {
  const char* other = std::getenv("INTMAN_TEST_FLEET_EXE");
  return other && *other ? other : INTMAN_FLEET_EXE;
}

// A case that, not refused, would serve for 3 s: its limit catches it.
BadInputCase Fleet(const std::string& options, const std::string& expect,
                   std::map<std::string, std::string> files = {}) {
  return {FleetExe() + " --duration 3 " + options, expect, std::move(files), 2, 10.0};
}

std::string Realtime() { return Slurp(SourceDir() / "lab" / "realtime.toml"); }

// lab/realtime.toml with `from` replaced by `to` (the first time).
std::map<std::string, std::string> RealtimeWith(const std::string& from, const std::string& to) {
  std::string text = Realtime();
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return {{"lab.toml", text}};
}

TEST(FleetBadInput, Rule8EveryOptionOutsideItsRangeAndRobotsOnEachOtherAreRefused) {
  std::string twenty_robots;
  for (int i = 0; i < 20; ++i) twenty_robots += i ? ",1" : "1";
  ExpectCleanRefusals(
      "intman-fleet",
      {
          // --duration comes once: these replace the table's 3 s.
          {FleetExe() + " --duration nan", "--duration", {}, 2, 10.0},
          {FleetExe() + " --duration -1", "--duration", {}, 2, 10.0},
          {FleetExe() + " --duration 0", "--duration", {}, 2, 10.0},
          {FleetExe() + " --duration inf", "--duration", {}, 2, 10.0},
          Fleet("--delay -1", "--delay"),
          Fleet("--delay nan", "--delay"),
          Fleet("--delay inf", "--delay"),
          Fleet("--jitter nan", "--jitter"),
          Fleet("--jitter -0.1", "--jitter"),
          Fleet("--loss nan", "--loss"),
          Fleet("--loss -0.5", "--loss"),
          Fleet("--loss 1.5", "--loss"),
          Fleet("--duplication nan", "--duplication"),
          Fleet("--duplication 2", "--duplication"),
          Fleet("--mocap-noise -1", "--mocap-noise"),
          Fleet("--mocap-noise nan", "--mocap-noise"),
          Fleet("--x0 1e9", "--x0"),
          Fleet("--x0 nan", "--x0"),
          Fleet("--x0 -0.1", "--x0"),
          Fleet("--seed -1", "--seed"),
          Fleet("--seed 1.5", "--seed"),
          Fleet("--seed 18446744073709551616", "--seed"),
          Fleet("--first-robot-port -1", "--first-robot-port"),
          Fleet("--first-robot-port 70000", "--first-robot-port"),
          Fleet("--first-robot-port 65535", "--first-robot-port: 65535 + 4 robots"),
          Fleet("--natnet-port -1", "--natnet-port"),
          Fleet("--natnet-port 65536", "--natnet-port"),
          Fleet("--first-robot-port 20000 --natnet-port 20001",
                "--natnet-port: 20001 is robot 2's"),
          Fleet("--address foo", "--address: 'foo' is not an IPv4 address"),
          Fleet("--lanes 0", "--lanes: lane 0"),
          Fleet("--lanes 5", "--lanes: lane 5"),
          // Twenty robots at one place, and two.
          Fleet("--lanes " + twenty_robots, "robot 2 starts on robot 1"),
          Fleet("--lanes 2,2", "robot 2 starts on robot 1"),
          Fleet("--network @nowhere", "@nowhere"),
          // A lab configuration: its robots' places, addresses and ports.
          Fleet("--lab-config nowhere.toml", "nowhere.toml"),
          Fleet("--lab-config lab.toml",
                "robot 2: before_entry_m: 0.95 m before the entry of lane 1 puts it on robot 1",
                RealtimeWith("before_entry_m = 2.15", "before_entry_m = 0.95")),
          Fleet("--lab-config lab.toml", "robot 2: before_entry_m: 1 m before the entry of lane 1",
                RealtimeWith("before_entry_m = 2.15", "before_entry_m = 1.0")),
          Fleet("--lab-config lab.toml", "robot 2: address: 127.0.0.1:19801 is robot 1's",
                RealtimeWith("127.0.0.1:19802", "127.0.0.1:19801")),
          Fleet("--lab-config lab.toml", "robot 2: address: expected IPV4:PORT",
                RealtimeWith("127.0.0.1:19802", "127.0.0.1:99999")),
          Fleet("--lab-config lab.toml", "robot 2: address: expected IPV4:PORT",
                RealtimeWith("127.0.0.1:19802", "127.0.0.1:x")),
          Fleet("--lab-config lab.toml", "robot 2: address: host 127.0.0.2",
                RealtimeWith("127.0.0.1:19802", "127.0.0.2:19802")),
          Fleet("--lab-config lab.toml", "robot 1: address: 127.0.0.1:19800 is the mocap's",
                RealtimeWith("127.0.0.1:19801", "127.0.0.1:19800")),
          Fleet("--lab-config lab.toml", "mocap.server: 127.0.0.2 is not the robots' host",
                RealtimeWith("server = \"127.0.0.1\"", "server = \"127.0.0.2\"")),
          Fleet("--lab-config lab.toml", "mocap.body_to_front_m: 0.07 m",
                RealtimeWith("multicast = false", "multicast = false\nbody_to_front_m = 0.07")),
          Fleet("--lab-config lab.toml", "mocap.yaw_deg: 90",
                RealtimeWith("multicast = false", "multicast = false\nyaw_deg = 90")),
          // What the configuration gives may not be given twice.
          Fleet("--lab-config lab.toml --lanes 1", "--lanes: not with --lab-config",
                {{"lab.toml", Realtime()}}),
          Fleet("--lab-config lab.toml --x0 0.2", "--x0: not with --lab-config",
                {{"lab.toml", Realtime()}}),
          Fleet("--lab-config lab.toml --address 127.0.0.1", "--address: not with --lab-config",
                {{"lab.toml", Realtime()}}),
          Fleet("--lab-config lab.toml --first-robot-port 20000",
                "--first-robot-port: not with --lab-config", {{"lab.toml", Realtime()}}),
          Fleet("--lab-config lab.toml --natnet-port 20000", "--natnet-port: not with --lab-config",
                {{"lab.toml", Realtime()}}),
      });
}

TEST(FleetBadInput, Rule1HugeValuesAreRefusedAtOnceAgainstTheBoundsTheHelpStates) {
  std::string robots;
  for (int i = 0; i < 300; ++i) robots += i ? ",1" : "1";
  ExpectCleanRefusals("intman-fleet",
                      {
                          // Would have served for 31710 years.
                          {FleetExe() + " --duration 1e12",
                           "--duration: 1000000000000 s is out "
                           "of range (0, 86400]",
                           {},
                           2,
                           10.0},
                          {FleetExe() + " --duration 1e308", "(0, 86400]", {}, 2, 10.0},
                          Fleet("--delay 1e308", "--delay: 1e+308 is out of range [0, 10] s"),
                          Fleet("--jitter 1e9", "--jitter: 1000000000 is out of range [0, 10] s"),
                          Fleet("--mocap-noise 1e9", "--mocap-noise"),
                          Fleet("--x0 1e308", "--x0"),
                          Fleet("--lanes " + robots, "--lanes: 300 robots (1 .. 255"),
                      });
  const auto help = RunCommand(FleetExe() + " --help");
  EXPECT_EQ(help.exit_code, 0) << help.output;
  for (const char* bound :
       {"(0, 86400]", "0 .. 10", "0 .. 1", "0 .. 65535", "0 .. 2^64 - 1", "1 .. 255 robots"})
    EXPECT_NE(help.output.find(bound), std::string::npos) << bound << "\n" << help.output;
}

TEST(FleetBadInput, Rule9ArgumentErrorsAreOneLineWithThePrefixAndExitTwo) {
  ExpectCleanRefusals("intman-fleet", {
                                          Fleet("--colour red", "--colour"),
                                          Fleet("serve", "serve"),
                                          Fleet("--lanes x", "--lanes"),
                                          Fleet("--natnet-port abc", "--natnet-port"),
                                          {FleetExe() + " --duration", "--duration", {}, 2, 10.0},
                                          Fleet("--duration 5", "--duration"),  // given twice
                                      });
  for (const char* options : {" --duration -1", " --loss 2", " --help"}) {
    const auto r = RunCommand(FleetExe() + options);
    EXPECT_EQ(r.output.find("17976931348623157"), std::string::npos) << options << "\n" << r.output;
  }
}

// A UDP port of this host, bound by the test for as long as it lives.
class TakenPort {
 public:
  TakenPort() : fd_(::socket(AF_INET, SOCK_DGRAM, 0)) {
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    EXPECT_EQ(::bind(fd_, reinterpret_cast<sockaddr*>(&a), sizeof(a)), 0);
    socklen_t n = sizeof(a);
    ::getsockname(fd_, reinterpret_cast<sockaddr*>(&a), &n);
    port_ = ntohs(a.sin_port);
  }
  ~TakenPort() { ::close(fd_); }
  TakenPort(const TakenPort&) = delete;
  TakenPort& operator=(const TakenPort&) = delete;
  int port() const { return port_; }

 private:
  int fd_;
  int port_ = 0;
};

TEST(FleetBadInput, Rule2WhatOnceReachedASocketErrorIsAnInputError) {
  const TakenPort taken;
  const std::string port = std::to_string(taken.port());
  ExpectCleanRefusals(
      "intman-fleet",
      {
          Fleet("--address 300.1.1.1", "--address: '300.1.1.1' is not an IPv4 address"),
          Fleet("--address ''", "--address"),
          // An address of no interface of this host, and a port in use.
          Fleet("--address 192.0.2.1", "bind 192.0.2.1"),
          Fleet("--natnet-port " + port, "bind 127.0.0.1:" + port),
          Fleet("--first-robot-port " + port, "bind 127.0.0.1:" + port),
          Fleet("--lab-config lab.toml", "bind 127.0.0.1:" + port,
                RealtimeWith("127.0.0.1:19801", "127.0.0.1:" + port)),
          // A robot's port that is not a number once reached std::stoi.
          Fleet("--lab-config lab.toml", "robot 1: address: expected IPV4:PORT",
                RealtimeWith("127.0.0.1:19801", "127.0.0.1:port")),
      });
}

}  // namespace
