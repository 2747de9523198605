#pragma once
// Files the training program writes: whole, or not at all.
#include <string>

namespace intman::training {

// Writes `bytes` to PATH.tmp, flushes it and renames it onto `path`; throws
// std::runtime_error("PATH: cannot write") and removes the temporary file on
// failure.
void WriteFileAtomically(const std::string& path, const std::string& bytes);
// Throws std::invalid_argument("PATH: cannot be read") when it cannot, and
// for a directory or anything but a regular file.
std::string ReadWholeFile(const std::string& path);

}  // namespace intman::training
