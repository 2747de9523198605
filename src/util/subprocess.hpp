#pragma once
// Runs another program (SUMO's netgenerate and netconvert) to its end.
#include <filesystem>
#include <string>
#include <vector>

namespace intman {

// Runs `argv` (argv[0] looked up on PATH) with its stdout and stderr written
// to `log`, and waits for it. Returns its exit status; 127 when it cannot be
// started, 128 + N when signal N ended it.
int RunProgram(const std::vector<std::string>& argv, const std::filesystem::path& log);

// The last non-empty line of `log` (what a failing tool says last), or "".
std::string LastLineOf(const std::filesystem::path& log);

}  // namespace intman
