#include "render/render.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <system_error>
#include <utility>
#include <vector>

#include "render/scene_renderer.hpp"
#include "render/trajectory_reader.hpp"
#include "render/video_encoder.hpp"
#include "render/video_output.hpp"
#include "util/input_error.hpp"

namespace intman {
namespace {

namespace fs = std::filesystem;

// The output's temporary name beside it (same directory: the rename is atomic),
// with its extension, which picks the container.
fs::path PartialName(const fs::path& out) {
  return out.parent_path() /
         fmt::format(".{}.intman-partial{}", out.stem().string(), out.extension().string());
}

void CheckSize(cv::Size size, int min_width, int min_height, const char* what) {
  if (size.width < min_width || size.height < min_height || size.width > kMaxFrameSide ||
      size.height > kMaxFrameSide)
    throw InputError(fmt::format("--size {}x{}: a {} is from {}x{} to {}x{} pixels", size.width,
                                 size.height, what, min_width, min_height, kMaxFrameSide,
                                 kMaxFrameSide));
}

void CheckTime(const char* option, const std::optional<double>& t) {
  if (t && !(std::isfinite(*t) && *t >= 0.0))
    throw InputError(fmt::format("--{} {}: must be a time >= 0 [s]", option, *t));
}

// --frames: a new directory in one that exists, or an empty one.
void CheckFramesDirectory(const fs::path& frames, const fs::path& out) {
  if (frames.empty()) return;
  std::error_code ec;
  const fs::file_status st = fs::status(frames, ec);
  if (fs::exists(st)) {
    if (!fs::is_directory(st) || !fs::is_empty(frames, ec))
      throw InputError(
          fmt::format("--frames {}: exists and is not an empty directory", frames.string()));
  } else {
    const fs::path parent = frames.has_parent_path() ? frames.parent_path() : fs::path(".");
    if (!fs::is_directory(parent, ec))
      throw InputError(fmt::format("--frames {}: the directory {} does not exist", frames.string(),
                                   parent.string()));
  }
  if (fs::weakly_canonical(fs::absolute(frames), ec) == fs::weakly_canonical(fs::absolute(out), ec))
    throw InputError(fmt::format("--frames {}: is the video's own name", frames.string()));
}

// The PNG frames of --frames: removed, with the directory if it was made
// here, unless the render completes.
class FramesDirectory {
 public:
  explicit FramesDirectory(fs::path dir) : dir_(std::move(dir)) {
    if (dir_.empty()) return;
    std::error_code ec;
    created_ = fs::create_directory(dir_, ec);
    if (ec)
      throw InputError(fmt::format("--frames {}: cannot create: {}", dir_.string(), ec.message()));
  }
  ~FramesDirectory() {
    if (committed_ || dir_.empty()) return;
    std::error_code ec;
    for (const fs::path& f : written_) fs::remove(f, ec);
    if (created_) fs::remove(dir_, ec);
  }
  FramesDirectory(const FramesDirectory&) = delete;
  FramesDirectory& operator=(const FramesDirectory&) = delete;
  void Write(long i, const cv::Mat& frame) {
    if (dir_.empty()) return;
    const fs::path png = dir_ / fmt::format("frame_{:06d}.png", i);
    written_.push_back(png);
    bool ok = false;
    try {
      ok = cv::imwrite(png.string(), frame);
    } catch (const cv::Exception&) {
      ok = false;
    }
    if (!ok) throw InputError(fmt::format("{}: cannot write", png.string()));
  }
  void Commit() { committed_ = true; }

 private:
  fs::path dir_;
  bool created_ = false, committed_ = false;
  std::vector<fs::path> written_;
};

// Removes the partial file unless committed.
class PartialFile {
 public:
  PartialFile(fs::path partial, fs::path final)
      : partial_(std::move(partial)), final_(std::move(final)) {}
  ~PartialFile() {
    std::error_code ec;
    if (!committed_) fs::remove(partial_, ec);
  }
  const fs::path& path() const { return partial_; }
  void Commit() {
    std::error_code ec;
    fs::rename(partial_, final_, ec);
    if (ec) throw InputError(fmt::format("{}: cannot write: {}", final_.string(), ec.message()));
    committed_ = true;
  }

