// libFuzzer target: any bytes as a recorded lab session (lab_session.jsonl.gz,
// gzip or plain), read as a replay reads it. InputError (one line naming the
// file and line) is the expected answer to bad bytes; anything else (a crash,
// a sanitizer report, another exception) is a bug. The session is read from a
// file, as zlib reads it: one per process, rewritten for each input.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <fstream>
#include <string>

#include "lab/lab_session.hpp"
#include "util/input_error.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const std::string file = "/tmp/intman-session-fuzz-" + std::to_string(getpid());
  {
    std::ofstream out(file, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  }
  try {
    const intman::lab::SessionStats s = intman::lab::ScanSession(file);
    if (s.events < 0) __builtin_trap();
  } catch (const intman::InputError&) {
  }
  return 0;
}
