// The run directory never destroys what intman did not write (issue 11): the
// decision on made-up paths (the root, a home, the working directory), and
// 1,000 random layouts of user directories and files with the output pointed
// at them, into them, at their parents or at the working directory, in process
// and through the program itself.
//
// Every path a test touches lies in its own scratch directory under the build
// tree. The root and home are exercised on made-up paths only: a regression
// pointed at the real ones would destroy the machine that runs the tests.
#include "util/output_directory.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <fstream>
#include <map>
#include <optional>
#include <random>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "run_helpers.hpp"
#include "util/input_error.hpp"

namespace intman {
namespace {

namespace fs = std::filesystem;
using testing::FreshTempDir;
using testing::IntmanExe;
using testing::RunCommand;

using testing::Slurp;

void WriteBytes(const fs::path& p, const std::string& bytes) {
  std::ofstream out(p, std::ios::binary);
  out << bytes;
}

TEST(ProtectedPathReason, TheRootTheWorkingDirectoryTheHomeAndTheirParents) {
  const fs::path cwd = "/srv/lab/experiments";
  const fs::path home = "/home/ada";
  for (const char* refused :
       {"/", "/srv", "/srv/lab", "/srv/lab/experiments", "/srv/lab/experiments/", "/home",
        "/home/ada", "/home/ada/", "/srv/lab/experiments/../../lab"}) {
    const auto why = ProtectedPathReason(refused, cwd, home);
    EXPECT_TRUE(why.has_value()) << refused;
  }
  EXPECT_EQ(*ProtectedPathReason("/", cwd, home), "is the root directory");
  EXPECT_EQ(*ProtectedPathReason("/srv/lab/experiments", cwd, home), "is the working directory");
  EXPECT_EQ(*ProtectedPathReason("/srv/lab", cwd, home), "is a parent of the working directory");
  EXPECT_EQ(*ProtectedPathReason("/home/ada", cwd, home), "is the home directory");
  EXPECT_EQ(*ProtectedPathReason("/home", cwd, home), "is a parent of the home directory");
  for (const char* allowed : {"/srv/lab/experiments/run1", "/srv/lab/other", "/home/ada/runs/a",
                              "/home/adam", "/srv/la", "/tmp/x"}) {
    EXPECT_FALSE(ProtectedPathReason(allowed, cwd, home).has_value()) << allowed;
  }
  // Without a home, only the root and the working directory's line.
  EXPECT_FALSE(ProtectedPathReason("/home/ada", cwd, std::nullopt).has_value());
  EXPECT_TRUE(ProtectedPathReason("/", "/", std::nullopt).has_value());
}

// Restores the working directory when a test changed it.
class WorkingDirectoryGuard {
 public:
  WorkingDirectoryGuard() : saved_(fs::current_path()) {}
  ~WorkingDirectoryGuard() { fs::current_path(saved_); }

