#include "util/output_directory.hpp"

#include <fcntl.h>  // AT_FDCWD
#include <pwd.h>
#include <stdio.h>     // renameat2, RENAME_EXCHANGE (glibc >= 2.28)
#include <stdlib.h>    // mkdtemp
#include <sys/stat.h>  // umask
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <iostream>
#include <set>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "util/input_error.hpp"

namespace intman {
namespace {

namespace fs = std::filesystem;

constexpr std::string_view kWrittenBy = "intman";

// Whether `ancestor` is `p` or one of its parents (both absolute, normalised).
bool IsSameOrAncestor(const fs::path& ancestor, const fs::path& p) {
  auto a = ancestor.begin(), b = p.begin();
  for (; a != ancestor.end(); ++a, ++b) {
    if (a->empty()) continue;  // the empty element after a trailing separator
    if (b == p.end() || *a != *b) return false;
  }
  return true;
}

fs::path Normalised(const fs::path& p) {
  fs::path n = p.lexically_normal();
  if (n.has_relative_path() && n.filename().empty()) n = n.parent_path();  // "a/b/" -> "a/b"
  return n;
}

std::string Errno() { return std::strerror(errno); }

// ".NAME" + suffix: a name beside `p` that ls does not show.
std::string HiddenName(const fs::path& p, std::string_view suffix) {
  std::string name = ".";  // (built in steps: "." + s trips GCC 12's -Wrestrict)
  name += p.filename().string();
  name += suffix;
  return name;
}

// Every entry under `dir`, relative, "name/" for directories; nullopt plus the
// first entry that is neither a file nor a directory (a link, a socket, ...).
struct Listing {
  std::set<std::string> entries;
  std::optional<std::string> odd;
};

Listing ListEntries(const fs::path& dir) {
  Listing l;
  for (auto it = fs::recursive_directory_iterator(dir); it != fs::recursive_directory_iterator();
       ++it) {
    const fs::file_status st = it->symlink_status();
    std::string rel = it->path().lexically_relative(dir).generic_string();
    if (fs::is_directory(st)) {
      l.entries.insert(rel + "/");
    } else if (fs::is_regular_file(st)) {
      l.entries.insert(rel);
    } else if (!l.odd) {
      l.odd = rel;
    }
  }
  return l;
}

// The entries a marker in `dir` lists, or why it is not a marker of `kind`.
struct MarkerRead {
  std::set<std::string> entries;
  std::optional<std::string> problem;
};

MarkerRead ReadMarker(const fs::path& dir, OutputKind kind) {
  MarkerRead m;
  const fs::path file = dir / kOutputMarker;
  std::error_code ec;
  const fs::file_status st = fs::symlink_status(file, ec);
  if (!fs::is_regular_file(st)) {
    m.problem = fmt::format("is not empty and was not written by intman (no {})", kOutputMarker);
    return m;
  }
  try {
    std::ifstream in(file, std::ios::binary);
    const nlohmann::json j = nlohmann::json::parse(in);
    if (j.at("written_by").get<std::string>() != kWrittenBy) throw std::runtime_error("written_by");
    const std::string k = j.at("kind").get<std::string>();
    if (k != to_string(kind)) {
      m.problem =
          fmt::format("holds an intman output of another kind ({}, not {})", k, to_string(kind));
      return m;
    }
    for (const auto& e : j.at("entries")) m.entries.insert(e.get<std::string>());
  } catch (const std::exception&) {
    m.problem = fmt::format("has a {} that intman cannot read", kOutputMarker);
  }
  return m;
}

void WriteMarker(const fs::path& dir, OutputKind kind) {
  const Listing l = ListEntries(dir);
  nlohmann::ordered_json j;
  j["written_by"] = kWrittenBy;
  j["kind"] = std::string(to_string(kind));
  j["note"] = "intman replaces this directory only while it holds nothing but these entries";
  j["entries"] = l.entries;
  std::ofstream out(dir / kOutputMarker, std::ios::binary);
  out << j.dump(2) << '\n';
  out.close();
  if (!out) ThrowInputError((dir / kOutputMarker).string(), "cannot write");
}

std::vector<fs::path> HomeDirectories() {
  std::vector<fs::path> homes;
  std::error_code ec;
  auto add = [&](const char* h) {
    if (h && *h == '/') homes.push_back(Normalised(fs::weakly_canonical(h, ec)));
  };
  add(std::getenv("HOME"));
  if (const passwd* pw = ::getpwuid(::getuid())) add(pw->pw_dir);
  return homes;
}

}  // namespace

void WriteTextFile(const std::filesystem::path& path, std::string_view text) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(text.data(), static_cast<std::streamsize>(text.size()));
  out.close();
  if (!out) throw std::runtime_error(path.string() + ": cannot write");
}

