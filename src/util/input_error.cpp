#include "util/input_error.hpp"

namespace intman {

void ThrowInputError(const std::string& file, const std::string& message) {
  throw InputError(file + ": " + message);
}

}  // namespace intman
