#include "cli/mocap_command.hpp"

#include <CLI/CLI.hpp>

#include <charconv>
#include <cstdlib>
#include <iostream>
#include <map>
#include <memory>
#include <optional>
#include <string>

#include <fmt/format.h>

#include "lab/lab_session.hpp"
#include "mocap/natnet.hpp"
#include "mocap/natnet_client.hpp"
#include "mocap/natnet_json.hpp"
#include "mocap/pcap_capture.hpp"
#include "util/input_error.hpp"

namespace intman {
namespace {

struct DumpOptions {
  std::string pcap;
  std::string session;  // a recorded lab session's frames
  // Live, from a server:
  std::string server;
  int command_port = 1510;
  int data_port = -1;  // -1: the one the server announces
  bool unicast = false;
  int frames = 0;  // stop after this many (0: until interrupted)
  double timeout_s = 2.0;
  int port = 0;
  std::string natnet_version;  // until a server info says otherwise
  bool frames_only = false;
  bool skip_bad = false;
};

natnet::Version ParseVersion(const std::string& text) {
  natnet::Version v;
  uint8_t* parts[] = {&v.major, &v.minor, &v.build, &v.revision};
  const char* at = text.data();
  const char* end = text.data() + text.size();
  int n = 0;
  while (n < 4) {
    unsigned value = 0;
    const auto [next, ec] = std::from_chars(at, end, value);
    if (ec != std::errc() || value > 255) break;
    *parts[n++] = static_cast<uint8_t>(value);
    at = next;
    if (at == end) break;
    if (*at != '.') {
      n = 0;
      break;
    }
    ++at;
  }
  if (n < 2 || at != end)
    throw InputError(
        fmt::format("--natnet-version {}: expected MAJOR.MINOR, e.g. 3.0 or 4.1", text));
  return v;
}

void PrintLine(nlohmann::json j, const std::string& source) {
  j["source"] = source;
  std::cout << j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace) << std::endl;
}

// From a live server: its server info, its model definitions, then frames.
int DumpLive(const DumpOptions& o) {
  mocap::NatNetClientOptions c;
  c.server = o.server;
  c.command_port = static_cast<uint16_t>(o.command_port);
  c.multicast = !o.unicast;
  if (o.data_port >= 0) c.data_port = static_cast<uint16_t>(o.data_port);
  c.timeout_s = o.timeout_s;
  mocap::NatNetClient client(c);
  const std::string source = fmt::format("{}:{}", o.server, o.command_port);
  PrintLine(natnet::ToJson({natnet::MessageId::kServerInfo, client.server()}), source);
  PrintLine(natnet::ToJson({natnet::MessageId::kModelDef, client.RequestModelDefinitions()}),
            source);
  for (int n = 0; o.frames == 0 || n < o.frames; ++n) {
    auto frame = client.NextFrame(o.timeout_s);
    if (!frame)
      throw WorldError(fmt::format(
          "NatNet client: no frame of data from {} within {} s (data port {}{})", source,
          o.timeout_s, client.data_port(), o.unicast ? ", unicast" : ", multicast"));
    PrintLine(natnet::ToJson({natnet::MessageId::kFrameOfData, std::move(*frame)},
                             client.server().clock_frequency_hz),
              source);
  }
  return 0;
}

// The frames a lab run recorded (lab_session.jsonl.gz), as it took them.
int DumpSession(const DumpOptions& o) {
  long frames = 0;
  lab::ForEachSessionFrame(o.session, [&](double t_s, const natnet::FrameOfData& frame) {
    nlohmann::json j = natnet::ToJson({natnet::MessageId::kFrameOfData, frame});
    j["session_time_s"] = t_s;
    j["source"] = "session";
    std::cout << j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace) << '\n';
    ++frames;
  });
  std::cerr << fmt::format("{}: {} frames of data\n", o.session, frames);
  return 0;
}

// Datagrams whose id NatNet does not have, per id: how many, and the first.
struct UnknownIds {
  struct Seen {
    long count = 0;
    size_t first = 0;  // its datagram, from 1
  };
  std::map<uint16_t, Seen> ids;
  void Add(uint16_t id, size_t datagram) {
    Seen& s = ids[id];
    if (s.count++ == 0) s.first = datagram;
  }
  // One warning per id, after the dump.
  void Warn(const std::string& pcap) const {
    for (const auto& [id, s] : ids)
      std::cerr << fmt::format(
          "intman: warning: {}: {} datagram{} of message id {} (first: UDP datagram {}), which "
          "is not a NatNet message id: left out\n",
          pcap, s.count, s.count == 1 ? "" : "s", id, s.first);
  }
};

// Datagram `i` (from 0) of the capture decoded, or nothing when it does not
// decode and --skip-bad says to warn and go on (an InputError without it).
std::optional<natnet::Packet> DecodeDatagram(const DumpOptions& o, size_t i,
                                             const mocap::CapturedDatagram& d,
                                             const natnet::Version& version) {
  try {
    return natnet::Decode(d.payload, version);
  } catch (const natnet::NatNetError& e) {
    const std::string where =
        fmt::format("{}: UDP datagram {} ({}:{} -> {}:{}, {} bytes)", o.pcap, i + 1,
                    mocap::Ipv4String(d.source_ip), d.source_port,
                    mocap::Ipv4String(d.destination_ip), d.destination_port, d.payload.size());
    if (!o.skip_bad) throw InputError(where + ": " + e.what());
    std::cerr << "intman: warning: " << where << ": " << e.what() << '\n';
    return std::nullopt;
  }
}

