#pragma once
// Run directory -> video (intman render, intman run --video), -> one frame of
// it (intman render --still) and -> the space-time picture (intman render
// --space-time). Headless; the same run
// gives the same frames; trajectories.csv is streamed, so memory does not
// grow with the run's length. Outputs are written under a temporary name and
// renamed at the end: a failed render leaves nothing behind.
#include <filesystem>
#include <functional>
#include <optional>
#include <string>

#include <opencv2/core.hpp>

#include "render/run_scene.hpp"

namespace intman {

// The documented bounds of a render (intman render --help, README "Rendering
// a run"): beyond them a render would need more memory or time than any run
// asks for, and is refused before anything is read or written.
inline constexpr int kMinVideoWidth = 320, kMinVideoHeight = 240;      // [pixels]
inline constexpr int kMinPictureWidth = 640, kMinPictureHeight = 480;  // [pixels]
inline constexpr int kMaxFrameSide = 4096;  // either side of a frame or picture [pixels]
inline constexpr double kMinFps = 1.0, kMaxFps = 240.0;
inline constexpr double kMinSpeed = 0.001, kMaxSpeed = 1000.0;  // simulated s per video s
inline constexpr long kMaxFrames = 1000000;                     // frames of one video

struct VideoOptions {
  cv::Size size{1280, 720};
  double fps = 10.0;                   // frames per second of video
  double speed = 1.0;                  // simulated seconds per second of video
  std::optional<double> from_s, to_s;  // time window (default: the whole run) [s]
  std::filesystem::path frames_dir;    // also write each frame as PNG here (empty: no)
  bool overwrite = false;              // replace an existing output file
  // "h264" (x264, falling back to MPEG-4 where FFmpeg has no libx264) or
  // "mpeg4" (FFmpeg's own encoder; larger files).
  std::string codec = "h264";
  std::string out_option = "-o";  // names the output in messages ("--video")
  // Called after each frame with (frames done, frames in all).
  std::function<void(long, long)> progress;
};

struct VideoReport {
  long frames = 0;
  std::string codec;  // "H.264" or "MPEG-4"
  double from_s = 0.0, to_s = 0.0;
};

// Throws InputError for options no run can render (outside the bounds above,
// an odd size, a time window that is not finite, a --frames directory that is
// not new or empty) or an output that exists (without `overwrite`) or cannot be
// written: before anything is read or written.
void CheckVideoOptions(const std::filesystem::path& out, const VideoOptions& options);

// CheckVideoOptions, then what needs the run: the time window within it and
// at most kMaxFrames frames; only then anything is written. A failed render
// leaves neither the video nor the frames it wrote.
VideoReport RenderVideo(const RunScene& scene, const std::filesystem::path& out,
                        const VideoOptions& options);

// Throws InputError for a size outside [kMinPictureWidth x kMinPictureHeight,
// kMaxFrameSide] or an output that is not a new .png (without `overwrite`).
void CheckSpaceTimeOptions(const std::filesystem::path& out, cv::Size size, bool overwrite);

// Throws InputError for a size outside the video's bounds (any parity), a
// time that is not finite and >= 0, or an output that is not a new .png
// (without `overwrite`).
void CheckStillOptions(const std::filesystem::path& out, cv::Size size, double t_s, bool overwrite);

// The frame the video shows at time t_s (within the run), as a PNG (intman
// render --still).
void RenderStill(const RunScene& scene, const std::filesystem::path& out, cv::Size size, double t_s,
                 bool overwrite);

// One panel per lane: each robot's front position against time, the
// intersection band shaded where a robot of the lane (red) or of a conflicting
// lane (grey) occupies it; (4) holds where the two never meet. PNG.
// CheckSpaceTimeOptions first, and the size must hold the run's lanes.
void RenderSpaceTime(const RunScene& scene, const std::filesystem::path& out, cv::Size size,
                     bool overwrite);

}  // namespace intman
