#pragma once
// The worker processes of `intman compare` and `intman optgap` answer their
// parent over a pipe.
#include <string>

namespace intman {

// Writes all of `text` to `fd`, retrying short writes and EINTR; a worker
// whose parent is gone has no one to answer and ends with _exit(3).
void WriteAllOrExit(int fd, const std::string& text);

}  // namespace intman
