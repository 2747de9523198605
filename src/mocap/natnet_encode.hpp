#pragma once
// NatNet messages written as a Motive server writes them (the inverse of
// natnet.hpp's Decode, at the same versions): for the fleet emulator, which
// publishes its robots' poses as frames of data, and for tests.
// Decode(Encode(m, v), v) gives m back, and re-encoding a decoded Motive
// datagram gives its bytes back (a frame's end-of-data tag is written as 0,
// as Motive writes it).
#include <cstdint>
#include <vector>

#include "mocap/natnet.hpp"

namespace intman::natnet {

std::vector<uint8_t> EncodeServerInfo(const ServerInfo& info);
std::vector<uint8_t> EncodeFrame(const FrameOfData& frame, Version version);
// Marker sets, rigid bodies and skeletons (OtherDescription cannot be written).
std::vector<uint8_t> EncodeModelDefinitions(const ModelDefinitions& models, Version version);
std::vector<uint8_t> EncodeEchoResponse(const EchoResponse& echo);

}  // namespace intman::natnet
