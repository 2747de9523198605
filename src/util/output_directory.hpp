#pragma once
// A directory of outputs that appears only when the work succeeded, and that
// never destroys what this program did not write.
//
// Files are written into a hidden staging directory beside the target, which
// Commit() moves into place. Without Commit() the staging directory (and any
// parent directory this object created) is removed, so a failed run leaves
// nothing half-written; Keep() keeps it instead, for a record that cannot be
// made again.
//
// An existing target is replaced only when it is an empty directory or an
// output of the same kind that this program wrote, recognised by its marker
// file (kOutputMarker), which lists every entry the program wrote there. A
// directory holding anything else (a file the user added, a directory of
// someone else's) is refused before any work starts, and so are the root, the
// working directory and its parents, and the home directory and its parents,
// whatever they hold. The old output is swapped out atomically
// (renameat2 RENAME_EXCHANGE; rename aside where the file system cannot) and
// removed only after the new one is in place.
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace intman {

// What kind of output a directory holds; a run never replaces a scenario grid.
enum class OutputKind {
  kRun,           // intman run
  kScenario,      // one scenario directory (network, routes, .sumocfg, .toml)
  kScenarioGrid,  // intman scenario generate: scenario directories and a manifest
  kOptGap,        // intman optgap: its instances, table and plot
  kNetwork,       // intman network grid: a SUMO network and its plain sources
  kFinetune,      // intman-train finetune: two policies, their curves and a plot
};
std::string_view to_string(OutputKind kind);

// The marker file in every output directory: which program and kind wrote it,
// and the relative path of every entry it wrote ("dir/" for directories).
inline constexpr std::string_view kOutputMarker = ".intman-output.json";

// Why `target` may never be replaced whatever it holds, or nullopt: it is the
// root, `cwd` or one of its parents, or `home` or one of its parents. All
// paths absolute and normalised; nothing on disk is read (tests pass made-up
// paths).
std::optional<std::string> ProtectedPathReason(const std::filesystem::path& target,
                                               const std::filesystem::path& cwd,
                                               const std::optional<std::filesystem::path>& home);

// Why the existing `target` may not be replaced by an output of `kind`, or
// nullopt when it may: it does not exist, is an empty directory, or is a
// marked output of `kind` holding only the entries its marker lists.
std::optional<std::string> ReplaceRefusal(const std::filesystem::path& target, OutputKind kind);

// Writes `text` to `path` (created or truncated) and checks that every byte
// reached the file: throws std::runtime_error("PATH: cannot write") otherwise.
void WriteTextFile(const std::filesystem::path& path, std::string_view text);

class OutputDirectory {
 public:
  // `given` is the path as the user gave it (named in every error). Throws
  // InputError, with nothing created, when the target may not be written.
  OutputDirectory(const std::string& given, OutputKind kind);
  ~OutputDirectory();
  OutputDirectory(const OutputDirectory&) = delete;
  OutputDirectory& operator=(const OutputDirectory&) = delete;

  std::filesystem::path File(const std::string& name) const { return staging_ / name; }
  const std::filesystem::path& target() const { return target_; }
  // Writes the marker and puts the staged output in place of the target.
  // Throws InputError (and keeps the previous target) if the target has become
  // something that may not be replaced since the constructor looked.
  void Commit();
  // Instead of Commit(), after a failure: keeps what was staged (a record
  // that cannot be made again, the lab's session) as NAME.failed-XXXXXX
  // beside the target, or where it was staged if it cannot be moved, and
  // returns where. The target is left as it was.
  std::filesystem::path Keep();

 private:
  std::string given_;
  OutputKind kind_;
  std::filesystem::path target_;
  std::filesystem::path staging_;
  std::vector<std::filesystem::path> created_parents_;  // deepest last
  bool committed_ = false;
};

}  // namespace intman
