#include "mocap/pcap_capture.hpp"

#include <pcap/pcap.h>

#include <memory>

#include <fmt/format.h>

#include "util/input_error.hpp"

namespace intman::mocap {
namespace {

uint16_t Be16(const uint8_t* p) { return static_cast<uint16_t>(p[0] << 8 | p[1]); }
uint32_t Be32(const uint8_t* p) {
  return static_cast<uint32_t>(p[0]) << 24 | static_cast<uint32_t>(p[1]) << 16 |
         static_cast<uint32_t>(p[2]) << 8 | p[3];
}

// Where the IPv4 header starts in a frame of the link type, or -1 (not IPv4).
long Ipv4Offset(int link, const uint8_t* d, size_t n) {
  switch (link) {
    case DLT_EN10MB: {
      size_t at = 12;
      while (at + 2 <= n) {
        const uint16_t type = Be16(d + at);
        if (type == 0x8100 || type == 0x88a8) {  // VLAN tag
          at += 4;
          continue;
        }
        return type == 0x0800 ? static_cast<long>(at + 2) : -1;
      }
      return -1;
    }
    case DLT_LINUX_SLL:
      return n >= 16 && Be16(d + 14) == 0x0800 ? 16 : -1;
    case DLT_LINUX_SLL2:
      return n >= 20 && Be16(d) == 0x0800 ? 20 : -1;
    case DLT_RAW:
    case DLT_IPV4:
      return 0;
    case DLT_NULL:
    case DLT_LOOP:  // a 4-byte address family, 2 for IPv4 in either byte order
      return n >= 4 && (d[0] == 2 || d[3] == 2) ? 4 : -1;
    default:
      return -1;
  }
}

}  // namespace

std::string Ipv4String(uint32_t a) {
  return fmt::format("{}.{}.{}.{}", a >> 24, (a >> 16) & 0xff, (a >> 8) & 0xff, a & 0xff);
}

Capture ReadUdpCapture(const std::filesystem::path& file, uint16_t port) {
  char error[PCAP_ERRBUF_SIZE] = {};
  std::unique_ptr<pcap_t, decltype(&pcap_close)> pcap(
      pcap_open_offline_with_tstamp_precision(file.c_str(), PCAP_TSTAMP_PRECISION_MICRO, error),
      &pcap_close);
  if (!pcap)
    throw InputError(fmt::format("{}: not a readable packet capture ({})", file.string(), error));
  const int link = pcap_datalink(pcap.get());
  Capture out;
  pcap_pkthdr* header = nullptr;
  const u_char* data = nullptr;
  int rc = 0;
  while ((rc = pcap_next_ex(pcap.get(), &header, &data)) == 1) {
    ++out.packets;
    const size_t n = header->caplen;
    const long ip = Ipv4Offset(link, data, n);
    if (ip < 0 || n < static_cast<size_t>(ip) + 20 || (data[ip] >> 4) != 4) {
      ++out.not_udp;
      continue;
    }
    const uint8_t* h = data + ip;
    const size_t ihl = static_cast<size_t>(h[0] & 0x0f) * 4;
    const uint16_t fragment = Be16(h + 6);
    if (ihl < 20 || h[9] != 17 || (fragment & 0x1fff) != 0) {  // not UDP, or a later fragment
      ++out.not_udp;
      continue;
    }
    const size_t udp = static_cast<size_t>(ip) + ihl;
    if (n < udp + 8) {
      ++out.truncated;
      continue;
    }
    const uint8_t* u = data + udp;
    const uint16_t udp_length = Be16(u + 4);
    if (udp_length < 8) {
      ++out.not_udp;
      continue;
    }
    CapturedDatagram d;
    d.source_port = Be16(u);
    d.destination_port = Be16(u + 2);
    if (port != 0 && d.source_port != port && d.destination_port != port) continue;
    if (n < udp + udp_length || (fragment & 0x2000) != 0) {  // cut short, or more fragments follow
      ++out.truncated;
      continue;
    }
    d.time_s =
        static_cast<double>(header->ts.tv_sec) + 1e-6 * static_cast<double>(header->ts.tv_usec);
    d.source_ip = Be32(h + 12);
    d.destination_ip = Be32(h + 16);
    d.payload.assign(u + 8, u + udp_length);
    out.datagrams.push_back(std::move(d));
  }
  if (rc == PCAP_ERROR)
    throw InputError(
        fmt::format("{}: packet {}: {}", file.string(), out.packets + 1, pcap_geterr(pcap.get())));
  return out;
}

}  // namespace intman::mocap
