#include "run/output_directory.hpp"

#include <unistd.h>

#include <string>

#include "util/input_error.hpp"

namespace intman {

OutputDirectory::OutputDirectory(std::filesystem::path target) : target_(std::move(target)) {
  namespace fs = std::filesystem;
  if (target_.empty()) throw InputError("--out: empty output directory name");
  target_ = fs::absolute(target_).lexically_normal();
  if (target_.filename().empty()) target_ = target_.parent_path();
  if (fs::exists(target_) && !fs::is_directory(target_))
    ThrowInputError(target_.string(), "exists and is not a directory");
  std::error_code ec;
  fs::create_directories(target_.parent_path(), ec);
  if (ec) ThrowInputError(target_.parent_path().string(), "cannot create: " + ec.message());
  std::string staging_name = ".";
  staging_name += target_.filename().string();
  staging_name += ".partial-";
  staging_name += std::to_string(::getpid());
  staging_ = target_.parent_path() / staging_name;
  fs::remove_all(staging_);
  fs::create_directory(staging_, ec);
  if (ec) ThrowInputError(staging_.string(), "cannot create: " + ec.message());
}

OutputDirectory::~OutputDirectory() {
  if (!committed_) {
    std::error_code ec;
    std::filesystem::remove_all(staging_, ec);
  }
}

void OutputDirectory::Commit() {
  namespace fs = std::filesystem;
  fs::remove_all(target_);
  fs::rename(staging_, target_);
  committed_ = true;
}

}  // namespace intman
