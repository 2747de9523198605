#pragma once
// Replay buffers of the MDP of §IV.A (docs/design.md §8.3): one tuple (s, a, R, s') per
// coordinated phase, in a versioned binary file that names what it holds, so
// that a buffer of another scenario layout is refused rather than misread.
//
// File layout (little-endian):
//   "IMRB"            4 bytes, the magic
//   u32 version       kReplayBufferVersion
//   u32 header_bytes  then that many bytes of JSON: ReplayHeader
//   records           header.count of them, each
//                       f32 state[n_r * 10], f32 action[n_r], f32 reward,
//                       f32 next_state[n_r * 10], u16 n_real, u16 n_real_next,
//                       u8 done
//   u32 crc32         zlib's CRC-32 of every byte before it
#include <cstdint>
#include <string>
#include <vector>

#include "intman/robot_features.hpp"

namespace intman::training {

inline constexpr uint32_t kReplayBufferVersion = 1;

struct ReplayHeader {
  std::string scenario;                            // the scenario's name
  std::vector<double> rates;                       // robots/lane/s the phases were collected at
  std::string feature_layout = FeatureLayoutId();  // scales.layout's id
  int n_r = 0;
  FeatureScales scales;
  std::string reward = "paper-14";  // the reward's definition (collector.hpp)
  uint64_t seed = 0;                // the collection's seed
  long count = 0;                   // tuples that follow
  // Everything but count must match for two buffers to merge.
  bool SameLayout(const ReplayHeader& o) const;
};

struct Transition {
  std::vector<float> state;       // n_r x 10, scaled, padded with pseudo robots
  std::vector<float> action;      // n_r: the indices acted on (pseudo robots 0)
  float reward = 0;               // (14)
  std::vector<float> next_state;  // s' (pseudo robots only when done)
  uint16_t n_real = 0, n_real_next = 0;
  bool done = false;  // no next phase in the stream
};

struct ReplayBuffer {
  ReplayHeader header;
  std::vector<Transition> transitions;
};

// Writes `buffer` to `path` through a temporary file renamed into place, so
// that a crash leaves no half-written buffer. Throws std::runtime_error.
void SaveReplayBuffer(const ReplayBuffer& buffer, const std::string& path);
// Throws std::invalid_argument, one line naming the file and the problem, for
// a file that is not a replay buffer, of another version or feature layout,
// truncated or corrupted (its CRC).
ReplayBuffer LoadReplayBuffer(const std::string& path);
// The same from bytes in memory (`source` names them in errors): the fuzzer's entry.
ReplayBuffer ParseReplayBuffer(const std::string& bytes, const std::string& source);
std::string SerializeReplayBuffer(const ReplayBuffer& buffer);

// The buffers' tuples in one buffer, in the order given; its rates are the
// union of theirs. Throws std::invalid_argument when their layouts differ.
ReplayBuffer MergeReplayBuffers(const std::vector<ReplayBuffer>& buffers,
                                const std::vector<std::string>& names);

}  // namespace intman::training