 private:
  fs::path saved_;
};

// What one attempt to write an output did.
struct Attempt {
  bool written = false;
  std::string message;  // the error output of a refusal
  int exit_code = 0;    // CLI only
};

// A random layout of user files and directories, earlier outputs of intman
// (some of which the user added a file to), a link, and a target.
struct Layout {
  fs::path root;
  std::vector<fs::path> dirs;              // user directories (root included)
  std::map<fs::path, std::string> files;   // every user file and its bytes
  std::map<fs::path, OutputKind> outputs;  // untouched earlier outputs
  std::map<fs::path, OutputKind> touched;  // earlier outputs holding a user file
  std::map<fs::path, std::map<fs::path, std::string>> output_files;  // their files
  std::vector<fs::path> links;
};

std::string RandomBytes(std::mt19937_64& rng) {
  std::uniform_int_distribution<int> len(0, 48), byte(0, 255);
  std::string s(static_cast<size_t>(len(rng)), '\0');
  for (char& c : s) c = static_cast<char>(byte(rng));
  return s;
}

std::string RandomName(std::mt19937_64& rng) {
  static const std::vector<std::string> names = {
      "data", "notes.txt", "runs", "a", "b", "x y", ".hidden", "out", "results", "cfg.toml"};
  return names[std::uniform_int_distribution<size_t>(0, names.size() - 1)(rng)] +
         std::to_string(std::uniform_int_distribution<int>(0, 9)(rng));
}

template <class T>
const T& Pick(std::mt19937_64& rng, const std::vector<T>& v) {
  return v[std::uniform_int_distribution<size_t>(0, v.size() - 1)(rng)];
}

// Writes an output the way the program does, with a few files.
void WriteOutput(const fs::path& given, OutputKind kind, const std::string& tag) {
  OutputDirectory out(given.string(), kind);
  WriteBytes(out.File("summary.json"), "{\"tag\": \"" + tag + "\"}\n");
  fs::create_directory(out.File("point"));
  WriteBytes(out.File("point/robots.csv"), "robot\n" + tag + "\n");
  out.Commit();
}

Layout MakeLayout(const fs::path& root, std::mt19937_64& rng) {
  Layout l;
  l.root = root;
  fs::create_directories(root);
  l.dirs.push_back(root);
  const int n = std::uniform_int_distribution<int>(1, 12)(rng);
  for (int i = 0; i < n; ++i) {
    const fs::path parent = Pick(rng, l.dirs);
    const fs::path p = parent / RandomName(rng);
    if (fs::exists(fs::symlink_status(p))) continue;
    const fs::path rel = p.lexically_relative(root);
    if (std::bernoulli_distribution(0.4)(rng) && std::distance(rel.begin(), rel.end()) < 4) {
      fs::create_directory(p);
      l.dirs.push_back(p);
    } else {
      const std::string bytes = RandomBytes(rng);
      WriteBytes(p, bytes);
      l.files[p] = bytes;
    }
  }
  // Earlier outputs of intman, of either kind; the user adds a file to some.
  const int outputs = std::uniform_int_distribution<int>(0, 2)(rng);
  for (int i = 0; i < outputs; ++i) {
    const fs::path p = Pick(rng, l.dirs) / ("earlier" + std::to_string(i));
    if (fs::exists(fs::symlink_status(p))) continue;
    const OutputKind kind =
        std::bernoulli_distribution(0.5)(rng) ? OutputKind::kRun : OutputKind::kScenarioGrid;
    WriteOutput(p, kind, "earlier");
    std::map<fs::path, std::string> written;
    for (const auto& e : fs::recursive_directory_iterator(p))
      if (e.is_regular_file()) written[e.path()] = Slurp(e.path());
    l.output_files[p] = written;
    if (std::bernoulli_distribution(0.3)(rng)) {
      const fs::path inside = std::bernoulli_distribution(0.5)(rng) ? p : p / "point";
      const fs::path f = inside / ("mine" + std::to_string(i) + ".txt");
      const std::string bytes = RandomBytes(rng);
      WriteBytes(f, bytes);
      l.files[f] = bytes;
      l.touched[p] = kind;
    } else {
      l.outputs[p] = kind;
    }
  }
  if (std::bernoulli_distribution(0.2)(rng)) {
    const fs::path link = root / "link";
    if (!fs::exists(fs::symlink_status(link))) {
      fs::create_directory_symlink(Pick(rng, l.dirs), link);
      l.links.push_back(link);
    }
  }
  return l;
}

// The test's own oracle: may `target` (absolute, normalised) be written with
// the working directory `cwd`? Independent of the code under test.
bool MayWrite(const Layout& l, const fs::path& target, const fs::path& cwd, OutputKind kind) {
  const std::string t = target.string(), c = cwd.string();
  if (c == t || (c.size() > t.size() && c.compare(0, t.size(), t) == 0 && c[t.size()] == '/'))
    return false;  // the working directory or one of its parents
  const std::string r = l.root.string();
  for (fs::path p = target.parent_path(); p.string().compare(0, r.size(), r) == 0;
       p = p.parent_path()) {
    const auto st = fs::symlink_status(p);
    if (fs::exists(st) && !fs::is_directory(st)) return false;  // a file in the way
  }
  const auto st = fs::symlink_status(target);
  if (!fs::exists(st)) return true;
  if (fs::is_symlink(st) || !fs::is_directory(st)) return false;
  if (fs::is_empty(target)) return true;
  auto it = l.outputs.find(target);
  return it != l.outputs.end() && it->second == kind;
}

// Points an output at a random place of a random layout and checks that no
// user file changed, that nothing is left behind, and that the output was
// written exactly when the oracle allows it.
template <class TryWrite>
void CheckRandomLayouts(const fs::path& scratch, int count, uint64_t seed, TryWrite try_write) {
  WorkingDirectoryGuard guard;
  std::mt19937_64 rng(seed);
  int written = 0, refused = 0;
  for (int i = 0; i < count; ++i) {
    SCOPED_TRACE(fmt::format("layout {} of seed {}", i, seed));
    const fs::path root = scratch / fmt::format("L{}", i);
    const Layout l = MakeLayout(root, rng);
    const OutputKind kind =
        std::bernoulli_distribution(0.5)(rng) ? OutputKind::kRun : OutputKind::kScenarioGrid;
    const fs::path cwd = Pick(rng, l.dirs);
    fs::current_path(cwd);

    // The target: a user directory, a file, a new path inside a directory, the
    // working directory or a parent, an earlier output, a link, below a file.
    fs::path target;
    std::string given;
    switch (std::uniform_int_distribution<int>(0, 7)(rng)) {
      case 0:
        target = Pick(rng, l.dirs);
        break;
      case 1:
        target = l.files.empty() ? cwd
                                 : std::next(l.files.begin(),
                                             std::uniform_int_distribution<long>(
                                                 0, static_cast<long>(l.files.size()) - 1)(rng))
                                       ->first;
        break;
      case 2:
        target = Pick(rng, l.dirs) / RandomName(rng);
        if (std::bernoulli_distribution(0.3)(rng)) target /= "deeper";
        break;
      case 3:
        given = std::bernoulli_distribution(0.5)(rng) ? "." : (cwd == root ? "." : "..");
        target = given == "." ? cwd : cwd.parent_path();
        break;
      case 4:
        target = l.outputs.empty() ? root / "fresh" : l.outputs.begin()->first;
        break;
      case 5:
        target = l.touched.empty() ? root : l.touched.begin()->first;
        break;
      case 6:
        target = l.links.empty() ? root / "fresh" : l.links.front();
        break;
      default:
        target = l.files.empty() ? root / "fresh" : l.files.begin()->first / "below";
        break;
    }
    if (given.empty()) {
      given = std::bernoulli_distribution(0.5)(rng) ? target.string()
                                                    : target.lexically_relative(cwd).string();
      if (given.empty()) given = ".";
      if (std::bernoulli_distribution(0.2)(rng)) given += "/";
    }
    const bool expect = MayWrite(l, target, cwd, kind);
    const Attempt a = try_write(given, kind);
    EXPECT_EQ(a.written, expect) << "target " << target << " given '" << given << "' from " << cwd
                                 << ": " << a.message;
    if (a.written) {
      ++written;
      EXPECT_TRUE(fs::is_regular_file(target / kOutputMarker)) << target;
    } else {
      ++refused;
      // One line, naming the path as given.
      EXPECT_EQ(std::count(a.message.begin(), a.message.end(), '\n'), 1) << a.message;
      EXPECT_NE(a.message.find(given), std::string::npos) << a.message;
      EXPECT_NE(a.message.find("refusing"), std::string::npos) << a.message;
    }
    // Every user file is still there, byte for byte; every user directory too.
    for (const auto& [p, bytes] : l.files) {
      ASSERT_TRUE(fs::is_regular_file(fs::symlink_status(p))) << p << " is gone";
      EXPECT_EQ(Slurp(p), bytes) << p;
    }
    for (const fs::path& d : l.dirs) EXPECT_TRUE(fs::is_directory(d)) << d << " is gone";
    for (const fs::path& link : l.links) EXPECT_TRUE(fs::is_symlink(link)) << link;
    // Earlier outputs that were not the target are untouched; the target's
    // was replaced only when writing was allowed.
    for (const auto& [p, files] : l.output_files) {
      if (a.written && p == target) continue;
      for (const auto& [f, bytes] : files) EXPECT_EQ(Slurp(f), bytes) << f;
    }
    // Nothing left behind: no staging or set-aside directories.
    for (const auto& e : fs::recursive_directory_iterator(root)) {
      const std::string name = e.path().filename().string();
      EXPECT_EQ(name.find(".partial-"), std::string::npos) << e.path();
      EXPECT_EQ(name.find(".old-"), std::string::npos) << e.path();
    }
    const fs::path parent = target.parent_path();
    if (!a.written && !fs::exists(fs::symlink_status(target)) && fs::is_directory(parent))
      EXPECT_TRUE(std::find(l.dirs.begin(), l.dirs.end(), parent) != l.dirs.end())
          << "a parent created for a refused output is left: " << parent;
  }
  EXPECT_GT(written, count / 5);
  EXPECT_GT(refused, count / 5);
  std::cout << fmt::format("{} layouts: {} written, {} refused\n", count, written, refused);
}

TEST(OutputDirectory, ThousandRandomLayoutsKeepEveryUserFile) {
  const fs::path scratch = FreshTempDir("layouts");
  CheckRandomLayouts(scratch, 1000, 20261216, [](const std::string& given, OutputKind kind) {
    Attempt a;
    try {
      OutputDirectory out(given, kind);
      WriteBytes(out.File("summary.json"), "{\"tag\": \"new\"}\n");
      if (kind == OutputKind::kScenarioGrid) {
        fs::create_directory(out.File("p"));
        WriteBytes(out.File("p/b.txt"), "new\n");
      }
      out.Commit();
      a.written = true;
      EXPECT_EQ(Slurp(out.target() / "summary.json"), "{\"tag\": \"new\"}\n");
      EXPECT_FALSE(fs::exists(out.target() / "point")) << "the earlier output's files are left";
    } catch (const InputError& e) {
      a.message = std::string(e.what()) + "\n";
    }
    return a;
  });
}

// The same property through the program: `intman run` and `intman scenario
// generate`, each refusal one line with exit status 2.
TEST(OutputDirectory, RandomLayoutsThroughTheProgram) {
  const fs::path scratch = FreshTempDir("cli_layouts");
  CheckRandomLayouts(scratch, 120, 7, [](const std::string& given, OutputKind kind) {
    const std::string quoted = "'" + given + "'";
    const std::string cmd =
        kind == OutputKind::kRun
            ? IntmanExe() + " run --backend kinematic --duration 3 --warmup 0 --quiet --out " +
                  quoted
            : IntmanExe() +
                  " scenario generate --seeds 1 --set timing.duration_s=3 --set "
                  "timing.warmup_s=0 --quiet --out " +
                  quoted;
    const auto r = RunCommand(cmd);  // a refusal prints its one line and nothing else
    Attempt a;
    a.exit_code = r.exit_code;
    a.written = r.exit_code == 0;
    a.message = r.output;
    if (!a.written) {
      EXPECT_EQ(r.exit_code, 2) << r.output;
      EXPECT_EQ(r.output.rfind("intman: error: ", 0), 0u) << r.output;
    }
    return a;
  });
}

TEST(WriteTextFile, ReportsAFileThatDidNotGetItsBytes) {
  // /dev/full accepts the open and refuses every write (ENOSPC), as a full disk
  // does: summary.json and geometry.json were once written without a check.
  try {
    WriteTextFile("/dev/full", std::string(1 << 16, 'x'));
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()), "/dev/full: cannot write");
  }
  const auto dir = FreshTempDir("write_text_file");
  WriteTextFile(dir / "a.json", "{}\n");
  std::ifstream in(dir / "a.json");
  std::stringstream ss;
  ss << in.rdbuf();
  EXPECT_EQ(ss.str(), "{}\n");
  EXPECT_THROW(WriteTextFile(dir / "missing" / "a.json", "{}"), std::runtime_error);
}

