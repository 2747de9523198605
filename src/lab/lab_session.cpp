#include "lab/lab_session.hpp"

#include <fmt/format.h>
#include <zlib.h>

#include <algorithm>
#include <nlohmann/json.hpp>
#include <optional>
#include <span>
#include <stdexcept>

#include "mocap/natnet_encode.hpp"
#include "util/hex.hpp"
#include "util/input_error.hpp"

namespace intman::lab {
namespace {

using nlohmann::json;
using nlohmann::ordered_json;  // written in the order the header documents

constexpr const char* kFormat = "intman-lab-session";
constexpr int kVersion = 1;
constexpr natnet::Version kFrameVersion{4, 1, 0, 0};

// ordered_json to write, json to compare with what a header holds.
template <class Json>
Json IdentityJson(const SessionIdentity& id) {
  return {{"scenario", id.scenario},
          {"policy", id.policy},
          {"seed", id.seed},
          {"step_s", id.step_s},
          {"lab_config", id.lab_config},
          {"duration_s", id.duration_s},
          {"drain_limit_s", id.drain_limit_s}};
}

// What sets a key of the identity, for the message that asks for it.
std::string OptionOf(const std::string& key) {
  if (key == "duration_s") return "--duration";
  if (key == "drain_limit_s") return "timing.drain_limit_s";
  if (key == "step_s") return "--sim-step";
  if (key == "scenario" || key == "policy" || key == "seed") return "--" + key;
  return "options";
}

// Keys of the identity that older sessions do not have.
bool AddedLater(const std::string& key) { return key == "duration_s" || key == "drain_limit_s"; }

// Lines of a gzip file (or of a plain one: zlib reads either).
class GzLines {
 public:
  explicit GzLines(const std::string& path) : path_(path), file_(gzopen(path.c_str(), "rb")) {
    if (!file_) ThrowInputError(path_, "cannot open");
  }
  ~GzLines() {
    if (file_) gzclose(file_);
  }
  GzLines(const GzLines&) = delete;
  GzLines& operator=(const GzLines&) = delete;
  // The next line, without its newline; false at the end. Throws InputError
  // for a file that zlib cannot read to its end (truncated, corrupted).
  bool Next(std::string& line) {
    line.clear();
    char buffer[1 << 16];
    while (gzgets(file_, buffer, sizeof(buffer))) {
      line += buffer;
      if (!line.empty() && line.back() == '\n') {
        line.pop_back();
        return true;
      }
    }
    int code = Z_OK;
    const char* why = gzerror(file_, &code);
    if (code != Z_OK && code != Z_STREAM_END)
      ThrowInputError(path_, fmt::format("truncated or corrupted ({})", why ? why : "zlib"));
    return !line.empty();  // a last line without its newline
  }

 private:
  std::string path_;
  gzFile file_;
};

class RecordingTransport : public LabTransport {
 public:
  RecordingTransport(std::unique_ptr<LabTransport> live, const std::filesystem::path& file,
                     const SessionIdentity& identity)
      : live_(std::move(live)), path_(file), out_(gzopen(file.c_str(), "wb1")) {
    // Level 1: most of what level 9 saves, at a fraction of its time.
    if (!out_) throw std::runtime_error(fmt::format("{}: cannot write", path_.string()));
    Write({{"format", kFormat},
           {"version", kVersion},
           {"transport", live_->name()},
           {"clock", to_string(live_->clock())},
           {"natnet", kFrameVersion.str()},
           {"run", IdentityJson<ordered_json>(identity)}});
  }

