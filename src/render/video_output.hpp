#pragma once
// Whether a video can be written at a path, asked before any work starts (so
// that `intman run --video v.xyz` is refused before the run, not after it).
#include <filesystem>
#include <optional>
#include <string>

namespace intman {

// Why `out` cannot take a video, or nullopt: FFmpeg knows no container for
// its extension, it exists (and `overwrite` is false, or it is not a regular
// file), or its directory does not exist. `option` names the option ("--video").
std::optional<std::string> VideoOutputProblem(const std::filesystem::path& out,
                                              const std::string& option, bool overwrite);

}  // namespace intman
