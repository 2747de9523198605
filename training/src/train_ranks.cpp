// intman-train's MPI ranks (train_ranks.hpp).
#include "train_ranks.hpp"

#include <mpi.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <thread>

namespace intman::training {
namespace {

// The largest piece one MPI call carries (its counts are int).
constexpr uint64_t kPiece = uint64_t{1} << 30;

// Waits for a non-blocking request with short sleeps: Open MPI's blocking
// calls poll at full speed, and a rank that has finished its tasks would
// take a core from one still learning on the same host.
void Wait(MPI_Request& request) {
  int done = 0;
  while (true) {
    MPI_Test(&request, &done, MPI_STATUS_IGNORE);
    if (done) return;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
}

void SendBytes(const std::string& bytes, int to) {
  uint64_t size = bytes.size();
  MPI_Request r;
  MPI_Isend(&size, 1, MPI_UINT64_T, to, 0, MPI_COMM_WORLD, &r);
  Wait(r);
  for (uint64_t at = 0; at < size; at += kPiece) {
    const int n = static_cast<int>(std::min(kPiece, size - at));
    MPI_Isend(bytes.data() + at, n, MPI_BYTE, to, 0, MPI_COMM_WORLD, &r);
    Wait(r);
  }
}

std::string ReceiveBytes(int from) {
  uint64_t size = 0;
  MPI_Request r;
  MPI_Irecv(&size, 1, MPI_UINT64_T, from, 0, MPI_COMM_WORLD, &r);
  Wait(r);
  std::string bytes(size, '\0');
  for (uint64_t at = 0; at < size; at += kPiece) {
    const int n = static_cast<int>(std::min(kPiece, size - at));
    MPI_Irecv(bytes.data() + at, n, MPI_BYTE, from, 0, MPI_COMM_WORLD, &r);
    Wait(r);
  }
  return bytes;
}

}  // namespace

TrainRanks::TrainRanks() {
  if (std::getenv("OMPI_COMM_WORLD_SIZE") == nullptr && std::getenv("PMIX_RANK") == nullptr) return;
  MPI_Init(nullptr, nullptr);
  initialised_ = true;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
  MPI_Comm_size(MPI_COMM_WORLD, &size_);
}

TrainRanks::~TrainRanks() {
  if (initialised_) MPI_Finalize();
}

std::string TrainRanks::Broadcast(const std::string& bytes) const {
  if (!initialised_) return bytes;
  uint64_t size = bytes.size();
  MPI_Request r;
  MPI_Ibcast(&size, 1, MPI_UINT64_T, 0, MPI_COMM_WORLD, &r);
  Wait(r);
  std::string out = rank_ == 0 ? bytes : std::string(size, '\0');
  for (uint64_t at = 0; at < size; at += kPiece) {
    const int n = static_cast<int>(std::min(kPiece, size - at));
    MPI_Ibcast(out.data() + at, n, MPI_BYTE, 0, MPI_COMM_WORLD, &r);
    Wait(r);
  }
  return out;
}

int TrainRanks::BroadcastStatus(int status) const {
  if (!initialised_) return status;
  MPI_Request r;
  MPI_Ibcast(&status, 1, MPI_INT, 0, MPI_COMM_WORLD, &r);
  Wait(r);
  return status;
}

std::vector<std::string> TrainRanks::GatherToRank0(const std::string& bytes) const {
  if (!initialised_) return {bytes};
  if (rank_ != 0) {
    SendBytes(bytes, 0);
    return {};
  }
  std::vector<std::string> all{bytes};
  for (int from = 1; from < size_; ++from) all.push_back(ReceiveBytes(from));
  return all;
}

void TrainRanks::Abort(int status) const {
  if (initialised_) MPI_Abort(MPI_COMM_WORLD, status);
  std::exit(status);
}

}  // namespace intman::training