  std::string name() const override { return live_->name(); }
  ClockKind clock() const override { return live_->clock(); }
  double Now() const override {
    const double t = live_->Now();
    Write({{"now", t}});
    return t;
  }
  void AdvanceTo(double t_s) override {
    Write({{"advance", t_s}});
    live_->AdvanceTo(t_s);
  }
  void SendToRobot(int robot, const std::vector<uint8_t>& datagram) override {
    Write({{"send", robot}, {"hex", ToHex(datagram)}});
    live_->SendToRobot(robot, datagram);
  }
  std::vector<LinkDatagram> ReceiveFromRobots() override {
    std::vector<LinkDatagram> got = live_->ReceiveFromRobots();
    ordered_json list = ordered_json::array();
    for (const LinkDatagram& d : got) list.push_back({d.robot, ToHex(d.bytes)});
    Write({{"recv", std::move(list)}});
    return got;
  }
  std::vector<natnet::FrameOfData> ReceiveFrames() override {
    std::vector<natnet::FrameOfData> got = live_->ReceiveFrames();
    ordered_json list = ordered_json::array();
    for (const natnet::FrameOfData& f : got) list.push_back(ToHex(EncodeFrame(f, kFrameVersion)));
    Write({{"frames", std::move(list)}});
    return got;
  }
  bool OperatorEStop(bool asked) override {
    const bool estop = live_->OperatorEStop(asked);
    if (estop) Write({{"estop", true}});
    return estop;
  }
  void MarkEndedEarly(const std::string& reason) override {
    live_->MarkEndedEarly(reason);
    Write({{"ended_early", reason}});
  }
  void Close() override {
    live_->Close();
    if (!out_) return;
    const int closed = gzclose(out_);
    out_ = nullptr;
    if (closed != Z_OK || failed_)
      throw std::runtime_error(fmt::format("{}: cannot write", path_.string()));
  }
  ~RecordingTransport() override {
    if (out_) gzclose(out_);
  }
  RecordingTransport(const RecordingTransport&) = delete;
  RecordingTransport& operator=(const RecordingTransport&) = delete;

 private:
  void Write(const ordered_json& event) const {
    if (!out_) return;
    std::string line = event.dump();
    line += '\n';
    if (gzwrite(out_, line.data(), static_cast<unsigned>(line.size())) !=
        static_cast<int>(line.size()))
      failed_ = true;
  }

  std::unique_ptr<LabTransport> live_;
  std::filesystem::path path_;
  gzFile out_;
  mutable bool failed_ = false;
};

// One event of the file.
struct Event {
  enum Kind { kNow, kAdvance, kSend, kRecv, kFrames, kEStop, kEndedEarly, kEnd } kind = kEnd;
  double t = 0.0;
  std::string reason;  // kEndedEarly
  int robot = 0;
  std::vector<uint8_t> bytes;
  std::vector<LinkDatagram> datagrams;
  std::vector<natnet::FrameOfData> frames;
};

const char* Describe(Event::Kind k) {
  switch (k) {
    case Event::kNow:
      return "reads the clock";
    case Event::kAdvance:
      return "lets the lab run";
    case Event::kSend:
      return "sends a datagram";
    case Event::kRecv:
      return "reads the robots' datagrams";
    case Event::kFrames:
      return "reads the mocap frames";
    case Event::kEStop:
      return "sees the operator's e-stop";
    case Event::kEndedEarly:
      return "ended early";
    case Event::kEnd:
      break;
  }
  return "ends";
}

// Where two datagrams first differ, and each from a few bytes before there.
std::string Difference(const std::vector<uint8_t>& run, const std::vector<uint8_t>& session) {
  size_t i = 0;
  while (i < run.size() && i < session.size() && run[i] == session[i]) ++i;
  const size_t from = i < 4 ? 0 : i - 4;
  auto part = [from](const std::vector<uint8_t>& b) {
    const size_t n = std::min<size_t>(b.size() - std::min(from, b.size()), 24);
    return (from > 0 ? "..." : "") + ToHex(std::span(b).subspan(std::min(from, b.size()), n)) +
           (from + n < b.size() ? "..." : "");
  };
  return fmt::format("from byte {} of {} on: the run's {}, the session's {}", i, session.size(),
                     part(run), part(session));
}

// A session file: its header, then its events one by one.
class SessionReader {
 public:
  explicit SessionReader(const std::string& path) : path_(path), in_(path) {
    std::string line;
    if (!in_.Next(line)) ThrowInputError(path_, "empty (not a lab session)");
    line_no_ = 1;
    try {
      header_ = json::parse(line);
    } catch (const json::exception&) {
      ThrowInputError(path_, "not a lab session (its first line is not JSON)");
    }
    const json& h = header_;
    if (!h.is_object() || !h.contains("format") || h["format"] != kFormat)
      ThrowInputError(path_, fmt::format("not a lab session (format is not '{}')", kFormat));
    if (!h.contains("version") || !h["version"].is_number_integer() ||
        h["version"].get<int64_t>() != kVersion)
      ThrowInputError(
          path_, fmt::format("session format version {}, this program reads {}",
                             h.contains("version") ? h["version"].dump() : "missing", kVersion));
    try {
      transport_ = h.at("transport").get<std::string>();
      const std::string clock = h.at("clock").get<std::string>();
      if (clock != "steady" && clock != "simulated")
        ThrowInputError(path_, "clock: '" + clock + "' is neither steady nor simulated");
      clock_ = clock == "steady" ? ClockKind::kSteady : ClockKind::kSimulated;
      const std::string natnet = h.at("natnet").get<std::string>();
      if (natnet != kFrameVersion.str())
        ThrowInputError(path_, "natnet: frames of NatNet " + natnet +
                                   ", this program writes and reads " + kFrameVersion.str());
      if (!h.at("run").is_object()) ThrowInputError(path_, "run: not an object");
    } catch (const json::exception& e) {
      ThrowInputError(path_, fmt::format("header: {}", e.what()));
    }
  }

