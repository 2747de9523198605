#include "cli/mocap_command.hpp"

#include <CLI/CLI.hpp>

#include <charconv>
#include <iostream>
#include <memory>
#include <string>

#include <fmt/format.h>

#include "mocap/natnet.hpp"
#include "mocap/natnet_json.hpp"
#include "mocap/pcap_capture.hpp"
#include "util/input_error.hpp"

namespace intman {
namespace {

struct DumpOptions {
  std::string pcap;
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

int Dump(const DumpOptions& o) {
  natnet::Version version = natnet::kDefaultVersion;
  if (!o.natnet_version.empty()) version = ParseVersion(o.natnet_version);
  const mocap::Capture capture = mocap::ReadUdpCapture(o.pcap, static_cast<uint16_t>(o.port));
  std::optional<uint64_t> clock_hz;
  int bad = 0, frames = 0;
  for (size_t i = 0; i < capture.datagrams.size(); ++i) {
    const mocap::CapturedDatagram& d = capture.datagrams[i];
    natnet::Packet packet;
    try {
      packet = natnet::Decode(d.payload, version);
    } catch (const natnet::NatNetError& e) {
      const std::string where =
          fmt::format("{}: UDP datagram {} ({}:{} -> {}:{}, {} bytes)", o.pcap, i + 1,
                      mocap::Ipv4String(d.source_ip), d.source_port,
                      mocap::Ipv4String(d.destination_ip), d.destination_port, d.payload.size());
      if (!o.skip_bad) throw InputError(where + ": " + e.what());
      std::cerr << "intman: warning: " << where << ": " << e.what() << '\n';
      ++bad;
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
  std::cerr << fmt::format(
      "{}: {} packets, {} UDP datagrams{}, {} frames of data, {} undecodable, {} cut short by "
      "the capture\n",
      o.pcap, capture.packets, capture.datagrams.size(),
      o.port ? fmt::format(" on port {}", o.port) : "", frames, bad, capture.truncated);
  return bad == 0 ? 0 : 3;
}

}  // namespace

MocapCommand AddMocapCommand(CLI::App& app) {
  auto o = std::make_shared<DumpOptions>();
  CLI::App* mocap = app.add_subcommand("mocap", "Motion capture (OptiTrack NatNet) tools");
  mocap->require_subcommand(1);
  CLI::App* dump = mocap->add_subcommand(
      "dump", "Decode the NatNet messages of a packet capture (pcap, pcapng) as JSON lines");
  dump->add_option("--pcap", o->pcap, "Packet capture to read (e.g. from tcpdump or Wireshark)")
      ->required()
      ->check(CLI::ExistingFile);
  dump->add_option("--port", o->port, "Only UDP datagrams from or to this port (0: all)")
      ->check(CLI::Range(0, 65535))
      ->capture_default_str();
  dump->add_option("--natnet-version", o->natnet_version,
                   "NatNet version of the stream until a server info message gives it "
                   "(default 3.0)");
  dump->add_flag("--frames-only", o->frames_only, "Print frames of data only");
  dump->add_flag("--skip-bad", o->skip_bad,
                 "Warn about undecodable datagrams and go on (exit status 3 if any)");
  return {mocap, [o] { return Dump(*o); }};
}

}  // namespace intman
