#pragma once
// Whether a video or a picture can be written at a path, asked before any work
// starts (so that `intman run --video v.xyz` is refused before the run, not
// after it, and `intman render` before it reads the run).
#include <filesystem>
#include <optional>
#include <string>

namespace intman {

// The containers a video may be written in, by extension (any case).
inline constexpr const char* kVideoExtensions[] = {".mp4", ".mkv", ".avi", ".mov"};

// Why `out` cannot take a video, or nullopt: its extension is none of
// kVideoExtensions, it exists (and `overwrite` is false, or it is not a
// regular file), or its directory does not exist. `option` names the option
// ("--video", "-o").
std::optional<std::string> VideoOutputProblem(const std::filesystem::path& out,
                                              const std::string& option, bool overwrite);

// The same for the space-time picture, a .png.
std::optional<std::string> PictureOutputProblem(const std::filesystem::path& out,
                                                const std::string& option, bool overwrite);

}  // namespace intman
