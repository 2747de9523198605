#include "compare/work_dirs.hpp"

#include <stdlib.h>  // mkdtemp

#include <cctype>
#include <cerrno>
#include <cstring>
#include <vector>

#include <fmt/format.h>

#include "util/input_error.hpp"
#include "util/output_directory.hpp"

namespace intman {
namespace fs = std::filesystem;
namespace {

bool AllDigits(std::string_view s) {
  return !s.empty() && s.find_first_not_of("0123456789") == std::string_view::npos;
}

// "w3": a worker's directory.
bool IsWorkerName(std::string_view name) {
  return name.size() > 1 && name[0] == 'w' && AllDigits(name.substr(1));
}

// "stream12": a finished run of a worker.
bool IsStreamName(std::string_view name) {
  return name.rfind("stream", 0) == 0 && AllDigits(name.substr(6));
}

// ".stream12.partial-AbC123": OutputDirectory's staging of a run cut short.
bool IsStagingName(std::string_view name) {
  constexpr std::string_view kSuffix = ".partial-";
  if (name.size() < 1 + 6 + 1 + kSuffix.size() + 6 || name[0] != '.') return false;
  const std::string_view tail = name.substr(name.size() - 6);
  const size_t at = name.size() - 6 - kSuffix.size();
  if (name.substr(at, kSuffix.size()) != kSuffix) return false;
  for (const char c : tail)
    if (!std::isalnum(static_cast<unsigned char>(c))) return false;
  return IsStreamName(name.substr(1, at - 1));
}

// A directory, not a link to one (a link is the user's: it is never followed).
bool IsRealDirectory(const fs::path& p) {
  std::error_code ec;
  return fs::is_directory(fs::symlink_status(p, ec));
}

}  // namespace

fs::path MakeHiddenDirectory(const fs::path& parent, const std::string& name) {
  std::string pattern = (parent / ("." + name + "-XXXXXX")).string();
  if (::mkdtemp(pattern.data()) == nullptr)
    throw InputError(fmt::format("{}: cannot create a directory there: {}", parent.string(),
                                 std::strerror(errno)));
  return pattern;
}

void RemoveRunLeftovers(const fs::path& runs) {
  if (!IsRealDirectory(runs)) return;
  std::error_code ec;
  std::vector<fs::path> workers;
  for (const auto& entry : fs::directory_iterator(runs, ec))
    if (IsWorkerName(entry.path().filename().string()) && IsRealDirectory(entry.path()))
      workers.push_back(entry.path());
  for (const fs::path& worker : workers) {
    std::vector<fs::path> ours;
    for (const auto& entry : fs::directory_iterator(worker, ec)) {
      const std::string name = entry.path().filename().string();
      if (!IsRealDirectory(entry.path())) continue;
      if ((IsStreamName(name) && !ReplaceRefusal(entry.path(), OutputKind::kRun)) ||
          IsStagingName(name))
        ours.push_back(entry.path());
    }
    for (const fs::path& p : ours) fs::remove_all(p, ec);
    fs::remove(worker, ec);  // only when empty
  }
  fs::remove(runs, ec);  // only when empty
}

}  // namespace intman
