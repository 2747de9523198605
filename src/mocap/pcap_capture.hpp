#pragma once
// The UDP datagrams of a packet capture (pcap or pcapng, read with libpcap):
// for replaying a recorded NatNet session through the decoder.
//
// Link types read: Ethernet (with 802.1Q tags), Linux cooked (SLL and SLL2),
// raw IPv4 and BSD loopback. IPv4 only (NatNet has no IPv6); fragments other
// than a datagram's first are left out, as are truncated captures of a
// datagram (the capture's snap length cut it), which are counted.
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace intman::mocap {

struct CapturedDatagram {
  double time_s = 0.0;                         // capture timestamp (seconds since the epoch)
  uint32_t source_ip = 0, destination_ip = 0;  // host order
  uint16_t source_port = 0, destination_port = 0;
  std::vector<uint8_t> payload;
};

struct Capture {
  std::vector<CapturedDatagram> datagrams;  // in capture order
  int packets = 0;                          // every packet of the file
  int not_udp = 0;                          // other protocols, other link types, later fragments
  int truncated = 0;                        // UDP datagrams cut short by the snap length
};

// Every UDP datagram of the capture, to `port` (either direction) when it is
// not 0. Throws InputError naming the file for a file libpcap cannot read.
Capture ReadUdpCapture(const std::filesystem::path& file, uint16_t port = 0);

std::string Ipv4String(uint32_t host_order);

}  // namespace intman::mocap
