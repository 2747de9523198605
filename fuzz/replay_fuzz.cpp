// libFuzzer target: any bytes as a replay buffer file. std::invalid_argument
// (one line naming the problem) is the expected answer to bad bytes; anything
// else is a bug. Every input is tried twice: as it is, and with its last four
// bytes replaced by the CRC-32 of the rest, so that the records behind the
// checksum are fuzzed too.
#include <zlib.h>

#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>

#include "replay_buffer.hpp"

namespace {
void Parse(const std::string& bytes) {
  try {
    intman::training::ParseReplayBuffer(bytes, "fuzz");
  } catch (const std::invalid_argument&) {
  }
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::string bytes(reinterpret_cast<const char*>(data), size);
  Parse(bytes);
  if (bytes.size() >= 4) {
    const size_t body = bytes.size() - 4;
    const uint32_t crc = static_cast<uint32_t>(
        crc32(0L, reinterpret_cast<const Bytef*>(bytes.data()), static_cast<uInt>(body)));
    for (int i = 0; i < 4; ++i) bytes[body + i] = static_cast<char>((crc >> (8 * i)) & 0xff);
    Parse(bytes);
  }
  return 0;
}
