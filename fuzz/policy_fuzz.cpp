// libFuzzer target: any bytes as a learned policy file. std::invalid_argument
// (one line naming the field) is the expected answer to bad bytes; anything
// else (a crash, a sanitizer report, another exception) is a bug. A file that
// parses is evaluated once, so that what the loader accepts can be run.
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>

#include "intman/learned_policy.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  try {
    const intman::LearnedPolicyModel m =
        intman::ParseLearnedPolicy(std::string(reinterpret_cast<const char*>(data), size), "fuzz");
    intman::FeatureVector f{};
    f.fill(0.5);
    if (m.Indices({f}).size() != 1) __builtin_trap();
  } catch (const std::invalid_argument&) {
  }
  return 0;
}
