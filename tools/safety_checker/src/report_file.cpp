#include "report_file.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <stdio.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <system_error>

#include "intman_check/checker.hpp"

namespace intman_check {
namespace {

namespace fs = std::filesystem;

// The run directory's files that the checker reads.
constexpr const char* kInputs[] = {"geometry.json", "robots.csv", "trajectories.csv",
                                   "summary.json", "world_poses.csv"};

bool SameFile(const fs::path& a, const fs::path& b) {
  std::error_code ec;
  return fs::equivalent(a, b, ec) && !ec;
}

// Removes the temporary file unless it was renamed into place.
class Staged {
 public:
  explicit Staged(std::string path) : path_(std::move(path)) {}
  ~Staged() {
    if (!path_.empty()) ::unlink(path_.c_str());
  }
  Staged(const Staged&) = delete;
  Staged& operator=(const Staged&) = delete;
  const std::string& path() const { return path_; }
  void Release() { path_.clear(); }

 private:
  std::string path_;
};

// The mode a new file gets from open(2): 0666 less the umask.
mode_t NewFileMode() {
  const mode_t mask = ::umask(0);
  ::umask(mask);
  return static_cast<mode_t>(0666 & ~mask);
}

}  // namespace

ReportFile::ReportFile(fs::path path, const fs::path& run_dir, bool overwrite)
    : path_(std::move(path)), overwrite_(overwrite) {
  const std::string shown = path_.string();
  auto refuse = [&](const std::string& why) {
    throw InputError(fmt::format("--json {}: {}", shown, why));
  };
  if (shown.empty()) throw InputError("--json '': an empty file name");
  if (shown.front() == '-')
    refuse("a file name beginning with '-' is taken for an option (write ./" + shown + ")");
  if (!path_.has_filename()) refuse("names a directory, not a file");
  std::error_code ec;
  const fs::file_status status = fs::symlink_status(path_, ec);
  if (fs::exists(status)) {
    if (fs::is_directory(fs::status(path_, ec))) refuse("is a directory");
    if (!fs::is_regular_file(status)) refuse("exists and is not a regular file");
    for (const char* input : kInputs)
      if (SameFile(path_, run_dir / input)) refuse("is a file of the run it checks");
    if (!overwrite_) refuse("exists (pass --overwrite to replace it)");
  }
  const fs::path dir = path_.parent_path().empty() ? fs::path(".") : path_.parent_path();
  if (!fs::is_directory(dir, ec)) refuse(fmt::format("no such directory {}", dir.string()));
  if (::access(dir.c_str(), W_OK) != 0)
    refuse(fmt::format("cannot write into {}: {}", dir.string(), std::strerror(errno)));
}

void ReportFile::Write(const std::string& text) const {
  const std::string shown = path_.string();
  auto fail = [&](const std::string& what) {
    throw InputError(fmt::format("--json {}: {}: {}", shown, what, std::strerror(errno)));
  };
  const fs::path dir = path_.parent_path().empty() ? fs::path(".") : path_.parent_path();
  std::string name =
      (dir / fmt::format(".{}.intman-check-XXXXXX", path_.filename().string())).string();
  const int fd = ::mkstemp(name.data());
  if (fd < 0) fail("cannot create a temporary file beside it");
  Staged staged(name);
  bool ok = ::fchmod(fd, NewFileMode()) == 0;
  for (std::size_t done = 0; ok && done < text.size();) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    if (n < 0 && errno == EINTR) continue;
    ok = n > 0;
    if (ok) done += static_cast<std::size_t>(n);
  }
  ok = ok && ::fsync(fd) == 0;
  if (::close(fd) != 0) ok = false;
  if (!ok) fail("cannot write");
  if (overwrite_) {
    if (::rename(name.c_str(), path_.c_str()) != 0) fail("cannot rename into place");
    staged.Release();
    return;
  }
  // Without --overwrite a file that appeared meanwhile is not replaced either.
  if (::renameat2(AT_FDCWD, name.c_str(), AT_FDCWD, path_.c_str(), RENAME_NOREPLACE) == 0) {
    staged.Release();
    return;
  }
  if (errno == EEXIST) fail("appeared while the check ran (pass --overwrite to replace it)");
  // File systems without RENAME_NOREPLACE: a hard link fails where the name
  // exists; the temporary name is then removed (by `staged`).
  if (errno != EINVAL && errno != ENOSYS) fail("cannot rename into place");
  if (::link(name.c_str(), path_.c_str()) != 0) fail("cannot put it into place");
}

}  // namespace intman_check
