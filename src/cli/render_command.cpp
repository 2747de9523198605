#include "cli/render_command.hpp"

#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <charconv>
#include <iostream>
#include <memory>
#include <optional>
#include <vector>

#include "render/render.hpp"
#include "render/run_scene.hpp"
#include "util/input_error.hpp"
#include "util/interrupt.hpp"

namespace intman {
namespace {

// The options as given (nullopt: not given), parsed here rather than by
// CLI11, which takes "" for 0 or for no value at all.
struct RenderOptions {
  std::string run_dir, out;
  std::optional<std::string> size, frames_dir, codec, fps, speed, from_s, to_s, still, junction;
  bool space_time = false, overwrite = false, quiet = false;
  std::vector<std::string> video_only_given;  // video-only options given, for --space-time
};

std::string Shown(const std::string& text) { return text.empty() ? "''" : text; }

double ParseNumber(const char* option, const std::string& text) {
  const char* begin = text.data();
  const char* end = begin + text.size();
  if (begin != end && *begin == '+') ++begin;
  double value = 0.0;
  const auto [ptr, ec] = std::from_chars(begin, end, value);
  if (begin == end || ec != std::errc() || ptr != end)
    throw InputError(fmt::format("{} {}: not a number", option, Shown(text)));
  return value;  // NaN and infinities too: the render's checks name their bounds
}

std::optional<double> ParseTime(const char* option, const std::optional<std::string>& text) {
  if (!text) return std::nullopt;
  return ParseNumber(option, *text);
}

// A file or directory name that is not an option taken for a value.
std::string Name(const char* option, const std::string& text) {
  if (!text.empty() && text.front() == '-')
    throw InputError(
        fmt::format("{} {}: a name beginning with '-' is taken for an option (write ./{})", option,
                    text, text));
  return text;
}

cv::Size ParseSize(const std::string& text) {
  const auto x = text.find('x');
  int w = 0, h = 0;
  if (x != std::string::npos) {
    const char* s = text.data();
    const auto a = std::from_chars(s, s + x, w);
    const auto b = std::from_chars(s + x + 1, s + text.size(), h);
    if (a.ec == std::errc() && a.ptr == s + x && b.ec == std::errc() && b.ptr == s + text.size() &&
        w > 0 && h > 0)
      return {w, h};
  }
  throw InputError(
      fmt::format("--size {}: must be WIDTHxHEIGHT, e.g. 1280x720", text.empty() ? "''" : text));
}

// Progress on stderr, at most every 5 % (no line of its own when quiet);
// after every frame, an interrupt ends the render (Interrupted).
std::function<void(long, long)> Progress(bool quiet,
                                         const volatile std::sig_atomic_t* interrupted) {
  auto next = std::make_shared<long>(0);
  return [next, quiet, interrupted](long done, long total) {
    if (interrupted && *interrupted) {
      if (!quiet) std::cerr << '\n';  // end the progress line before the message
      ThrowIfInterrupted(interrupted);
    }
    if (quiet || (done < *next && done != total)) return;
    std::cerr << fmt::format("\rrendering: frame {} of {} ({:.0f} %)", done, total,
                             100.0 * static_cast<double>(done) / static_cast<double>(total))
              << (done == total ? "\n" : "") << std::flush;
    *next = done + std::max(1L, total / 20);
  };
}

// --still T: one frame, as the video shows it at T, as a PNG.
int RenderStillFrame(const RenderOptions& o) {
  if (o.space_time) throw InputError("--still: not with --space-time");
  if (!o.video_only_given.empty())
    throw InputError(
        fmt::format("{}: only for a video, not with --still", o.video_only_given.front()));
  const cv::Size size = o.size ? ParseSize(*o.size) : cv::Size(1280, 720);
  const double t_s = ParseNumber("--still", *o.still);
  CheckStillOptions(Name("-o", o.out), size, t_s, o.overwrite);
  RenderStill(LoadRunScene(o.run_dir), o.out, size, t_s, o.overwrite);
  std::cout << fmt::format("frame of {} at {} s -> {}\n", o.run_dir, t_s, o.out);
  return 0;
}

// Every option checked before the run directory is read and before anything
// is written.
int Render(const RenderOptions& o, const volatile std::sig_atomic_t* interrupted) {
  if (o.junction && !o.space_time) throw InputError("--junction: only with --space-time");
  if (o.still) return RenderStillFrame(o);
  if (o.space_time) {
    if (!o.video_only_given.empty())
      throw InputError(
          fmt::format("{}: only for a video, not with --space-time", o.video_only_given.front()));
    const cv::Size size = o.size ? ParseSize(*o.size) : cv::Size(1600, 900);
    CheckSpaceTimeOptions(Name("-o", o.out), size, o.overwrite);
    const RunScene scene = LoadRunScene(o.run_dir);
    RenderSpaceTime(o.junction ? JunctionScene(scene, *o.junction) : scene, o.out, size,
                    o.overwrite);
    std::cout << fmt::format("space-time picture of {} -> {}\n", o.run_dir, o.out);
    return 0;
  }
  VideoOptions v;
  if (o.size) v.size = ParseSize(*o.size);
  if (o.fps) v.fps = ParseNumber("--fps", *o.fps);
  if (o.speed) v.speed = ParseNumber("--speed", *o.speed);
  v.from_s = ParseTime("--from", o.from_s);
  v.to_s = ParseTime("--to", o.to_s);
  if (o.frames_dir) {
    if (o.frames_dir->empty()) throw InputError("--frames '': an empty directory name");
    v.frames_dir = Name("--frames", *o.frames_dir);
  }
  v.overwrite = o.overwrite;
  if (o.codec) v.codec = *o.codec;
  v.progress = Progress(o.quiet, interrupted);
  CheckVideoOptions(Name("-o", o.out), v);
  const VideoReport r = RenderVideo(LoadRunScene(o.run_dir), o.out, v);
  std::cout << fmt::format("{} frames ({:.1f} to {:.1f} s, {} fps, x{}, {}) -> {}\n", r.frames,
                           r.from_s, r.to_s, v.fps, v.speed, r.codec, o.out);
  return 0;
}

}  // namespace

RenderCommand AddRenderCommand(CLI::App& app, const volatile std::sig_atomic_t* interrupted) {
  auto o = std::make_shared<RenderOptions>();
  CLI::App* render = app.add_subcommand(
      "render",
      "Render a run directory as a video (MP4) or, with --space-time, as a space-time "
      "picture (PNG); headless");
  render->add_option("run_dir", o->run_dir, "Run directory written by intman run")->required();
  render
      ->add_option("-o,--out", o->out,
                   "Video (.mp4, .mkv, .avi or .mov) or picture (.png: --space-time, --still)")
      ->required();
  render->add_flag("--space-time", o->space_time,
                   "Write the space-time picture: one panel per lane, position against time");
  render->add_option("--junction", o->junction,
                     "With --space-time: the junction of a network run to draw (its lane paths' "
                     "panels; junctions.json names them)");
  render->add_option("--still", o->still,
                     "Write one frame, the video's at this time [s] (within the run), as a PNG");
  render->add_option(
      "--size", o->size,
      fmt::format("Frame size WIDTHxHEIGHT [pixels] (default: 1280x720, from {}x{}, even; "
                  "space-time 1600x900, from {}x{}; at most {} either way)",
                  kMinVideoWidth, kMinVideoHeight, kMinPictureWidth, kMinPictureHeight,
                  kMaxFrameSide));
  // Options of a video alone: refused with --space-time rather than ignored.
  std::vector<CLI::Option*> video_only;
  video_only.push_back(render->add_option(
      "--fps", o->fps,
      fmt::format("Frames per second of video, in [{}, {}] (default 10)", kMinFps, kMaxFps)));
  video_only.push_back(render->add_option(
      "--speed", o->speed,
      fmt::format("Simulated seconds per second of video, in [{}, {}] (default 1)", kMinSpeed,
                  kMaxSpeed)));
  video_only.push_back(
      render->add_option("--from", o->from_s, "Start of the time window [s] (default: 0)"));
  video_only.push_back(render->add_option(
      "--to", o->to_s,
      fmt::format("End of the time window [s] (default and at most: the run's end; at most {} "
                  "frames in all)",
                  kMaxFrames)));
  video_only.push_back(render->add_option(
      "--frames", o->frames_dir,
      "Also write every frame as PNG into this directory: a new one (in a directory that "
      "exists) or an empty one; removed again if the render fails"));
  video_only.push_back(render->add_option("--codec", o->codec,
                                          "h264 (the default: x264's ultrafast preset; MPEG-4 "
                                          "where FFmpeg has no libx264) or mpeg4 (larger files)"));
  render->add_flag("--overwrite", o->overwrite, "Replace the output file if it exists");
  render->add_flag("--quiet", o->quiet, "No progress line");
  return {render, [o, video_only, interrupted] {
            o->video_only_given.clear();
            for (const CLI::Option* opt : video_only)
              if (opt->count() > 0) o->video_only_given.push_back(opt->get_name());
            return Render(*o, interrupted);
          }};
}

void RenderRunVideo(const std::filesystem::path& run_dir, const std::filesystem::path& video,
                    bool quiet, const volatile std::sig_atomic_t* interrupted) {
  VideoOptions v;
  v.out_option = "--video";
  v.progress = Progress(quiet, interrupted);
  const VideoReport r = RenderVideo(LoadRunScene(run_dir), video, v);
  std::cout << fmt::format("{} frames ({}) -> {}\n", r.frames, r.codec, video.string());
}

}  // namespace intman
