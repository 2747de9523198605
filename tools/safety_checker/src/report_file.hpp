#pragma once
// The file of `intman-check --json`: refused before the check runs when it
// would replace a file the user did not ask to replace (or one of the run's
// own files), and written whole or not at all: the bytes go to a hidden
// temporary file beside it, which is renamed into place once complete.
// (The checker shares no code with src/, so this is its own.)
#include <filesystem>
#include <string>

namespace intman_check {

class ReportFile {
 public:
  // Throws InputError "--json PATH: ..." when PATH exists (without
  // `overwrite`, or as anything but a regular file), its directory does not
  // exist, it is an input file of `run_dir`, or its name begins with '-'
  // (an option taken as the file name).
  ReportFile(std::filesystem::path path, const std::filesystem::path& run_dir, bool overwrite);
  // Writes `text` and renames it into place; on any failure nothing is left
  // (InputError naming the file).
  void Write(const std::string& text) const;

 private:
  std::filesystem::path path_;
  bool overwrite_ = false;
};

}  // namespace intman_check