std::string_view to_string(OutputKind kind) {
  switch (kind) {
    case OutputKind::kRun:
      return "run";
    case OutputKind::kScenario:
      return "scenario";
    case OutputKind::kScenarioGrid:
      return "scenario-grid";
    case OutputKind::kOptGap:
      return "optgap";
    case OutputKind::kNetwork:
      return "network";
    case OutputKind::kFinetune:
      return "finetune";
  }
  return "unknown";
}

std::optional<std::string> ProtectedPathReason(const fs::path& target, const fs::path& cwd,
                                               const std::optional<fs::path>& home) {
  const fs::path t = Normalised(target);
  if (t == t.root_path()) return "is the root directory";
  if (IsSameOrAncestor(t, Normalised(cwd)))
    return t == Normalised(cwd) ? "is the working directory"
                                : "is a parent of the working directory";
  if (home && IsSameOrAncestor(t, Normalised(*home)))
    return t == Normalised(*home) ? "is the home directory" : "is a parent of the home directory";
  return std::nullopt;
}

std::optional<std::string> ReplaceRefusal(const fs::path& target, OutputKind kind) {
  std::error_code ec;
  const fs::file_status st = fs::symlink_status(target, ec);
  if (!fs::exists(st)) return std::nullopt;
  if (fs::is_symlink(st)) return "is a symbolic link";
  if (!fs::is_directory(st)) return "exists and is not a directory";
  if (fs::is_empty(target, ec)) return std::nullopt;
  if (ec) return "cannot be read: " + ec.message();
  const MarkerRead m = ReadMarker(target, kind);
  if (m.problem) return m.problem;
  try {
    const Listing l = ListEntries(target);
    if (l.odd) return fmt::format("holds {}, which intman did not write", *l.odd);
    for (const std::string& e : l.entries)
      if (e != kOutputMarker && !m.entries.count(e))
        return fmt::format("holds {}, which intman did not write", e);
  } catch (const fs::filesystem_error& e) {
    return std::string("cannot be read: ") + e.code().message();
  }
  return std::nullopt;
}

OutputDirectory::OutputDirectory(const std::string& given, OutputKind kind)
    : given_(given), kind_(kind) {
  const std::string what =
      kind == OutputKind::kRun ? "--out" : fmt::format("--out ({})", to_string(kind));
  auto refuse = [&](const std::string& why) {
    throw InputError(fmt::format("{} {}: {}; refusing to write there", what, given_, why));
  };
  if (given_.empty()) throw InputError(what + ": empty output directory name");
  std::error_code ec;
  const fs::path lexical = Normalised(fs::absolute(given_, ec));
  if (ec) refuse("cannot be resolved: " + ec.message());
  if (fs::is_symlink(fs::symlink_status(lexical, ec))) refuse("is a symbolic link");
  // The real place it names (parents may be links): what the checks look at.
  target_ = Normalised(fs::weakly_canonical(lexical, ec));
  if (ec) refuse("cannot be resolved: " + ec.message());
  const fs::path cwd = Normalised(fs::weakly_canonical(fs::current_path(), ec));
  if (auto why = ProtectedPathReason(target_, cwd, std::nullopt)) refuse(*why);
  for (const fs::path& home : HomeDirectories())
    if (auto why = ProtectedPathReason(target_, cwd, home)) refuse(*why);
  if (auto why = ReplaceRefusal(target_, kind_)) refuse(*why);

  // Parents that do not exist yet: created now, removed again (if still
  // empty) when the work fails.
  std::vector<fs::path> missing;
  for (fs::path p = target_.parent_path(); !fs::exists(fs::symlink_status(p, ec));
       p = p.parent_path())
    missing.push_back(p);
  for (auto it = missing.rbegin(); it != missing.rend(); ++it) {
    if (!fs::create_directory(*it, ec) && ec) {
      for (auto c = created_parents_.rbegin(); c != created_parents_.rend(); ++c)
        fs::remove(*c, ec);
      refuse(fmt::format("cannot create {}: {}", it->string(), ec.message()));
    }
    created_parents_.push_back(*it);
  }
  if (!fs::is_directory(target_.parent_path(), ec)) refuse("its parent is not a directory");
  std::string pattern = (target_.parent_path() / HiddenName(target_, ".partial-XXXXXX")).string();
  if (::mkdtemp(pattern.data()) == nullptr) {
    const std::string why = Errno();
    for (auto c = created_parents_.rbegin(); c != created_parents_.rend(); ++c) fs::remove(*c, ec);
    refuse(fmt::format("cannot create a directory in {}: {}", target_.parent_path().string(), why));
  }
  staging_ = pattern;
  // mkdtemp makes it private (0700); an output gets the usual mode for the umask.
  const ::mode_t mask = ::umask(0);
  ::umask(mask);
  fs::permissions(staging_, fs::perms::all & ~static_cast<fs::perms>(mask), ec);
}

