#pragma once
// The worlds a run can be made in, by name, as the policy registry holds the
// crossing-order policies: each world's folder describes it in a WorldEntry
// (its name, what it is, the options it takes, how it checks them, how it
// adjusts the run and how it starts), and one composition root registers the
// built-in ones (src/app/builtin_worlds.hpp). The run library knows only this
// contract and the Backend one (world/backend.hpp), never a concrete world.
#include <csignal>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "run/run_config.hpp"
#include "run/run_spec.hpp"
#include "scenario/scenario.hpp"
#include "world/backend.hpp"

namespace intman {

struct PreparedRun;

enum class WorldOptionKind { kText, kNumber, kFlag };

// An option of a world, as `intman run` offers it (--NAME).
struct WorldOption {
  std::string name;  // without the dashes: "traci"
  std::string help;
  WorldOptionKind kind = WorldOptionKind::kText;
  double default_number = 0.0;  // kNumber: the value when it is not given
};

// What the caller lends a world when it starts.
struct WorldContext {
  // Where the world may write files of its own beside the run's outputs (the
  // lab's logs and its recorded session); empty: nowhere.
  std::filesystem::path output_dir;
  // Set by the operator's stop (SIGUSR1, WorldEntry::operator_stop): a world
  // of real robots stops them all (the lab's e-stop). Null: none.
  const volatile std::sig_atomic_t* operator_stop = nullptr;
};

// A world chosen for one run, made by its entry while the run is prepared: it
// holds what it loaded (the lab's configuration) and starts the run's Backend.
class World {
 public:
  virtual ~World() = default;
  // Checks the run against the world once its network is prepared (the lab's
  // ring and its robots' places on it). Throws InputError.
  virtual void Check(const PreparedRun& /*run*/) const {}
  // False when the robots come on their own (the lab's), not from the
  // scenario's stream.
  virtual bool uses_stream() const { return true; }
  // The bodies it drives itself outside the RoI, by id (the lab's robots on
  // their ring, which a stall may name: Backend::StallBody).
  virtual std::vector<int> bodies() const { return {}; }
  // The run loop's settings this world changes (the lab plans from predicted
  // states, a lead time ahead, and is judged with its own bound).
  virtual void Adjust(RunSpec& /*spec*/) const {}
  // The default run directory's suffix (the lab's replay: "-replay").
  virtual std::string out_suffix() const { return ""; }
  // Checks the run directory `out_dir` before anything is written (a replay
  // must not replace the run it replays). Throws InputError.
  virtual void CheckOutput(const std::filesystem::path& /*out_dir*/) const {}
  virtual std::unique_ptr<Backend> Start(const PreparedRun& run,
                                         const WorldContext& context) const = 0;
};

struct WorldEntry {
  std::string name;  // --backend NAME
  std::string description;
  // A world-driven entry (its robots driven by the world's own logic, no
  // controller) is chosen by --policy POLICY with --backend NAME; empty: the
  // controller drives the robots. `policy_note` says why only with NAME.
  std::string policy;
  std::string policy_note;
  std::vector<WorldOption> options;
  // Non-empty: the world takes arguments after "--", named so in errors,
  // described so in --help.
  std::string args_label;
  std::string args_help;
  bool batch = false;          // runs unattended, many streams (compare, optgap)
  bool operator_stop = false;  // stops its robots at the operator's SIGUSR1
  // Checks the values of its own options whatever the world of the run (a bad
  // --traci-wait is refused under every backend). Null: nothing to check.
  std::function<void(const WorldOptionValues&)> check_options;
  // The world for a run of `config`: loads its files, checks the options
  // against each other and adjusts the scenario (it is validated again
  // after). Throws InputError naming the option or file.
  std::function<std::unique_ptr<World>(const RunConfig& config, ScenarioConfig& scenario)> prepare;
  bool world_driven() const { return !policy.empty(); }
};

class WorldRegistry {
 public:
  // Throws std::invalid_argument for an entry with no name or prepare, or
  // one whose (name, policy) is registered already.
  void Add(WorldEntry entry);
  const std::vector<WorldEntry>& entries() const { return entries_; }
  // The --backend names, each once, in the order registered.
  std::vector<std::string> Names() const;
  // Those that run unattended (WorldEntry::batch), controller-driven.
  std::vector<std::string> BatchNames() const;
  // Why --backend `world` cannot run the unattended streams of compare and
  // optgap ("--backend lab: sumo or kinematic"), or nullopt.
  std::optional<std::string> BatchProblem(const std::string& world) const;
  // The controller-driven entry of --backend `name`, or null.
  const WorldEntry* Find(const std::string& name) const;
  // The world-driven entry chosen by --policy `policy`, or null.
  const WorldEntry* FindWorldDriven(const std::string& policy) const;
  bool IsWorldDriven(const std::string& policy) const { return FindWorldDriven(policy) != nullptr; }
  // Why a world-driven `policy` cannot run with --backend `world` ("sumo-native:
  // only with --backend sumo (...)"), or nullopt.
  std::optional<std::string> WorldDrivenProblem(const std::string& policy,
                                                const std::string& world) const;
  // The entry of a run with --backend `world` and the scenario's `policy`.
  // Throws InputError for an unknown world or a world-driven policy of another.
  const WorldEntry& Select(const std::string& world, const std::string& policy) const;
  // Every entry's options, each name once, in the order registered.
  std::vector<WorldOption> Options() const;

 private:
  std::vector<WorldEntry> entries_;
};

}  // namespace intman
