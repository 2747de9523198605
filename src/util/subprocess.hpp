#pragma once
// Runs another program (SUMO's netgenerate and netconvert) to its end.
#include <csignal>
#include <filesystem>
#include <string>
#include <vector>

namespace intman {

// How a program run by RunProgram ended.
struct ProgramEnd {
  int spawn_errno = 0;  // not 0: it could not be started (errno: ENOENT, EACCES, ...)
  int exit_code = 0;    // its exit status, when it exited
  int signal = 0;       // not 0: the signal that ended it
  bool ok() const { return spawn_errno == 0 && signal == 0 && exit_code == 0; }
};

// Runs `argv` (argv[0] looked up on PATH) in the directory `cwd`, its stdin
// from /dev/null and its stdout and stderr written to `log` (relative to
// `cwd` when relative), and waits for it; sends it SIGTERM as soon as
// `interrupted` is set (null: never).
ProgramEnd RunProgram(const std::vector<std::string>& argv, const std::filesystem::path& cwd,
                      const std::filesystem::path& log,
                      const volatile std::sig_atomic_t* interrupted = nullptr);

// What a failing tool says: its last line that starts with "Error:" (SUMO's
// tools end with "Quitting (on error)."), else its last non-empty line, or "".
std::string ErrorLineOf(const std::filesystem::path& log);

}  // namespace intman
