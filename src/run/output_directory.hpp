#pragma once
// A run directory that appears only when the run succeeded: files are written
// into a hidden staging directory beside the target, which Commit() moves into
// place (replacing an earlier run there). Without Commit() the staging
// directory is removed, so a failed run leaves nothing half-written.
#include <filesystem>

namespace intman {

class OutputDirectory {
 public:
  explicit OutputDirectory(std::filesystem::path target);
  ~OutputDirectory();
  OutputDirectory(const OutputDirectory&) = delete;
  OutputDirectory& operator=(const OutputDirectory&) = delete;

  std::filesystem::path File(const std::string& name) const { return staging_ / name; }
  const std::filesystem::path& target() const { return target_; }
  void Commit();

 private:
  std::filesystem::path target_;
  std::filesystem::path staging_;
  bool committed_ = false;
};

}  // namespace intman
