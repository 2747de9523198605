#pragma once
// One output file that appears only when the work succeeded, and that never
// replaces a file the user did not ask to replace (docs: README "Bad input").
//
// The bytes go to a hidden temporary file beside the target; Commit() renames
// it into place. Without Commit() the temporary is removed, so a failed or
// interrupted command leaves nothing half-written. An existing target is
// refused at construction (before any work starts) unless `overwrite` is set,
// and even then only a regular file is replaced, never a directory.
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>

namespace intman {

// Why `path` may not be written as a new output file, or nullopt: it exists
// (and `overwrite` is false, or it is not a regular file), or its directory
// does not exist. `option` names the option in the message ("--out").
std::optional<std::string> OutputFileRefusal(const std::filesystem::path& path,
                                             const std::string& option, bool overwrite);

class OutputFile {
 public:
  // Throws InputError "OPTION PATH: exists (...)" and creates nothing when
  // OutputFileRefusal says no.
  OutputFile(const std::filesystem::path& path, const std::string& option, bool overwrite);
  ~OutputFile();
  OutputFile(const OutputFile&) = delete;
  OutputFile& operator=(const OutputFile&) = delete;

  // The temporary file to write (a path, for writers that open files themselves).
  const std::filesystem::path& staging() const { return staging_; }
  const std::filesystem::path& target() const { return target_; }
  // A stream on the temporary file, opened on first use.
  std::ofstream& stream();
  // Flushes, checks every byte reached the disk, and renames into place.
  // Throws std::runtime_error on a write error (the target is left as it was).
  void Commit();

 private:
  std::filesystem::path target_;
  std::filesystem::path staging_;
  std::optional<std::ofstream> stream_;
  bool overwrite_ = false;
  std::string option_;
  bool committed_ = false;
};

}  // namespace intman