TEST(OutputDirectory, WithoutCommitNothingIsLeftNotEvenTheParentsItCreated) {
  const fs::path scratch = FreshTempDir("no_commit");
  {
    OutputDirectory out((scratch / "a" / "b" / "run").string(), OutputKind::kRun);
    WriteBytes(out.File("robots.csv"), "robot\n");
    EXPECT_TRUE(fs::is_directory(scratch / "a" / "b"));
  }
  EXPECT_TRUE(fs::is_empty(scratch));
}

// A record that cannot be made again (the lab's session) is kept when the
// work fails: beside the target, marked, with the parents it created; the
// target as it was.
TEST(OutputDirectory, KeptAfterAFailureItStaysBesideTheTargetAndTheTargetAsItWas) {
  const fs::path scratch = FreshTempDir("keep");
  WriteOutput(scratch / "a" / "run", OutputKind::kRun, "old");
  fs::path kept;
  {
    OutputDirectory out((scratch / "a" / "run").string(), OutputKind::kRun);
    WriteBytes(out.File("lab_session.jsonl.gz"), "session");
    kept = out.Keep();
  }
  EXPECT_EQ(kept.parent_path(), scratch / "a");
  EXPECT_TRUE(kept.filename().string().starts_with("run.failed-")) << kept;
  EXPECT_EQ(Slurp(kept / "lab_session.jsonl.gz"), "session");
  EXPECT_TRUE(fs::exists(kept / std::string(kOutputMarker)));
  EXPECT_EQ(Slurp(scratch / "a" / "run" / "point" / "robots.csv"), "robot\nold\n");
  for (const auto& e : fs::directory_iterator(scratch / "a"))
    EXPECT_EQ(e.path().filename().string().find(".partial-"), std::string::npos) << e.path();
  // Where no output was: the parents it created stay, holding it.
  {
    OutputDirectory out((scratch / "b" / "c" / "run").string(), OutputKind::kRun);
    kept = out.Keep();
  }
  EXPECT_EQ(kept.parent_path(), scratch / "b" / "c");
  EXPECT_FALSE(fs::exists(scratch / "b" / "c" / "run"));
}

