#pragma once
// What the streams of a comparison depend on besides its settings, recorded
// in compare.json ("inputs") so that a resumed comparison is the same
// comparison: the build of intman that runs them (a hash of its executable),
// each scenario's effective values (ScenarioToJson, with the files it names
// resolved) and the contents of the files it reads (network, routes, policy
// file, as hashes), and the contents of each policy's file=. A resume whose
// inputs differ is refused in one line naming what changed.
#include <filesystem>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "compare/compare_jobs.hpp"

namespace intman {

// FNV-1a (64 bits) of the file's bytes as 16 hex digits, or "unreadable".
std::string FileHash(const std::filesystem::path& file);

// The build running now: the hash of /proc/self/exe.
std::string BuildHash();

// The inputs of `settings` as compare.json records them. Throws InputError
// (from LoadScenario) on a scenario that does not load.
nlohmann::json ComparisonInputs(const CompareSettings& settings);

// Why a comparison that recorded `recorded` (compare.json's "inputs"; null
// when it has none) cannot be resumed with the inputs `now`: one phrase
// naming what changed ("scenario short.toml: timing.duration_s was 20, is
// 100"), or nullopt when they are the same.
std::optional<std::string> InputsChange(const nlohmann::json& recorded, const nlohmann::json& now);

}  // namespace intman
