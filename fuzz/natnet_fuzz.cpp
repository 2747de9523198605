// libFuzzer target: any bytes as a NatNet datagram, at each NatNet version
// the decoder reads. A NatNetError is the expected answer to bad bytes;
// anything else (a crash, a sanitizer report, another exception) is a bug.
// What decodes is also printed as `intman mocap dump` prints it, and written
// back by the encoder, which must give a datagram that decodes again.
#include <cstddef>
#include <cstdint>
#include <stdexcept>

#include "mocap/natnet.hpp"
#include "mocap/natnet_encode.hpp"
#include "mocap/natnet_json.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using intman::natnet::Version;
  for (const Version v : {Version{3, 0, 0, 0}, Version{4, 0, 0, 0}, Version{4, 1, 0, 0}}) {
    intman::natnet::Packet p;
    try {
      p = intman::natnet::Decode({data, size}, v);
    } catch (const intman::natnet::NatNetError&) {
      continue;
    }
    (void)intman::natnet::ToJson(p, 1000000)
        .dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
    std::vector<uint8_t> again;
    try {
      again = intman::natnet::Encode(p, v);
    } catch (const std::invalid_argument&) {  // a description it cannot write
      continue;
    } catch (const std::length_error&) {  // re-encoded over 64 KiB
      continue;
    }
    (void)intman::natnet::Decode(again, v);  // a NatNetError here is a bug: it escapes
  }
  return 0;
}
