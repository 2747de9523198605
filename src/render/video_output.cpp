#include "render/video_output.hpp"

#include <fmt/format.h>

extern "C" {
#include <libavformat/avformat.h>
}

namespace intman {
namespace fs = std::filesystem;

std::optional<std::string> VideoOutputProblem(const fs::path& out, const std::string& option,
                                              bool overwrite) {
  const std::string label = fmt::format("{} {}", option, out.string());
  // The same question VideoEncoder asks FFmpeg, without logging anything.
  if (!av_guess_format(nullptr, out.string().c_str(), nullptr))
    return label + ": cannot tell a video container from the extension (use .mp4, .mkv or .avi)";
  std::error_code ec;
  const fs::file_status st = fs::symlink_status(out, ec);
  if (fs::exists(st)) {
    if (!fs::is_regular_file(st)) return label + ": exists and is not a regular file";
    if (!overwrite)
      return label + ": exists (remove it, or render later with intman render --overwrite)";
  }
  const fs::path dir = out.has_parent_path() ? out.parent_path() : fs::path(".");
  if (!fs::is_directory(dir, ec))
    return fmt::format("{}: the directory {} does not exist", label, dir.string());
  return std::nullopt;
}

}  // namespace intman
