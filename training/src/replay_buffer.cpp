// Replay buffer files (replay_buffer.hpp).
#include "replay_buffer.hpp"

#include <zlib.h>

#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "training_files.hpp"

namespace intman::training {
namespace {

using nlohmann::json;

constexpr char kMagic[4] = {'I', 'M', 'R', 'B'};
constexpr uint32_t kMaxHeaderBytes = 1 << 20;

uint32_t Crc32(const std::string& bytes, size_t n) {
  uLong crc = crc32(0L, Z_NULL, 0);
  size_t done = 0;
  while (done < n) {  // zlib takes uInt lengths
    const uInt chunk = static_cast<uInt>(std::min<size_t>(n - done, 1u << 30));
    crc = crc32(crc, reinterpret_cast<const Bytef*>(bytes.data() + done), chunk);
    done += chunk;
  }
  return static_cast<uint32_t>(crc);
}

void PutU32(std::string& out, uint32_t v) {
  for (int i = 0; i < 4; ++i) out.push_back(static_cast<char>((v >> (8 * i)) & 0xff));
}
void PutU16(std::string& out, uint16_t v) {
  out.push_back(static_cast<char>(v & 0xff));
  out.push_back(static_cast<char>(v >> 8));
}
void PutF32(std::string& out, float f) {
  uint32_t v;
  std::memcpy(&v, &f, 4);
  PutU32(out, v);
}

class Reader {
 public:
  Reader(const std::string& bytes, size_t end, std::string source)
      : b_(bytes), end_(end), source_(std::move(source)) {}
  void Need(size_t n, const char* what) const {
    if (end_ - pos_ < n) Fail(std::string("truncated in ") + what);
  }
  uint32_t U32(const char* what) {
    Need(4, what);
    return Raw32();
  }
  uint16_t U16() {
    uint16_t v = static_cast<uint16_t>(static_cast<uint8_t>(b_[pos_]) |
                                       (static_cast<uint8_t>(b_[pos_ + 1]) << 8));
    pos_ += 2;
    return v;
  }
  float F32() {
    const uint32_t v = Raw32();
    float f;
    std::memcpy(&f, &v, 4);
    return f;
  }
  uint8_t U8() { return static_cast<uint8_t>(b_[pos_++]); }
  std::string Bytes(size_t n, const char* what) {
    Need(n, what);
    std::string s = b_.substr(pos_, n);
    pos_ += n;
    return s;
  }
  size_t left() const { return end_ - pos_; }
  [[noreturn]] void Fail(const std::string& problem) const {
    throw std::invalid_argument(source_ + ": " + problem);
  }

