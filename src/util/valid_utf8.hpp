#pragma once
// Text from outside (an exception's message, a device's words) made fit for
// the strict JSON of logs, sessions and summary.json.
#include <string>

namespace intman {

// `text` with each byte that is not UTF-8 replaced by U+FFFD.
std::string ValidUtf8(const std::string& text);

}  // namespace intman
