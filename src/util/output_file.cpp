#include "util/output_file.hpp"

#include <stdlib.h>    // mkstemp
#include <sys/stat.h>  // fchmod, umask
#include <unistd.h>    // close

#include <cerrno>
#include <cstring>
#include <stdexcept>
#include <vector>

#include <fmt/format.h>

#include "util/input_error.hpp"

namespace intman {
namespace fs = std::filesystem;

std::optional<std::string> OutputFileRefusal(const fs::path& path, const std::string& option,
                                             bool overwrite) {
  const std::string label = option.empty() ? path.string() : option + " " + path.string();
  if (path.empty()) return option + ": an empty file name";
  std::error_code ec;
  const fs::file_status st = fs::symlink_status(path, ec);
  if (fs::exists(st)) {
    if (!fs::is_regular_file(st))
      return label + ": exists and is not a regular file (give another name)";
    if (!overwrite) return label + ": exists (remove it, give another name, or pass --overwrite)";
  }
  const fs::path dir = path.has_parent_path() ? path.parent_path() : fs::path(".");
  if (!fs::is_directory(dir, ec))
    return fmt::format("{}: the directory {} does not exist", label, dir.string());
  return std::nullopt;
}

OutputFile::OutputFile(const fs::path& path, const std::string& option, bool overwrite)
    : target_(path), overwrite_(overwrite), option_(option) {
  if (auto why = OutputFileRefusal(path, option, overwrite)) throw InputError(*why);
  const fs::path dir = path.has_parent_path() ? path.parent_path() : fs::path(".");
  std::string name = ".";  // (built in steps: "." + s trips GCC 12's -Wrestrict)
  name += path.filename().string();
  name += ".partial-XXXXXX";
  const std::string pattern = (dir / name).string();
  std::vector<char> buf(pattern.begin(), pattern.end());
  buf.push_back('\0');
  const int fd = mkstemp(buf.data());
  if (fd < 0)
    throw InputError(
        fmt::format("{} {}: cannot write there ({})", option, path.string(), std::strerror(errno)));
  // mkstemp makes the file 0600; an output gets the mode any new file would.
  const mode_t mask = ::umask(0);
  ::umask(mask);
  if (::fchmod(fd, 0666 & ~mask) != 0) {
    ::close(fd);
    ::unlink(buf.data());
    throw InputError(
        fmt::format("{} {}: cannot write there ({})", option, path.string(), std::strerror(errno)));
  }
  ::close(fd);
  staging_ = fs::path(buf.data());
}

OutputFile::~OutputFile() {
  if (committed_) return;
  stream_.reset();
  std::error_code ignored;
  fs::remove(staging_, ignored);
}

std::ofstream& OutputFile::stream() {
  if (!stream_) {
    stream_.emplace(staging_, std::ios::binary | std::ios::trunc);
    if (!*stream_) throw std::runtime_error(staging_.string() + ": cannot write");
  }
  return *stream_;
}

void OutputFile::Commit() {
  if (stream_) {
    stream_->close();
    if (!*stream_) throw std::runtime_error(target_.string() + ": cannot write");
    stream_.reset();
  }
  // The target may have appeared while the work ran: still never replace it
  // unless asked to.
  if (auto why = OutputFileRefusal(target_, option_, overwrite_)) throw InputError(*why);
  std::error_code ec;
  fs::rename(staging_, target_, ec);
  if (ec) throw std::runtime_error(target_.string() + ": cannot write (" + ec.message() + ")");
  committed_ = true;
}

}  // namespace intman