 private:
  fs::path partial_, final_;
  bool committed_ = false;
};

// A tick spacing of 1, 2 or 5 times a power of ten that cuts `range` into at
// most `ticks` intervals (the lab's lanes are 2 m long, the warehouse's 10).
double NiceStep(double range, int ticks) {
  const double raw = std::max(range, 1e-9) / ticks;
  const double decade = std::pow(10.0, std::floor(std::log10(raw)));
  for (const double m : {1.0, 2.0, 5.0})
    if (m * decade >= raw - 1e-12) return m * decade;
  return 10.0 * decade;
}

// What the frame of time t shows, given `shown`, the latest step at or before
// t: a step without rows is a step with nobody in the RoI, so the frame shows
// the step of its own time or, when that step had no rows, no robot.
const TrajectoryStep& StepAt(const RunScene& scene, double t, const TrajectoryStep& shown,
                             const TrajectoryStep& empty) {
  return shown.t > t - scene.sim_step_s + 1e-9 ? shown : empty;
}

}  // namespace

void CheckVideoOptions(const fs::path& out, const VideoOptions& o) {
  if (!(o.fps >= kMinFps && o.fps <= kMaxFps))
    throw InputError(
        fmt::format("--fps {}: must be in [{}, {}] frames per second", o.fps, kMinFps, kMaxFps));
  if (!(o.speed >= kMinSpeed && o.speed <= kMaxSpeed))
    throw InputError(
        fmt::format("--speed {}: must be in [{}, {}] simulated seconds per second of video",
                    o.speed, kMinSpeed, kMaxSpeed));
  if (o.codec != "h264" && o.codec != "mpeg4")
    throw InputError(
        fmt::format("--codec {}: must be h264 or mpeg4", o.codec.empty() ? "''" : o.codec));
  CheckSize(o.size, kMinVideoWidth, kMinVideoHeight, "video");
  if (o.size.width % 2 != 0 || o.size.height % 2 != 0)  // YUV 4:2:0 halves both
    throw InputError(fmt::format("--size {}x{}: width and height must be even for a video",
                                 o.size.width, o.size.height));
  CheckTime("from", o.from_s);
  CheckTime("to", o.to_s);
  if (o.from_s && o.to_s && !(*o.to_s > *o.from_s))
    throw InputError(
        fmt::format("--from {} --to {}: the time window is empty", *o.from_s, *o.to_s));
  if (auto why = VideoOutputProblem(out, o.out_option, o.overwrite)) throw InputError(*why);
  CheckFramesDirectory(o.frames_dir, out);
}

VideoReport RenderVideo(const RunScene& scene, const fs::path& out, const VideoOptions& o) {
  CheckVideoOptions(out, o);
  VideoReport report;
  report.from_s = o.from_s.value_or(0.0);
  report.to_s = o.to_s.value_or(scene.end_time_s);
  if (o.from_s && *o.from_s >= scene.end_time_s)
    throw InputError(
        fmt::format("--from {}: at or after the run's end ({} s)", *o.from_s, scene.end_time_s));
  if (o.to_s && *o.to_s > scene.end_time_s + 1e-9)
    throw InputError(fmt::format("--to {}: after the run's end ({} s)", *o.to_s, scene.end_time_s));
  if (!(report.to_s > report.from_s))
    throw InputError(fmt::format("time window [{}, {}] s: empty (the run ends at {} s)",
                                 report.from_s, report.to_s, scene.end_time_s));
  const double frame_dt = o.speed / o.fps;  // simulated seconds per frame
  const double frames = std::floor((report.to_s - report.from_s) / frame_dt + 1e-9) + 1;
  if (!(frames <= static_cast<double>(kMaxFrames)))
    throw InputError(fmt::format(
        "[{}, {}] s at --fps {} and --speed {}: {:.0f} frames, more than {} (a higher --speed, a "
        "lower --fps or a shorter --from/--to window)",
        report.from_s, report.to_s, o.fps, o.speed, frames, kMaxFrames));
  const long total = static_cast<long>(frames);
  const SceneRenderer renderer(scene, o.size);
  TrajectoryReader reader(scene.dir / "trajectories.csv");  // checks the header first
  PartialFile file(PartialName(out), out);
  VideoEncoder encoder(file.path(), out.string(), o.size, o.fps,
                       o.codec == "h264" ? VideoCodec::kH264 : VideoCodec::kMpeg4);
  report.codec = encoder.codec() == VideoCodec::kH264 ? "H.264" : "MPEG-4";
  FramesDirectory frames_dir(o.frames_dir);

  const TrajectoryStep empty;
  TrajectoryStep shown, next;  // shown: latest step <= frame time; next: read ahead
  bool has_next = reader.Next(next);
  cv::Mat frame;
  for (long i = 0; i < total; ++i) {
    const double t = report.from_s + static_cast<double>(i) * frame_dt;
    while (has_next && next.t <= t + 1e-9) {
      std::swap(shown, next);
      has_next = reader.Next(next);
    }
    renderer.Draw(t, StepAt(scene, t, shown, empty), frame);
    encoder.Write(frame);
    frames_dir.Write(i, frame);
    if (o.progress) o.progress(i + 1, total);
  }
  encoder.Finish();
  report.frames = total;
  file.Commit();
  frames_dir.Commit();
  return report;
}

void CheckSpaceTimeOptions(const fs::path& out, cv::Size size, bool overwrite) {
  CheckSize(size, kMinPictureWidth, kMinPictureHeight, "space-time picture");
  if (auto why = PictureOutputProblem(out, "-o", overwrite)) throw InputError(*why);
}

namespace {

const cv::Scalar kInk(30, 30, 30);

// The space-time picture's panels, one per lane, and where (t, x) falls in them.
class SpaceTimeLayout {
 public:
  struct Panel {
    cv::Rect area;  // the plot area
    double x_lo, x_hi;
  };