  const std::string& path() const { return path_; }
  int line() const { return line_no_; }
  const std::string& transport() const { return transport_; }
  ClockKind clock() const { return clock_; }

  // Refused unless the session ran with these settings.
  void CheckIdentity(const SessionIdentity& identity) const {
    const json& run = header_.at("run");
    const json expected = IdentityJson<json>(identity);
    for (const auto& [key, value] : expected.items()) {
      if (run.contains(key) ? run[key] == value : AddedLater(key)) continue;
      if (key == "lab_config")
        ThrowInputError(path_,
                        "a session of another lab configuration than this run's (give the "
                        "configuration the session ran with)");
      ThrowInputError(
          path_,
          fmt::format("a session of {} {}, this run has {} (give the session's {})", key,
                      run.contains(key) ? run[key].dump() : "(none)", value.dump(), OptionOf(key)));
    }
  }

  // The next event (kEnd at the end). Throws InputError "FILE:LINE: ...".
  Event Next() {
    Event e;
    std::string line;
    if (!in_.Next(line)) return e;
    ++line_no_;
    json j;
    try {
      j = json::parse(line);
    } catch (const json::exception&) {
      Bad("not JSON (a truncated or corrupted session?)");
    }
    if (!j.is_object() || j.size() < 1) Bad("not an event");
    try {
      if (j.contains("now")) {
        e.kind = Event::kNow;
        e.t = j.at("now").get<double>();
      } else if (j.contains("advance")) {
        e.kind = Event::kAdvance;
        e.t = j.at("advance").get<double>();
      } else if (j.contains("send")) {
        e.kind = Event::kSend;
        e.robot = Robot(j.at("send"));
        e.bytes = Bytes(j.at("hex"));
      } else if (j.contains("recv")) {
        e.kind = Event::kRecv;
        if (!j.at("recv").is_array()) Bad("recv: expected a list");
        for (const json& d : j.at("recv")) {
          if (!d.is_array() || d.size() != 2) Bad("recv: expected [robot, hex] pairs");
          e.datagrams.push_back({Robot(d[0]), Bytes(d[1])});
        }
      } else if (j.contains("frames")) {
        e.kind = Event::kFrames;
        if (!j.at("frames").is_array()) Bad("frames: expected a list");
        for (const json& f : j.at("frames")) {
          natnet::Packet p;
          try {
            p = natnet::Decode(Bytes(f), kFrameVersion);
          } catch (const natnet::NatNetError& error) {
            Bad(fmt::format("frames: {}", error.what()));
          }
          auto* frame = std::get_if<natnet::FrameOfData>(&p.message);
          if (!frame) Bad("frames: a NatNet packet that is not a frame of data");
          e.frames.push_back(std::move(*frame));
        }
      } else if (j.contains("estop")) {
        e.kind = Event::kEStop;
      } else if (j.contains("ended_early")) {
        e.kind = Event::kEndedEarly;
        if (!j.at("ended_early").is_string()) Bad("ended_early: expected why, a string");
        e.reason = j.at("ended_early").get<std::string>();
      } else {
        Bad("an event of no known kind (now, advance, send, recv, frames, estop, ended_early)");
      }
    } catch (const json::exception& error) {
      Bad(error.what());
    }
    return e;
  }

