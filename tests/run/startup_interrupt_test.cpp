// SIGINT while SUMO starts (libsumo loading the scenario): the run ends with
// its one line and exit status 130, and nothing is left, no staging
// directory either (docs/design.md §9.6). The test holds SUMO in its start-up
// deterministically: an additional file that is a FIFO, which SUMO's loader
// opens and reads; opening its other end returns exactly when SUMO is there.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <string>
#include <thread>

#include "bad_input.hpp"
#include "run_helpers.hpp"

namespace intman {
namespace {

namespace fs = std::filesystem;

TEST(StartupInterrupt, SigintWhileSumoStartsLeavesNothingAndSaysSoInOneLine) {
  const fs::path dir = testing::FreshTempDir("sumo");
  const fs::path fifo = dir / "held.add.xml";
  ASSERT_EQ(mkfifo(fifo.c_str(), 0600), 0);
  const std::string cmd = "cd '" + dir.string() + "' && exec " + testing::IntmanExe() +
                          " run --quiet --backend sumo --duration 60 --warmup 0 --out r -- "
                          "--additional-files held.add.xml 2> err.txt > /dev/null";
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    execl("/bin/sh", "sh", "-c", cmd.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  // SUMO opens the FIFO to read it while it loads: from then on it waits for
  // this end (a bound of 60 s against a run that never gets there).
  int fd = -1, status = 0;
  bool ended = false;
  for (int i = 0; i < 6000 && fd < 0 && !ended; ++i) {
    fd = open(fifo.c_str(), O_WRONLY | O_NONBLOCK);
    if (fd >= 0) break;
    ended = waitpid(pid, &status, WNOHANG) == pid;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  if (fd < 0 && !ended) kill(pid, SIGKILL), waitpid(pid, &status, 0);
  ASSERT_GE(fd, 0) << "SUMO never opened " << fifo << ": " << testing::Slurp(dir / "err.txt");
  kill(pid, SIGINT);
  // The file SUMO waits for, complete, each time it opens it (it reads its
  // additional files twice): its start-up finishes, then the interrupt ends the run.
  const std::string additional = "<additional/>\n";
  for (int i = 0; i < 6000 && !ended; ++i) {
    if (fd >= 0) {
      EXPECT_EQ(write(fd, additional.data(), additional.size()),
                static_cast<ssize_t>(additional.size()));
      close(fd);
    }
    ended = waitpid(pid, &status, WNOHANG) == pid;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    fd = ended ? -1 : open(fifo.c_str(), O_WRONLY | O_NONBLOCK);
  }
  if (!ended) kill(pid, SIGKILL), waitpid(pid, &status, 0);
  ASSERT_TRUE(ended) << "intman still runs";
  ASSERT_TRUE(WIFEXITED(status)) << "killed by signal " << WTERMSIG(status);
  EXPECT_EQ(WEXITSTATUS(status), 130) << testing::Slurp(dir / "err.txt");
  EXPECT_EQ(testing::Slurp(dir / "err.txt"),
            "intman: interrupted (signal 2): " + (dir / "r").string() +
                " is not written (an earlier run there is kept)\n");
  fs::remove(fifo);
  fs::remove(dir / "err.txt");
  EXPECT_TRUE(testing::Tree(dir).empty()) << "left behind: " << testing::Tree(dir).begin()->first;
}

}  // namespace
}  // namespace intman