  SpaceTimeLayout(const RunScene& scene, cv::Size size)
      : t0_(0.0), t1_(std::max(scene.end_time_s, 1.0)) {
    const int n = static_cast<int>(scene.lanes.size());
    const int cols = n > 4 ? (n + 1) / 2 : n, rows = n > 4 ? 2 : 1;
    const int title_h = 50;
    const int pw = size.width / cols, ph = (size.height - title_h) / rows;
    const int ml = 52, mr = 10, mt = 24, mb = 34;  // panel margins (axes, labels)
    constexpr int kMinPlot = 40;                   // pixels of a panel's plot, each way
    if (pw - ml - mr < kMinPlot || ph - mt - mb < kMinPlot)
      throw InputError(fmt::format(
          "--size {}x{}: too small for the {} lanes of the run (at least {}x{} pixels)", size.width,
          size.height, n, cols * (ml + mr + kMinPlot), title_h + rows * (mt + mb + kMinPlot)));
    int index = 0;
    for (const auto& [id, lane] : scene.lanes) {
      const int c = index % cols, r = index / cols;
      ++index;
      Panel p;
      p.area = cv::Rect(c * pw + ml, title_h + r * ph + mt, pw - ml - mr, ph - mt - mb);
      p.x_lo = -lane.approach_length_m;
      p.x_hi = lane.intersection_length_m + lane.exit_length_m;
      panels_[id] = p;
    }
  }

  double t0() const { return t0_; }
  double t1() const { return t1_; }
  const std::map<int, Panel>& panels() const { return panels_; }
  const Panel& panel(int lane) const { return panels_.at(lane); }
  bool has(int lane) const { return panels_.count(lane) != 0; }

  cv::Point2d Px(const Panel& p, double t, double x) const {
    return cv::Point2d(p.area.x + (t - t0_) / (t1_ - t0_) * p.area.width,
                       p.area.y + (p.x_hi - x) / (p.x_hi - p.x_lo) * p.area.height);
  }
  // A pixel column of the plot, clamped as a double: a time far outside the
  // run must not overflow an int.
  double Column(const Panel& p, double t) const {
    return std::clamp(Px(p, t, 0).x - p.area.x, -1.0, p.area.width + 1.0);
  }

 private:
  double t0_, t1_;
  std::map<int, Panel> panels_;
};

// Which pixel columns of each lane's band a robot of the lane (bit 1), of a
// conflicting lane (bit 2) or both in one step (bit 4) occupies.
class BandOccupancy {
 public:
  explicit BandOccupancy(const SpaceTimeLayout& layout) : layout_(layout) {
    for (const auto& [id, p] : layout.panels())
      occupied_[id].assign(static_cast<size_t>(p.area.width), 0);
  }
  void Mark(int lane, double ta, double tb, unsigned char bit) {
    const SpaceTimeLayout::Panel& p = layout_.panel(lane);
    const int a =
        std::clamp(static_cast<int>(std::floor(layout_.Column(p, ta))), 0, p.area.width - 1);
    const int b =
        std::clamp(static_cast<int>(std::ceil(layout_.Column(p, tb))), a + 1, p.area.width);
    for (int c = a; c < b; ++c) occupied_[lane][static_cast<size_t>(c)] |= bit;
  }
  // One step's lanes with a robot inside the intersection.
  void MarkStep(const RunScene& scene, const std::vector<int>& inside_lanes, double t, double dt) {
    for (const int l : inside_lanes) {
      Mark(l, t, t + dt, 1);
      for (const int c : scene.lanes.at(l).conflicts) {
        if (!layout_.has(c)) continue;
        const bool both =
            std::find(inside_lanes.begin(), inside_lanes.end(), c) != inside_lanes.end();
        Mark(c, t, t + dt, both ? 4 : 2);
      }
    }
  }
  unsigned char at(int lane, int column) const {
    return occupied_.at(lane)[static_cast<size_t>(column)];
  }

