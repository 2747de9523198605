#pragma once
// Bad input (a file, a field, an option): thrown with a message that names the
// file or field and the problem, caught once at the command line's boundary,
// which prints it as one line and exits with status 2.
#include <stdexcept>
#include <string>

namespace intman {

class InputError : public std::runtime_error {
 public:
  explicit InputError(const std::string& message) : std::runtime_error(message) {}
};

// The world failed during a run (SUMO refused a command or a step): thrown
// with one line that names the world, the time and the robot, e.g. "SUMO: t =
// 12.0 s, robot 7: <what SUMO said>"; the command line prints it as
// "intman: error: ..." and exits with status 1 (the run did not finish).
class WorldError : public std::runtime_error {
 public:
  explicit WorldError(const std::string& message) : std::runtime_error(message) {}
};

// "FILE: MESSAGE", the form every loader uses.
[[noreturn]] void ThrowInputError(const std::string& file, const std::string& message);

}  // namespace intman
