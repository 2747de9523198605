#include "compare/worker_pipe.hpp"

#include <cerrno>

#include <unistd.h>

namespace intman {

void WriteAllOrExit(int fd, const std::string& text) {
  size_t done = 0;
  while (done < text.size()) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) _exit(3);
    done += static_cast<size_t>(n);
  }
}

}  // namespace intman
