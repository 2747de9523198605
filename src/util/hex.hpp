#pragma once
// Bytes as lowercase hex text, the form the lab's logs give datagrams and
// packets in.
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace intman {

std::string ToHex(std::span<const uint8_t> bytes);
// The bytes of an even number of hex digits (either case); nullopt otherwise.
std::optional<std::vector<uint8_t>> FromHex(std::string_view text);

}  // namespace intman