 private:
  [[noreturn]] void Bad(const std::string& what) const {
    ThrowInputError(fmt::format("{}:{}", path_, line_no_), what);
  }
  // A robot's id: an integer of the link's one byte (a float would be cast
  // to int, undefined behaviour when out of range).
  int Robot(const json& id) const {
    if (!id.is_number_integer() || id.get<int64_t>() < 0 || id.get<int64_t>() > 255)
      Bad("expected a robot id (an integer from 0 to 255)");
    return id.get<int>();
  }
  std::vector<uint8_t> Bytes(const json& hex) const {
    if (!hex.is_string()) Bad("expected a hex string");
    auto bytes = FromHex(hex.get<std::string>());
    if (!bytes) Bad("not hex");
    return std::move(*bytes);
  }

  std::string path_;
  GzLines in_;
  int line_no_ = 0;
  json header_;
  std::string transport_;
  ClockKind clock_ = ClockKind::kSimulated;
};

class ReplayTransport : public LabTransport {
 public:
  ReplayTransport(const std::filesystem::path& file, const SessionIdentity& identity)
      : reader_(file.string()) {
    reader_.CheckIdentity(identity);
    Read();
  }

  std::string name() const override { return "replay of " + reader_.transport(); }
  ClockKind clock() const override { return reader_.clock(); }
  double Now() const override {
    if (!Take(Event::kNow)) return last_now_;
    last_now_ = next_.t;
    Read();
    return last_now_;
  }
  void AdvanceTo(double t_s) override {
    if (!Take(Event::kAdvance)) return;
    if (next_.t != t_s)
      Diverge(fmt::format("the run lets the lab run to {} s, the session to {} s", t_s, next_.t));
    Read();
  }
  void SendToRobot(int robot, const std::vector<uint8_t>& datagram) override {
    if (!Take(Event::kSend)) return;
    if (next_.robot != robot || next_.bytes != datagram)
      Diverge(
          next_.robot != robot
              ? fmt::format("the run sends robot {}, the session sent robot {}", robot, next_.robot)
              : fmt::format("the run sends robot {} another datagram, {}", robot,
                            Difference(datagram, next_.bytes)));
    Read();
  }
  std::vector<LinkDatagram> ReceiveFromRobots() override {
    if (!Take(Event::kRecv)) return {};
    std::vector<LinkDatagram> out = std::move(next_.datagrams);
    Read();
    return out;
  }
  std::vector<natnet::FrameOfData> ReceiveFrames() override {
    if (!Take(Event::kFrames)) return {};
    std::vector<natnet::FrameOfData> out = std::move(next_.frames);
    Read();
    return out;
  }
  // The recorded e-stop, whatever the operator does now.
  bool OperatorEStop(bool) override {
    if (diverged_ || next_.kind != Event::kEStop) return false;
    Read();
    return true;
  }
  // The run meets the session's early end where the backend looks for it
  // (after its start and after each step: where the run polled its interrupt).
  std::optional<std::string> EndedEarly() override {
    if (diverged_ || next_.kind != Event::kEndedEarly) return std::nullopt;
    std::string reason = next_.reason;
    Read();
    return reason;
  }
  void Close() override {
    if (diverged_ || next_.kind == Event::kEnd) return;
    Diverge(fmt::format("the run has ended, the session goes on (it {})", Describe(next_.kind)));
  }