 private:
  const SpaceTimeLayout& layout_;
  std::map<int, std::vector<unsigned char>> occupied_;
};

// One pass over the trajectories: the bands' occupancy, and each robot's line
// (from its previous row) onto `lines` (and `line_mask`), drawn over the bands.
void TraceTrajectories(const RunScene& scene, const SpaceTimeLayout& layout, BandOccupancy& bands,
                       cv::Mat& lines, cv::Mat& line_mask) {
  std::map<int, std::pair<double, double>> last;  // robot -> (t, x)
  TrajectoryReader reader(scene.dir / "trajectories.csv");
  TrajectoryStep step;
  const double dt = scene.sim_step_s > 0 ? scene.sim_step_s : 0.1;
  std::vector<int> inside_lanes;
  while (reader.Next(step)) {
    inside_lanes.clear();
    for (const TrajectoryRow& row : step.robots) {
      const std::optional<int> lane_id = SceneLaneOf(scene, row.junction, row.lane);
      const auto robot_it = scene.robots.find(row.robot);
      if (!lane_id || robot_it == scene.robots.end()) continue;
      const SceneLane& lane = scene.lanes.at(*lane_id);
      if (InsideIntersection(lane, robot_it->second, row.x)) inside_lanes.push_back(*lane_id);
      const SpaceTimeLayout::Panel& p = layout.panel(*lane_id);
      const auto it = last.find(row.robot);
      if (it != last.end()) {
        const cv::Point2d a = layout.Px(p, it->second.first, it->second.second),
                          b = layout.Px(p, step.t, row.x);
        cv::line(lines, a, b, kInk, 1, cv::LINE_8);
        cv::line(line_mask, a, b, cv::Scalar(255), 1, cv::LINE_8);
      }
      last[row.robot] = {step.t, row.x};
    }
    bands.MarkStep(scene, inside_lanes, step.t, dt);
  }
}

void DrawBands(const RunScene& scene, const SpaceTimeLayout& layout, const BandOccupancy& bands,
               cv::Mat& img) {
  const cv::Scalar own(80, 80, 230), other(185, 185, 185), band(238, 238, 238);
  for (const auto& [id, lane] : scene.lanes) {
    const SpaceTimeLayout::Panel& p = layout.panel(id);
    const int top = cvRound(layout.Px(p, layout.t0(), lane.intersection_length_m).y);
    const int bottom = cvRound(layout.Px(p, layout.t0(), 0.0).y);
    for (int c = 0; c < p.area.width; ++c) {
      const unsigned char o = bands.at(id, c);
      // A column spans several steps: both colours in one column is not a
      // breach of (4); both lanes inside in one step is (magenta).
      const cv::Scalar colour = (o & 4) != 0   ? cv::Scalar(200, 0, 200)
                                : (o & 1) != 0 ? own
                                : (o & 2) != 0 ? other
                                               : band;
      cv::line(img, cv::Point(p.area.x + c, top), cv::Point(p.area.x + c, bottom), colour, 1);
    }
  }
}

// A panel's frame, title, ticks and axis labels.
void DrawPanelAxes(const SpaceTimeLayout& layout, int id, cv::Mat& img) {
  const SpaceTimeLayout::Panel& p = layout.panel(id);
  const double t0 = layout.t0(), t1 = layout.t1();
  cv::rectangle(img, p.area, kInk, 1);
  cv::putText(img, fmt::format("lane {}", id),
              cv::Point(p.area.x + p.area.width / 2 - 20, p.area.y - 8), cv::FONT_HERSHEY_SIMPLEX,
              0.45, kInk, 1, cv::LINE_AA);
  const double t_step = NiceStep(t1 - t0, 8);
  for (double t = 0; t <= t1 + 1e-9; t += t_step) {
    const cv::Point2d q = layout.Px(p, t, p.x_lo);
    cv::line(img, q, q + cv::Point2d(0, 4), kInk, 1);
    cv::putText(img, fmt::format("{:g}", t), cv::Point(cvRound(q.x) - 8, cvRound(q.y) + 16),
                cv::FONT_HERSHEY_SIMPLEX, 0.35, kInk, 1, cv::LINE_AA);
  }
  const double x_step = NiceStep(p.x_hi - p.x_lo, 8);
  for (double k = std::ceil(p.x_lo / x_step - 1e-9); k * x_step <= p.x_hi + 1e-9; ++k) {
    const double x = k * x_step + 0.0;  // + 0.0: no "-0"
    const cv::Point2d q = layout.Px(p, t0, x);
    cv::line(img, q, q - cv::Point2d(4, 0), kInk, 1);
    cv::putText(img, fmt::format("{:g}", x), cv::Point(cvRound(q.x) - 30, cvRound(q.y) + 4),
                cv::FONT_HERSHEY_SIMPLEX, 0.35, kInk, 1, cv::LINE_AA);
  }
  cv::putText(img, "t [s]", cv::Point(p.area.x + p.area.width - 30, p.area.y + p.area.height + 30),
              cv::FONT_HERSHEY_SIMPLEX, 0.4, kInk, 1, cv::LINE_AA);
  cv::putText(img, "x [m]", cv::Point(p.area.x - 44, p.area.y - 8), cv::FONT_HERSHEY_SIMPLEX, 0.4,
              kInk, 1, cv::LINE_AA);
}

void DrawSpaceTimeTitle(const RunScene& scene, cv::Mat& img) {
  cv::putText(img,
              fmt::format("{} / {} / {}{}: front position x of each robot against time",
                          scene.scenario, scene.policy, scene.backend,
                          scene.focus.empty() ? "" : ", junction " + scene.focus),
              cv::Point(10, 20), cv::FONT_HERSHEY_SIMPLEX, 0.55, kInk, 1, cv::LINE_AA);
  cv::putText(
      img,
      "band 0 <= x <= w: the intersection, shaded red while a robot of the lane occupies it, "
      "grey while one of a conflicting lane does (never both: (4))",
      cv::Point(10, 40), cv::FONT_HERSHEY_SIMPLEX, 0.42, kInk, 1, cv::LINE_AA);
}

void WritePicture(const cv::Mat& img, const fs::path& out) {
  PartialFile file(PartialName(out), out);
  bool written = false;
  try {
    written = cv::imwrite(file.path().string(), img);
  } catch (const cv::Exception& e) {
    throw InputError(fmt::format("-o {}: cannot write: {}", out.string(), e.what()));
  }
  if (!written) throw InputError(fmt::format("-o {}: cannot write", out.string()));
  file.Commit();
}

}  // namespace

void RenderSpaceTime(const RunScene& scene, const fs::path& out, cv::Size size, bool overwrite) {
  CheckSpaceTimeOptions(out, size, overwrite);
  if (scene.junctions.size() > 1) {
    std::string names;
    for (const SceneJunction& j : scene.junctions) names += (names.empty() ? "" : ", ") + j.id;
    throw InputError(fmt::format(
        "--space-time: the run is on a network of {} junctions: name one with --junction ({})",
        scene.junctions.size(), names));
  }
  const SpaceTimeLayout layout(scene, size);
  cv::Mat img(size, CV_8UC3, cv::Scalar(255, 255, 255));
  BandOccupancy bands(layout);
  cv::Mat lines(size, CV_8UC3, cv::Scalar(0, 0, 0));
  cv::Mat line_mask(size, CV_8UC1, cv::Scalar(0));
  TraceTrajectories(scene, layout, bands, lines, line_mask);
  DrawBands(scene, layout, bands, img);
  lines.copyTo(img, line_mask);
  for (const auto& [id, lane] : scene.lanes) DrawPanelAxes(layout, id, img);
  DrawSpaceTimeTitle(scene, img);
  WritePicture(img, out);
}

void CheckStillOptions(const fs::path& out, cv::Size size, double t_s, bool overwrite) {
  CheckSize(size, kMinVideoWidth, kMinVideoHeight, "still");
  CheckTime("still", t_s);
  if (out.extension() != ".png" && out.extension() != ".PNG")
    throw InputError(fmt::format("-o {}: a still is a PNG (give a name ending in .png)",
                                 out.empty() ? "''" : out.string()));
  if (auto why = PictureOutputProblem(out, "-o", overwrite)) throw InputError(*why);
}

void RenderStill(const RunScene& scene, const fs::path& out, cv::Size size, double t_s,
                 bool overwrite) {
  CheckStillOptions(out, size, t_s, overwrite);
  if (t_s > scene.end_time_s + 1e-9)
    throw InputError(fmt::format("--still {}: after the run's end ({} s)", t_s, scene.end_time_s));
  const SceneRenderer renderer(scene, size);
  TrajectoryReader reader(scene.dir / "trajectories.csv");
  const TrajectoryStep empty;
  TrajectoryStep shown, next;
  while (reader.Next(next) && next.t <= t_s + 1e-9) std::swap(shown, next);
  cv::Mat frame;
  renderer.Draw(t_s, StepAt(scene, t_s, shown, empty), frame);
  WritePicture(frame, out);
}

}  // namespace intman
