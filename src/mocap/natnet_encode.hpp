#pragma once
// NatNet messages written as a Motive server writes them (the inverse of
// natnet.hpp's Decode, at the same versions): for the fleet emulator, which
// publishes its robots' poses as frames of data, and for tests.
// Decode(Encode(m, v), v) gives m back, and re-encoding a decoded Motive
// datagram gives its bytes back (a frame's end-of-data tag is written as 0,
// as Motive writes it).
#include <cstdint>
#include <string>
#include <vector>

#include "mocap/natnet.hpp"

namespace intman::natnet {

std::vector<uint8_t> EncodeServerInfo(const ServerInfo& info);
std::vector<uint8_t> EncodeFrame(const FrameOfData& frame, Version version);
// Marker sets, rigid bodies and skeletons (OtherDescription cannot be written).
std::vector<uint8_t> EncodeModelDefinitions(const ModelDefinitions& models, Version version);
std::vector<uint8_t> EncodeEchoResponse(const EchoResponse& echo);
std::vector<uint8_t> EncodeEchoRequest(const EchoRequest& echo);
// A connect request (message 0) or a discovery (message 14): the sender,
// and the NatNet 4 connection options when it has them.
std::vector<uint8_t> EncodeConnect(const ConnectRequest& connect);
std::vector<uint8_t> EncodeDiscovery(const Discovery& discovery);
// A request, message string or unrecognized request: the text and its NUL.
std::vector<uint8_t> EncodeText(MessageId id, const std::string& text);
// A response: its 4-byte value when it has one, else its text and NUL.
std::vector<uint8_t> EncodeResponse(const Response& response);
// A message without a payload (keep-alive, disconnects, requests of models
// and frames).
std::vector<uint8_t> EncodeEmpty(MessageId id);
// Any message, by its id and kind (an UnknownMessage as its id and that
// many zero bytes).
std::vector<uint8_t> Encode(const Packet& packet, Version version);

}  // namespace intman::natnet