// The NatNet messages of a packet capture, in its order.
int DumpCapture(const DumpOptions& o) {
  natnet::Version version = natnet::kDefaultVersion;
  if (!o.natnet_version.empty()) version = ParseVersion(o.natnet_version);
  const mocap::Capture capture = mocap::ReadUdpCapture(o.pcap, static_cast<uint16_t>(o.port));
  std::optional<uint64_t> clock_hz;
  int bad = 0, frames = 0;
  UnknownIds unknown;
  for (size_t i = 0; i < capture.datagrams.size(); ++i) {
    const mocap::CapturedDatagram& d = capture.datagrams[i];
    const std::optional<natnet::Packet> decoded = DecodeDatagram(o, i, d, version);
    if (!decoded) {
      ++bad;
      continue;
    }
    const natnet::Packet& packet = *decoded;
    if (const auto* u = std::get_if<natnet::UnknownMessage>(&packet.message)) {
      unknown.Add(u->id, i + 1);
      continue;
    }
    if (const auto* info = std::get_if<natnet::ServerInfo>(&packet.message)) {
      version = info->natnet_version;  // the stream's version from here on
      clock_hz = info->clock_frequency_hz;
    }
    const bool frame = packet.id == natnet::MessageId::kFrameOfData;
    frames += frame;
    if (o.frames_only && !frame) continue;
    nlohmann::json j = natnet::ToJson(packet, clock_hz);
    j["capture_time_s"] = d.time_s;
    j["source"] = fmt::format("{}:{}", mocap::Ipv4String(d.source_ip), d.source_port);
    std::cout << j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace) << '\n';
  }
  unknown.Warn(o.pcap);
  std::cerr << fmt::format(
      "{}: {} packets, {} UDP datagrams{}, {} frames of data, {} undecodable, {} cut short by "
      "the capture\n",
      o.pcap, capture.packets, capture.datagrams.size(),
      o.port ? fmt::format(" on port {}", o.port) : "", frames, bad, capture.truncated);
  return bad == 0 ? 0 : 3;
}

int Dump(const DumpOptions& o) {
  if (o.pcap.empty() + o.server.empty() + o.session.empty() != 2)
    throw InputError("mocap dump: give one of --pcap FILE, --server ADDRESS, --session FILE");
  if (!o.session.empty()) return DumpSession(o);
  if (o.server.empty()) return DumpCapture(o);
  // A server that does not answer, or a socket that fails, is the world
  // failing: one line, status 1.
  try {
    return DumpLive(o);
  } catch (const InputError&) {
    throw;
  } catch (const WorldError&) {
    throw;
  } catch (const std::runtime_error& e) {
    throw WorldError(e.what());
  }
}

}  // namespace

MocapCommand AddMocapCommand(CLI::App& app) {
  auto o = std::make_shared<DumpOptions>();
  CLI::App* mocap = app.add_subcommand("mocap", "Motion capture (OptiTrack NatNet) tools");
  mocap->require_subcommand(1);
  CLI::App* dump = mocap->add_subcommand(
      "dump",
      "Decode the NatNet messages of a packet capture (pcap, pcapng), a recorded lab session or "
      "a live server as JSON lines, one per message, its \"type\" naming it: every message id "
      "of NatNet 3.0 to 4.1 (frame, model_definitions, server_info, connect, discovery, "
      "echo_request, echo_response, request, response, message_string, keep_alive, disconnect, "
      "disconnect_by_timeout, frame_request, model_definitions_request, unrecognized_request). "
      "A datagram of an id NatNet does not have is left out, with one warning per id and its "
      "count; one that does not decode is an error (exit status 2) naming the capture and the "
      "datagram");
  dump->add_option("--pcap", o->pcap, "Packet capture to read (e.g. from tcpdump or Wireshark)")
      ->check(CLI::ExistingFile);
  dump->add_option("--session", o->session,
                   "Or: the frames of a recorded lab session (a lab run's lab_session.jsonl.gz), "
                   "with the time the run took each");
  dump->add_option("--server", o->server,
                   "Or: connect to this NatNet server (Motive's IPv4 address)");
  dump->add_option("--command-port", o->command_port, "The server's command port")
      ->check(CLI::Range(1, 65535))
      ->capture_default_str();
  dump->add_option("--data-port", o->data_port,
                   "Port to receive frames on (default: the server's; 0: any free one)")
      ->check(CLI::Range(0, 65535));
  dump->add_flag("--unicast", o->unicast, "Unicast (with keep-alives) instead of multicast");
  dump->add_option("--frames", o->frames, "Stop after this many frames (0: until interrupted)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  dump->add_option("--timeout", o->timeout_s,
                   "Seconds to wait for each answer and frame, in (0, 3600]")
      ->check(CLI::Validator(
          [](std::string& text) -> std::string {
            const double v = std::strtod(text.c_str(), nullptr);
            return v > 0 && v <= 3600 ? "" : "must be a number of seconds in (0, 3600]";
          },
          "SECONDS"))
      ->capture_default_str();
  dump->add_option("--port", o->port, "Only UDP datagrams from or to this port (0: all)")
      ->check(CLI::Range(0, 65535))
      ->capture_default_str();
  dump->add_option("--natnet-version", o->natnet_version,
                   "NatNet version of the stream until a server info message gives it "
                   "(default 3.0)");
  dump->add_flag("--frames-only", o->frames_only, "Print frames of data only");
  dump->add_flag("--skip-bad", o->skip_bad,
                 "Warn about each datagram that does not decode (a truncated or corrupted "
                 "message, one read at the wrong NatNet version, UDP that is not NatNet) and go "
                 "on (exit status 3 if any)");
  return {mocap, [o] { return Dump(*o); }};
}

}  // namespace intman