OutputDirectory::~OutputDirectory() {
  if (committed_) return;
  std::error_code ec;
  fs::remove_all(staging_, ec);  // created by mkdtemp above: only this object's files
  for (auto c = created_parents_.rbegin(); c != created_parents_.rend(); ++c)
    fs::remove(*c, ec);  // only while empty
}

std::filesystem::path OutputDirectory::Keep() {
  committed_ = true;  // the destructor removes nothing
  try {
    WriteMarker(staging_, kind_);  // a later run may replace it
  } catch (...) {  // NOLINT(bugprone-empty-catch): kept all the same; the failure is reported
  }
  std::string kept = target_.string() + ".failed-XXXXXX";
  if (::mkdtemp(kept.data()) == nullptr) return staging_;
  // Onto the empty directory just made: rename replaces it in one step.
  if (::rename(staging_.c_str(), kept.c_str()) != 0) {
    std::error_code ec;
    fs::remove(kept, ec);
    return staging_;
  }
  staging_ = kept;
  return staging_;
}

void OutputDirectory::Commit() {
  auto refuse = [&](const std::string& why) {
    throw InputError(fmt::format("--out {}: {}; the new output is not written", given_, why));
  };
  WriteMarker(staging_, kind_);
  std::error_code ec;
  if (!fs::exists(fs::symlink_status(target_, ec))) {
    if (::rename(staging_.c_str(), target_.c_str()) != 0) refuse("cannot create: " + Errno());
    committed_ = true;
    return;
  }
  // Look again: the target may have changed during the run.
  if (auto why = ReplaceRefusal(target_, kind_)) refuse(*why);
  // Swap the two directories in one step, so that the target is never absent;
  // the old output then sits at the staging path.
  fs::path old = staging_;
  if (::renameat2(AT_FDCWD, staging_.c_str(), AT_FDCWD, target_.c_str(), RENAME_EXCHANGE) != 0) {
    if (errno != EINVAL && errno != ENOSYS && errno != ENOTSUP)
      refuse("cannot replace it: " + Errno());
    // A file system without the exchange: move the old output aside, then put
    // the new one in place (a crash in between leaves the old one aside).
    std::string aside = (target_.parent_path() / HiddenName(target_, ".old-XXXXXX")).string();
    if (::mkdtemp(aside.data()) == nullptr) refuse("cannot move the old output aside: " + Errno());
    if (::rename(target_.c_str(), aside.c_str()) != 0) {
      const std::string why = Errno();
      fs::remove(aside, ec);
      refuse("cannot move the old output aside: " + why);
    }
    if (::rename(staging_.c_str(), target_.c_str()) != 0) {
      const std::string why = Errno();
      ::rename(aside.c_str(), target_.c_str());  // put the old one back
      refuse("cannot create: " + why);
    }
    old = aside;
  }
  committed_ = true;
  // Remove the old output only if it still holds nothing but what intman wrote.
  if (auto why = ReplaceRefusal(old, kind_)) {
    std::cerr << fmt::format("intman: warning: the previous {} {}; it was kept at {}\n",
                             target_.string(), *why, old.string());
    return;
  }
  fs::remove_all(old, ec);
  if (ec)
    std::cerr << fmt::format("intman: warning: cannot remove the previous output at {}: {}\n",
                             old.string(), ec.message());
}

}  // namespace intman