TEST(OutputDirectory, ARunDoesNotReplaceAScenarioGridNorTheReverse) {
  const fs::path scratch = FreshTempDir("kinds");
  WriteOutput(scratch / "grid", OutputKind::kScenarioGrid, "g");
  WriteOutput(scratch / "run", OutputKind::kRun, "r");
  EXPECT_THROW(OutputDirectory((scratch / "grid").string(), OutputKind::kRun), InputError);
  EXPECT_THROW(OutputDirectory((scratch / "run").string(), OutputKind::kScenarioGrid), InputError);
  EXPECT_NO_THROW(WriteOutput(scratch / "run", OutputKind::kRun, "r2"));
  EXPECT_EQ(Slurp(scratch / "run" / "point" / "robots.csv"), "robot\nr2\n");
}

TEST(OutputDirectory, AMarkerThatDoesNotListAFileDoesNotLetItBeDeleted) {
  const fs::path scratch = FreshTempDir("forged");
  fs::create_directories(scratch / "d");
  WriteBytes(scratch / "d" / "thesis.tex", "precious");
  WriteBytes(scratch / "d" / std::string(kOutputMarker),
             R"({"written_by": "intman", "kind": "run", "entries": ["summary.json"]})");
  try {
    OutputDirectory out((scratch / "d").string(), OutputKind::kRun);
    FAIL() << "replaced a directory holding a file intman did not write";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("thesis.tex"), std::string::npos) << e.what();
  }
  EXPECT_EQ(Slurp(scratch / "d" / "thesis.tex"), "precious");
}

