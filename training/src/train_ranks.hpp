#pragma once
// intman-train under `mpirun -np N` (Open MPI): the ranks of the job, and
// the few messages cml's procedure sends between them (docs/design.md §8.3).
// Rank 0 writes every file; the other ranks compute and send it their
// results as bytes, so they need no file system of theirs to write on.
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace intman::training {

// Thrown on a rank other than 0 when rank 0 has said that the job stops (a
// task failed, or the settings were refused): rank 0 says why in one line,
// this rank ends quietly with the same exit status.
class RankStopped : public std::runtime_error {
 public:
  explicit RankStopped(int status)
      : std::runtime_error("stopped by rank 1's word"), status_(status) {}
  int status() const { return status_; }

 private:
  int status_;
};

// The MPI world of this process: initialised only when a launcher started it
// (mpirun, srun: their environment variables say so, as for intman compare);
// otherwise one rank and no MPI call at all, so that a plain intman-train
// behaves as it always has.
class TrainRanks {
 public:
  TrainRanks();
  ~TrainRanks();
  TrainRanks(const TrainRanks&) = delete;
  TrainRanks& operator=(const TrainRanks&) = delete;

  int rank() const { return rank_; }  // 0-based; messages say rank + 1
  int size() const { return size_; }
  bool active() const { return initialised_; }

  // Rank 0's `bytes` on every rank (any size: sent in pieces under 2^31).
  std::string Broadcast(const std::string& bytes) const;
  int BroadcastStatus(int status) const;
  // Every rank's `bytes` on rank 0, in rank order (rank 0's own first); an
  // empty vector elsewhere.
  std::vector<std::string> GatherToRank0(const std::string& bytes) const;
  [[noreturn]] void Abort(int status) const;  // ends every rank of the job

 private:
  bool initialised_ = false;
  int rank_ = 0, size_ = 1;
};

}  // namespace intman::training
