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

// "FILE: MESSAGE", the form every loader uses.
[[noreturn]] void ThrowInputError(const std::string& file, const std::string& message);

}  // namespace intman