TEST(OutputDirectory, FilesAddedDuringTheRunKeepTheOldOutputAndAreNotDeleted) {
  const fs::path scratch = FreshTempDir("added_during");
  WriteOutput(scratch / "run", OutputKind::kRun, "old");
  {
    OutputDirectory out((scratch / "run").string(), OutputKind::kRun);
    WriteBytes(out.File("summary.json"), "new");
    WriteBytes(scratch / "run" / "fcd.xml", "the user's");  // e.g. SUMO told to write here
    EXPECT_THROW(out.Commit(), InputError);
  }
  EXPECT_EQ(Slurp(scratch / "run" / "fcd.xml"), "the user's");
  EXPECT_EQ(Slurp(scratch / "run" / "point" / "robots.csv"), "robot\nold\n");
  for (const auto& e : fs::directory_iterator(scratch))
    EXPECT_EQ(e.path().filename().string().find(".partial-"), std::string::npos) << e.path();
}

// Through the program: the first examples of the issue, on scratch paths.
TEST(RunOutput, OutIntoTheWorkingDirectoryIsRefusedAndItsFilesKept) {
  const fs::path d = FreshTempDir("cwd") / "d";
  fs::create_directories(d);
  WriteBytes(d / "notes.txt", "x\n");
  const auto r = RunCommand("cd '" + d.string() + "' && " + IntmanExe() +
                            " run --backend kinematic --duration 3 --warmup 0 --quiet --out .");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_EQ(r.output,
            "intman: error: --out .: is the working directory; refusing to write there\n");
  EXPECT_EQ(Slurp(d / "notes.txt"), "x\n");
  EXPECT_EQ(std::distance(fs::directory_iterator(d), fs::directory_iterator()), 1);
}

