// libFuzzer target: any bytes as a robot-link stream, through the frame
// reader and the decoder; a frame that decodes must encode back to itself.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>

#include "link_protocol.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace intman_link;
  FrameReader reader;
  for (size_t i = 0; i < size; ++i) {
    if (!reader.Push(data[i]) || reader.overflowed()) continue;
    Message m;
    if (Decode(reader.frame(), reader.size(), &m) != kOk) continue;
    uint8_t again[kMaxFrameSize];
    const size_t n = Encode(m, again, sizeof(again));
    if (n != reader.size() + 1 || std::memcmp(again, reader.frame(), reader.size()) != 0)
      std::abort();
  }
  return 0;
}
