#include "render/video_output.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <system_error>

namespace intman {
namespace fs = std::filesystem;
namespace {

std::string Lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

// An output file that is not there yet, or one to replace.
std::optional<std::string> FileProblem(const fs::path& out, const std::string& label,
                                       const std::string& option, bool overwrite) {
  std::error_code ec;
  const fs::file_status st = fs::symlink_status(out, ec);
  if (fs::exists(st)) {
    if (!fs::is_regular_file(st)) return label + ": exists and is not a regular file";
    if (!overwrite)
      return label + (option == "--video"
                          ? ": exists (remove it, or render later with intman render --overwrite)"
                          : ": exists (pass --overwrite to replace it)");
  }
  const fs::path dir = out.has_parent_path() ? out.parent_path() : fs::path(".");
  if (!fs::is_directory(dir, ec))
    return fmt::format("{}: the directory {} does not exist (no such directory)", label,
                       dir.string());
  return std::nullopt;
}

std::string Label(const fs::path& out, const std::string& option) {
  return fmt::format("{} {}", option, out.empty() ? "''" : out.string());
}

}  // namespace

std::optional<std::string> VideoOutputProblem(const fs::path& out, const std::string& option,
                                              bool overwrite) {
  const std::string label = Label(out, option);
  // A fixed list, not whatever FFmpeg guesses: it would take .png or .gif for
  // image muxers that cannot hold an H.264 stream, and fail mid-render.
  const std::string ext = Lower(out.extension().string());
  if (std::none_of(std::begin(kVideoExtensions), std::end(kVideoExtensions),
                   [&](const char* e) { return ext == e; }))
    return label +
           ": cannot tell a video container from the extension (use .mp4, .mkv, .avi or .mov)";
  return FileProblem(out, label, option, overwrite);
}

std::optional<std::string> PictureOutputProblem(const fs::path& out, const std::string& option,
                                                bool overwrite) {
  const std::string label = Label(out, option);
  if (Lower(out.extension().string()) != ".png")
    return label + ": the space-time picture is a PNG (give a name ending in .png)";
  return FileProblem(out, label, option, overwrite);
}

}  // namespace intman