 private:
  // Whether the next event is of `kind` (and to be played); a mismatch
  // diverges. After a divergence nothing is played: the shutdown that follows
  // runs on quietly, and the first error is the one reported.
  bool Take(Event::Kind kind) const {
    if (diverged_) return false;
    if (next_.kind == Event::kEndedEarly)
      Diverge(fmt::format("the session ended early here ({}), the run goes on (it {})",
                          next_.reason, Describe(kind)));
    if (next_.kind != kind)
      Diverge(
          next_.kind == Event::kEnd
              ? fmt::format("the session has ended, the run goes on (it {})", Describe(kind))
              : fmt::format("the run {}, the session {}", Describe(kind), Describe(next_.kind)));
    return true;
  }
  [[noreturn]] void Diverge(const std::string& what) const {
    diverged_ = true;
    throw WorldError(fmt::format("replay {}:{}: the run left the session: {}", reader_.path(),
                                 reader_.line(), what));
  }
  // The event the run is to meet next. A bad line ends the replay there.
  void Read() const {
    try {
      next_ = reader_.Next();
    } catch (...) {
      diverged_ = true;
      throw;
    }
  }

  mutable SessionReader reader_;
  mutable Event next_;
  mutable double last_now_ = 0.0;
  mutable bool diverged_ = false;
};

}  // namespace

std::unique_ptr<LabTransport> MakeRecordingTransport(std::unique_ptr<LabTransport> live,
                                                     const std::filesystem::path& file,
                                                     const SessionIdentity& identity) {
  return std::make_unique<RecordingTransport>(std::move(live), file, identity);
}

void CheckSessionIdentity(const std::filesystem::path& file, const SessionIdentity& identity) {
  SessionReader(file.string()).CheckIdentity(identity);
}

std::unique_ptr<LabTransport> MakeReplayTransport(const std::filesystem::path& file,
                                                  const SessionIdentity& identity) {
  return std::make_unique<ReplayTransport>(file, identity);
}

SessionStats ScanSession(const std::filesystem::path& file) {
  SessionReader reader(file.string());
  SessionStats stats;
  stats.transport = reader.transport();
  for (Event e = reader.Next(); e.kind != Event::kEnd; e = reader.Next()) {
    ++stats.events;
    switch (e.kind) {
      case Event::kSend:
        ++stats.datagrams_to_robots;
        break;
      case Event::kRecv:
        stats.datagrams_from_robots += static_cast<long>(e.datagrams.size());
        break;
      case Event::kFrames:
        stats.mocap_frames += static_cast<long>(e.frames.size());
        break;
      case Event::kEStop:
        stats.estop = true;
        break;
      case Event::kEndedEarly:
        stats.ended_early = e.reason;
        break;
      case Event::kNow:
      case Event::kAdvance:
      case Event::kEnd:
        break;
    }
  }
  return stats;
}

void ForEachSessionFrame(const std::filesystem::path& file,
                         const std::function<void(double t_s, const natnet::FrameOfData&)>& f) {
  SessionReader reader(file.string());
  double t = 0.0;
  for (Event e = reader.Next(); e.kind != Event::kEnd; e = reader.Next()) {
    if (e.kind == Event::kNow) t = e.t;
    for (const natnet::FrameOfData& frame : e.frames) f(t, frame);
  }
}

}  // namespace intman::lab