TEST(RunOutput, TheHomeDirectoryIsRefused) {
  // A made-up home inside the scratch directory: never the real one.
  const fs::path home = FreshTempDir("home") / "ada";
  fs::create_directories(home / "runs");
  const auto r = RunCommand("HOME='" + home.string() + "' " + IntmanExe() +
                            " run --backend kinematic --duration 3 --warmup 0 --quiet --out '" +
                            (home / "runs" / "..").string() + "'");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("is the home directory"), std::string::npos) << r.output;
  EXPECT_TRUE(fs::is_directory(home / "runs"));
}

TEST(RunOutput, ARerunReplacesTheEarlierRunAndTheErrorNamesTheGivenPath) {
  const fs::path scratch = FreshTempDir("rerun");
  const std::string run = IntmanExe() +
                          " run --backend kinematic --duration 10 --warmup 0 --quiet --out '" +
                          (scratch / "r").string() + "' ";
  ASSERT_EQ(RunCommand(run + "--seed 1").exit_code, 0);
  const std::string first = Slurp(scratch / "r" / "robots.csv");
  const auto again = RunCommand(run + "--seed 2");
  ASSERT_EQ(again.exit_code, 0) << again.output;
  EXPECT_NE(Slurp(scratch / "r" / "robots.csv"), first);
  EXPECT_NE(Slurp(scratch / "r" / "summary.json").find("\"seed\": 2"), std::string::npos);
  EXPECT_EQ(std::distance(fs::directory_iterator(scratch), fs::directory_iterator()), 1);

  // /proc cannot hold a directory: the error names the path given, not the
  // staging directory beside it.
  const auto proc = RunCommand(IntmanExe() + " run --backend kinematic --quiet --out /proc/x");
  EXPECT_EQ(proc.exit_code, 2) << proc.output;
  EXPECT_EQ(
      proc.output.rfind("intman: error: --out /proc/x: cannot create a directory in /proc", 0), 0u)
      << proc.output;
  EXPECT_EQ(proc.output.find(".partial"), std::string::npos) << proc.output;
}

}  // namespace
}  // namespace intman
