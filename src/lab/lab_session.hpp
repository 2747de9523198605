#pragma once
// A lab session on record, and its replay through the backend and the
// controller (`intman run --backend lab --replay-session FILE`).
//
// The recording wraps the session's transport and writes, in the order of
// the calls, everything the backend read from the lab (its clock, the
// robots' datagrams, the mocap frames as NatNet packets, the operator's
// e-stop) and everything it sent. The replay stands in for the transport:
// it gives back what was read, and checks that each datagram sent and each
// time the lab is let run to are the ones of the session. The backend and
// the controller are deterministic given these inputs, so a replay that
// plays the session to its end took every decision the session took; the
// first that differs stops it with the line of the file where it happened.
//
// lab_session.jsonl.gz (gzip; zcat shows it): a header line,
//   {"format":"intman-lab-session","version":1,"transport":NAME,
//    "clock":"steady"|"simulated","natnet":"4.1.0.0","run":{...}}
// then an event per line:
//   {"now":T}                 the transport's clock was read [s]
//   {"advance":T}             the lab was let run to T [s]
//   {"send":R,"hex":H}        a datagram to robot R
//   {"recv":[[R,H],...]}      what the robots had sent (possibly nothing)
//   {"frames":[H,...]}        mocap frames, NatNet 4.1 frame-of-data packets
//                             (the newest layout, which holds every field)
//   {"estop":true}            the operator's e-stop, when the backend saw it
//   {"ended_early":WHY}       the run ended early here (an interrupt, a
//                             failure: LabBackend::EndEarly); the stop of
//                             every robot follows. Its replay ends here too.
// Times are written with the digits that give the same double back.
#include <filesystem>
#include <functional>
#include <memory>
#include <string>

#include "lab/lab_transport.hpp"

namespace intman::lab {

// What a session is a session of: a replay under other settings would not be
// a replay, so it is refused up front.
struct SessionIdentity {
  std::string scenario;
  std::string policy;
  uint64_t seed = 0;
  double step_s = 0.0;
  std::string lab_config;  // the lab configuration file's text
  // How long the run lasts: a replay of another length would leave the
  // session, or end before it does. Sessions recorded before these were
  // kept carry neither, and are played without that check.
  double duration_s = 0.0;
  double drain_limit_s = 0.0;
};

// Records everything that passes through `live` into `file` (created; its
// directory must exist). Throws std::runtime_error when it cannot write.
std::unique_ptr<LabTransport> MakeRecordingTransport(std::unique_ptr<LabTransport> live,
                                                     const std::filesystem::path& file,
                                                     const SessionIdentity& identity);

// Reads the header of `file` alone and checks it as MakeReplayTransport does:
// a replay that cannot be one is refused before the run writes anything.
void CheckSessionIdentity(const std::filesystem::path& file, const SessionIdentity& identity);

// Plays `file` back. Throws InputError naming the file for a file that is not
// a session, or a session of other settings (naming the setting). During the
// run: WorldError "replay FILE:LINE: ..." where the run leaves the session.
std::unique_ptr<LabTransport> MakeReplayTransport(const std::filesystem::path& file,
                                                  const SessionIdentity& identity);

// What a session holds, every line of it read and checked as a replay reads
// it. Throws InputError "FILE[:LINE]: ..." for the first bad line.
struct SessionStats {
  std::string transport;
  long events = 0;
  long datagrams_to_robots = 0, datagrams_from_robots = 0, mocap_frames = 0;
  bool estop = false;
  std::string ended_early;  // why, when the session ended early
};
SessionStats ScanSession(const std::filesystem::path& file);

// The mocap frames of a session in order (a replay of the motion capture
// alone: `intman mocap dump --session FILE`), each with the transport's clock
// as last read before the backend took it [s]. Throws as ScanSession.
void ForEachSessionFrame(const std::filesystem::path& file,
                         const std::function<void(double t_s, const natnet::FrameOfData&)>& f);

}  // namespace intman::lab
