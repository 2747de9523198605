// libFuzzer target: any bytes as a NatNet datagram, at each NatNet version
// the decoder reads. A NatNetError is the expected answer to bad bytes;
// anything else (a crash, a sanitizer report, another exception) is a bug.
#include <cstddef>
#include <cstdint>

#include "mocap/natnet.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using intman::natnet::Version;
  for (const Version v : {Version{3, 0, 0, 0}, Version{4, 0, 0, 0}, Version{4, 1, 0, 0}}) {
    try {
      intman::natnet::Decode({data, size}, v);
    } catch (const intman::natnet::NatNetError&) {
    }
  }
  return 0;
}