 private:
  // The little-endian u32 at the cursor, which moves on (the caller checks the bounds).
  uint32_t Raw32() {
    uint32_t v = 0;
    for (int i = 0; i < 4; ++i)
      v |= static_cast<uint32_t>(static_cast<uint8_t>(b_[pos_ + i])) << (8 * i);
    pos_ += 4;
    return v;
  }
  const std::string& b_;
  size_t end_;
  size_t pos_ = 0;
  std::string source_;
};

json HeaderJson(const ReplayHeader& h) {
  return {{"scenario", h.scenario},
          {"rates", h.rates},
          {"feature_layout", h.feature_layout},
          {"n_r", h.n_r},
          {"feature_divisors", h.scales.divisor},
          {"reward", h.reward},
          {"seed", h.seed},
          {"count", h.count}};
}

ReplayHeader HeaderOf(const std::string& text, const Reader& rd) {
  json j;
  try {
    j = json::parse(text);
  } catch (const json::exception&) {
    rd.Fail("header: not JSON");
  }
  ReplayHeader h;
  try {
    h.scenario = j.at("scenario").get<std::string>();
    h.rates = j.at("rates").get<std::vector<double>>();
    h.feature_layout = j.at("feature_layout").get<std::string>();
    h.n_r = j.at("n_r").get<int>();
    const auto d = j.at("feature_divisors").get<std::vector<double>>();
    if (d.size() != kFeatureCount) rd.Fail("header: feature_divisors: not 10 numbers");
    for (int i = 0; i < kFeatureCount; ++i) {
      if (!(d[i] > 0)) rd.Fail("header: feature_divisors: must be > 0");
      h.scales.divisor[i] = d[i];
    }
    h.reward = j.at("reward").get<std::string>();
    h.seed = j.at("seed").get<uint64_t>();
    h.count = j.at("count").get<long>();
  } catch (const json::exception& e) {
    std::string what = e.what();
    rd.Fail("header: " + what.substr(0, what.find('\n')));
  }
  try {
    h.scales.layout = FeatureLayoutOf(h.feature_layout);
  } catch (const std::invalid_argument& e) {
    rd.Fail(std::string("header: feature_layout: ") + e.what());
  }
  if (h.n_r < 1 || h.n_r > 10000) rd.Fail("header: n_r: not in 1 ... 10000");
  if (h.count < 0) rd.Fail("header: count: negative");
  return h;
}

size_t RecordBytes(int n_r) {
  return 4 * (2 * static_cast<size_t>(n_r) * kFeatureCount + n_r + 1) + 2 + 2 + 1;
}

}  // namespace

bool ReplayHeader::SameLayout(const ReplayHeader& o) const {
  // The junction features read any junction: a family's buffers merge.
  const bool any_junction = scales.layout == FeatureLayout::kJunction;
  return (scenario == o.scenario || any_junction) && feature_layout == o.feature_layout &&
         n_r == o.n_r && scales == o.scales && reward == o.reward;
}

std::string SerializeReplayBuffer(const ReplayBuffer& buffer) {
  ReplayHeader h = buffer.header;
  h.count = static_cast<long>(buffer.transitions.size());
  const std::string header = HeaderJson(h).dump();
  const size_t width = static_cast<size_t>(h.n_r) * kFeatureCount;
  std::string out(kMagic, 4);
  PutU32(out, kReplayBufferVersion);
  PutU32(out, static_cast<uint32_t>(header.size()));
  out += header;
  out.reserve(out.size() + buffer.transitions.size() * RecordBytes(h.n_r) + 4);
  for (const Transition& t : buffer.transitions) {
    if (t.state.size() != width || t.next_state.size() != width ||
        t.action.size() != static_cast<size_t>(h.n_r))
      throw std::logic_error("replay buffer: a transition of another N_r");
    for (float f : t.state) PutF32(out, f);
    for (float f : t.action) PutF32(out, f);
    PutF32(out, t.reward);
    for (float f : t.next_state) PutF32(out, f);
    PutU16(out, t.n_real);
    PutU16(out, t.n_real_next);
    out.push_back(t.done ? 1 : 0);
  }
  PutU32(out, Crc32(out, out.size()));
  return out;
}

ReplayBuffer ParseReplayBuffer(const std::string& bytes, const std::string& source) {
  if (bytes.size() < 4 || std::memcmp(bytes.data(), kMagic, 4) != 0)
    throw std::invalid_argument(source + ": not a replay buffer (no IMRB magic)");
  if (bytes.size() < 16) throw std::invalid_argument(source + ": truncated");
  const size_t body = bytes.size() - 4;
  Reader crc_rd(bytes, bytes.size(), source);
  Reader rd(bytes, body, source);
  rd.Bytes(4, "magic");
  const uint32_t version = rd.U32("version");
  if (version != kReplayBufferVersion)
    rd.Fail("version " + std::to_string(version) + " of the format; this build reads " +
            std::to_string(kReplayBufferVersion));
  const uint32_t header_bytes = rd.U32("header size");
  if (header_bytes > kMaxHeaderBytes) rd.Fail("header: larger than 1 MiB");
  const std::string header_text = rd.Bytes(header_bytes, "header");
  ReplayBuffer buffer;
  buffer.header = HeaderOf(header_text, rd);
  const size_t record = RecordBytes(buffer.header.n_r);
  const size_t want = static_cast<size_t>(buffer.header.count);
  if (rd.left() / record < want || rd.left() != want * record)
    rd.Fail("holds " + std::to_string(rd.left()) + " bytes of records where the header's count " +
            std::to_string(want) + " needs " + std::to_string(want * record) +
            " (truncated or corrupted)");
  uint32_t stored = 0;
  for (int i = 0; i < 4; ++i)
    stored |= static_cast<uint32_t>(static_cast<uint8_t>(bytes[body + i])) << (8 * i);
  if (stored != Crc32(bytes, body)) rd.Fail("CRC-32 mismatch (corrupted)");
  const size_t width = static_cast<size_t>(buffer.header.n_r) * kFeatureCount;
  buffer.transitions.resize(want);
  for (Transition& t : buffer.transitions) {
    t.state.resize(width);
    t.action.resize(static_cast<size_t>(buffer.header.n_r));
    t.next_state.resize(width);
    for (float& f : t.state) f = rd.F32();
    for (float& f : t.action) f = rd.F32();
    t.reward = rd.F32();
    for (float& f : t.next_state) f = rd.F32();
    t.n_real = rd.U16();
    t.n_real_next = rd.U16();
    const uint8_t done = rd.U8();
    if (done > 1) rd.Fail("a record's done flag is not 0 or 1");
    t.done = done == 1;
    if (t.n_real < 1 || t.n_real > buffer.header.n_r || t.n_real_next > buffer.header.n_r)
      rd.Fail("a record's robot count is outside 1 ... n_r");
  }
  return buffer;
}

void SaveReplayBuffer(const ReplayBuffer& buffer, const std::string& path) {
  WriteFileAtomically(path, SerializeReplayBuffer(buffer));
}

ReplayBuffer LoadReplayBuffer(const std::string& path) {
  return ParseReplayBuffer(ReadWholeFile(path), path);
}

ReplayBuffer MergeReplayBuffers(const std::vector<ReplayBuffer>& buffers,
                                const std::vector<std::string>& names) {
  if (buffers.empty()) throw std::invalid_argument("merge: no buffer given");
  ReplayBuffer out;
  out.header = buffers.front().header;
  out.header.rates.clear();
  for (size_t i = 0; i < buffers.size(); ++i) {
    const ReplayHeader& h = buffers[i].header;
    if (!h.SameLayout(out.header))
      throw std::invalid_argument(names[i] +
                                  ": another scenario, N_r, feature scaling or reward than " +
                                  names[0] + "; buffers of one layout merge");
    for (double r : h.rates) out.header.rates.push_back(r);
    if (i > 0 && h.scenario != buffers[i - 1].header.scenario)
      out.header.scenario += "+" + h.scenario;  // a family's, in the buffers' order
    out.transitions.insert(out.transitions.end(), buffers[i].transitions.begin(),
                           buffers[i].transitions.end());
  }
  out.header.count = static_cast<long>(out.transitions.size());
  return out;
}

}  // namespace intman::training
