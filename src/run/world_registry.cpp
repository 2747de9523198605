#include "run/world_registry.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <stdexcept>

#include "util/input_error.hpp"

namespace intman {

void WorldRegistry::Add(WorldEntry entry) {
  if (entry.name.empty() || !entry.prepare)
    throw std::invalid_argument("a world needs a name and a prepare function");
  for (const WorldEntry& e : entries_)
    if (e.name == entry.name && e.policy == entry.policy)
      throw std::invalid_argument(fmt::format("world {}{} is registered twice", entry.name,
                                              entry.policy.empty() ? "" : " " + entry.policy));
  entries_.push_back(std::move(entry));
}

std::vector<std::string> WorldRegistry::Names() const {
  std::vector<std::string> names;
  for (const WorldEntry& e : entries_)
    if (std::find(names.begin(), names.end(), e.name) == names.end()) names.push_back(e.name);
  return names;
}

std::vector<std::string> WorldRegistry::BatchNames() const {
  std::vector<std::string> names;
  for (const WorldEntry& e : entries_)
    if (e.batch && !e.world_driven()) names.push_back(e.name);
  return names;
}

std::optional<std::string> WorldRegistry::BatchProblem(const std::string& world) const {
  const std::vector<std::string> names = BatchNames();
  if (std::find(names.begin(), names.end(), world) != names.end()) return std::nullopt;
  std::string known;
  for (size_t i = 0; i < names.size(); ++i)
    known += (i == 0 ? "" : i + 1 == names.size() ? " or " : ", ") + names[i];
  return fmt::format("--backend {}: {}", world, known);
}

const WorldEntry* WorldRegistry::Find(const std::string& name) const {
  for (const WorldEntry& e : entries_)
    if (e.name == name && !e.world_driven()) return &e;
  return nullptr;
}

const WorldEntry* WorldRegistry::FindWorldDriven(const std::string& policy) const {
  for (const WorldEntry& e : entries_)
    if (e.world_driven() && e.policy == policy) return &e;
  return nullptr;
}

std::optional<std::string> WorldRegistry::WorldDrivenProblem(const std::string& policy,
                                                             const std::string& world) const {
  const WorldEntry* e = FindWorldDriven(policy);
  if (!e || e->name == world) return std::nullopt;
  return fmt::format("{}: only with --backend {}{}", policy, e->name,
                     e->policy_note.empty() ? "" : " (" + e->policy_note + ")");
}

const WorldEntry& WorldRegistry::Select(const std::string& world, const std::string& policy) const {
  const WorldEntry* base = Find(world);
  if (!base)
    throw InputError(fmt::format("--backend: unknown backend '{}' (known: {})", world,
                                 fmt::join(Names(), ", ")));
  if (auto why = WorldDrivenProblem(policy, world)) throw InputError("--policy " + *why);
  const WorldEntry* driven = FindWorldDriven(policy);
  return driven ? *driven : *base;
}

std::vector<WorldOption> WorldRegistry::Options() const {
  std::vector<WorldOption> options;
  for (const WorldEntry& e : entries_)
    for (const WorldOption& o : e.options)
      if (std::none_of(options.begin(), options.end(),
                       [&](const WorldOption& seen) { return seen.name == o.name; }))
        options.push_back(o);
  return options;
}

}  // namespace intman
