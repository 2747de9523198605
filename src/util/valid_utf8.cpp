#include "util/valid_utf8.hpp"

#include <nlohmann/json.hpp>

namespace intman {

std::string ValidUtf8(const std::string& text) {
  // nlohmann's replacing dump is the one UTF-8 check the project has.
  const auto quoted =
      nlohmann::json(text).dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  return nlohmann::json::parse(quoted).get<std::string>();
}

}  // namespace intman
