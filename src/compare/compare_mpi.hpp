#pragma once
// intman compare under `mpirun -np N` (Open MPI): the jobs spread over the
// ranks, on one host or many, with the rows one local run writes.
//
// Rank K (1 ... N) runs the shard K/N of the comparison (the jobs whose
// index % N == K - 1) in DIR/ranks/K-of-N, a comparison directory of its own
// that resumes like any other, with its own worker processes (-j, by default
// this host's cores shared among its ranks). When every rank has finished,
// rank 1 merges the shards (MergeShards) and moves the result into DIR:
// compare.json, streams.csv, tables.csv and the plots are those of a local
// run. DIR must be on a file system that every rank sees (as on a cluster).
#include <atomic>
#include <filesystem>
#include <optional>
#include <vector>

#include "compare/compare_jobs.hpp"
#include "compare/compare_runner.hpp"

namespace intman {

// The MPI world of this process: initialised only when a launcher started it
// (mpirun, srun: their environment variables say so); otherwise one rank and
// no MPI call at all, so that a plain `intman compare` never needs MPI.
class MpiWorld {
 public:
  MpiWorld();
  ~MpiWorld();
  MpiWorld(const MpiWorld&) = delete;
  MpiWorld& operator=(const MpiWorld&) = delete;

  int rank() const { return rank_; }  // 0-based
  int size() const { return size_; }
  int ranks_on_this_host() const { return local_size_; }
  bool active() const { return size_ > 1; }

  // Every rank's values to all (MPI_Allgather; rank r's at [r * m, r * m + m)),
  // waiting without spinning a core, so that ranks that finish early do not
  // slow down those still working on the same host.
  std::vector<long> AllGather(const std::vector<long>& values) const;
  int BroadcastFromRank0(int value) const;
  [[noreturn]] void Abort(int code) const;  // ends every rank of the job

 private:
  bool initialised_ = false;
  int rank_ = 0, size_ = 1, local_size_ = 1;
};

// Runs `settings` (unsharded) over the ranks of `world` into `dir`; every rank
// calls it. The first rank (rank() == 0, "rank 1" above and in messages)
// checks and prepares `dir` first (PrepareComparisonDirectory; it throws the
// InputError, the other ranks get std::nullopt); a rank that
// fails later ends the job with MPI_Abort after saying why. The report sums
// the ranks' reports; `interrupted` when any rank was.
std::optional<CompareReport> RunComparisonOverRanks(const MpiWorld& world,
                                                    const CompareSettings& settings,
                                                    const std::filesystem::path& dir, int workers,
                                                    bool progress, const std::atomic<bool>& stop);

}  // namespace intman
