#include "bad_input.hpp"

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <thread>

#include "run_helpers.hpp"

namespace intman::testing {
namespace fs = std::filesystem;

std::map<std::string, std::string> Tree(const fs::path& dir) {
  std::map<std::string, std::string> tree;
  for (auto it = fs::recursive_directory_iterator(dir); it != fs::recursive_directory_iterator();
       ++it) {
    const std::string rel = it->path().lexically_relative(dir).generic_string();
    if (it->is_directory() && !it->is_symlink())
      tree[rel + "/"] = "";
    else
      tree[rel] = Slurp(it->path());
  }
  return tree;
}

namespace {

std::string Trimmed(std::string s) {
  while (!s.empty() && (s.back() == '\n' || s.back() == ' ')) s.pop_back();
  return s;
}

}  // namespace

void ExpectCleanRefusal(const std::string& name, const std::string& program,
                        const BadInputCase& c) {
  const fs::path dir = FreshTempDir(name);
  for (const auto& [rel, bytes] : c.files) {
    const fs::path p = dir / rel;
    if (!rel.empty() && rel.back() == '/') {
      fs::create_directories(p);
      continue;
    }
    fs::create_directories(p.parent_path());
    std::ofstream(p, std::ios::binary) << bytes;
  }
  const auto before = Tree(dir);
  const auto start = std::chrono::steady_clock::now();
  // `timeout` so that a case that would run for hours fails instead of
  // hanging the suite; -k: SIGKILL if it ignores SIGTERM.
  const auto r = RunCommand("cd '" + dir.string() + "' && timeout -k 5 " +
                            std::to_string(static_cast<int>(c.time_limit_s)) + " " + c.command +
                            " </dev/null");
  const double wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const std::string out = Trimmed(r.output);
  SCOPED_TRACE(c.command);
  EXPECT_EQ(r.exit_code, c.exit_code) << out;
  EXPECT_EQ(out.find('\n'), std::string::npos) << "more than one line:\n" << out;
  EXPECT_EQ(out.rfind(program + ": error: ", 0), 0u) << out;
  EXPECT_NE(out.find(c.expect), std::string::npos) << "expected '" << c.expect << "' in: " << out;
  EXPECT_EQ(out.find("internal error"), std::string::npos) << out;
  EXPECT_LT(wall_s, c.time_limit_s) << out;
  const auto after = Tree(dir);
  for (const auto& [rel, bytes] : before) {
    const auto it = after.find(rel);
    if (it == after.end())
      ADD_FAILURE() << rel << " was removed";
    else
      EXPECT_TRUE(it->second == bytes) << rel << " was changed";
  }
  for (const auto& [rel, bytes] : after)
    if (!before.count(rel)) ADD_FAILURE() << rel << " was written";
}

InterruptResult InterruptAfter(const std::string& exe, const std::vector<std::string>& args,
                               const fs::path& dir, double delay_s, int signal) {
  const pid_t child = fork();
  if (child < 0) throw std::runtime_error("fork failed");
  if (child == 0) {
    if (chdir(dir.c_str()) != 0) _exit(99);
    std::vector<char*> argv{const_cast<char*>(exe.c_str())};
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    execv(exe.c_str(), argv.data());
    _exit(98);
  }
  std::this_thread::sleep_for(std::chrono::duration<double>(delay_s));
  kill(child, signal);
  const auto sent = std::chrono::steady_clock::now();
  int status = 0;
  waitpid(child, &status, 0);
  InterruptResult r;
  r.after_signal_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - sent).count();
  r.exited = WIFEXITED(status);
  r.status = r.exited ? WEXITSTATUS(status) : WTERMSIG(status);
  return r;
}

void ExpectCleanRefusals(const std::string& program, const std::vector<BadInputCase>& table) {
  for (size_t i = 0; i < table.size(); ++i)
    ExpectCleanRefusal("case" + std::to_string(i), program, table[i]);
}

}  // namespace intman::testing
