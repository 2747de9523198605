#pragma once
// Internal to src/sumo: one factory per SUMO client library.
#include <memory>

#include "sumo/sumo_backend.hpp"

namespace intman {

std::unique_ptr<Backend> MakeLibsumoBackend(const Network& net, const SumoBackendOptions& options);
std::unique_ptr<Backend> MakeTraciBackend(const Network& net, const SumoBackendOptions& options);

}  // namespace intman
