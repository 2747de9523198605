#include "util/subprocess.hpp"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>

#include <cerrno>
#include <chrono>
#include <csignal>
#include <fstream>
#include <thread>

extern char** environ;

namespace intman {

ProgramEnd RunProgram(const std::vector<std::string>& argv, const std::filesystem::path& cwd,
                      const std::filesystem::path& log,
                      const volatile std::sig_atomic_t* interrupted) {
  std::vector<char*> args;
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  const std::string dir = cwd.string();
  const std::string log_path = (log.is_absolute() ? log : cwd / log).string();
  posix_spawn_file_actions_t actions;
  ProgramEnd end;
  if ((end.spawn_errno = posix_spawn_file_actions_init(&actions)) != 0) return end;
  int failed = posix_spawn_file_actions_addchdir_np(&actions, dir.c_str());
  if (!failed)
    failed = posix_spawn_file_actions_addopen(&actions, 1, log_path.c_str(),
                                              O_WRONLY | O_CREAT | O_TRUNC, 0644);
  if (!failed) failed = posix_spawn_file_actions_adddup2(&actions, 1, 2);
  if (!failed) failed = posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
  pid_t pid = 0;
  if (!failed) failed = posix_spawnp(&pid, args[0], &actions, nullptr, args.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if ((end.spawn_errno = failed) != 0) return end;
  // Polled, so that an interrupt of this process (not of its group) ends the
  // program too, within 20 ms.
  int status = 0;
  bool killed = false;
  for (;;) {
    const pid_t done = waitpid(pid, &status, WNOHANG);
    if (done == pid) break;
    if (done < 0 && errno != EINTR) {
      end.spawn_errno = errno;
      return end;
    }
    if (interrupted && *interrupted && !killed) {
      kill(pid, SIGTERM);
      killed = true;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  if (WIFEXITED(status)) end.exit_code = WEXITSTATUS(status);
  if (WIFSIGNALED(status)) end.signal = WTERMSIG(status);
  return end;
}

std::string ErrorLineOf(const std::filesystem::path& log) {
  std::ifstream in(log);
  std::string line, last, error;
  while (std::getline(in, line)) {
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    last = line;
    if (line.rfind("Error:", 0) == 0) error = line;
  }
  return error.empty() ? last : error;
}

}  // namespace intman
