#include "compare/compare_mpi.hpp"

#include <fmt/format.h>
#include <mpi.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <stdexcept>
#include <string>
#include <thread>

#include "compare/work_dirs.hpp"
#include "util/input_error.hpp"

namespace intman {
namespace fs = std::filesystem;

namespace {

// Waits for a non-blocking MPI request with short sleeps: Open MPI's blocking
// calls poll at full speed.
void Wait(MPI_Request& request) {
  int done = 0;
  while (true) {
    MPI_Test(&request, &done, MPI_STATUS_IGNORE);
    if (done) return;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
}

std::string RankDirName(int rank, int size) { return fmt::format("{}-of-{}", rank + 1, size); }

}  // namespace

MpiWorld::MpiWorld() {
  // Launched by mpirun (Open MPI) or by a PMIx launcher such as srun.
  if (std::getenv("OMPI_COMM_WORLD_SIZE") == nullptr && std::getenv("PMIX_RANK") == nullptr) return;
  MPI_Init(nullptr, nullptr);
  initialised_ = true;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
  MPI_Comm_size(MPI_COMM_WORLD, &size_);
  // The ranks on this host: those that share its memory.
  MPI_Comm host;
  MPI_Comm_split_type(MPI_COMM_WORLD, MPI_COMM_TYPE_SHARED, rank_, MPI_INFO_NULL, &host);
  MPI_Comm_size(host, &local_size_);
  MPI_Comm_free(&host);
}

MpiWorld::~MpiWorld() {
  if (initialised_) MPI_Finalize();
}

std::vector<long> MpiWorld::AllGather(const std::vector<long>& values) const {
  if (!initialised_) return values;
  std::vector<long> all(values.size() * static_cast<size_t>(size_));
  MPI_Request request;
  MPI_Iallgather(values.data(), static_cast<int>(values.size()), MPI_LONG, all.data(),
                 static_cast<int>(values.size()), MPI_LONG, MPI_COMM_WORLD, &request);
  Wait(request);
  return all;
}

int MpiWorld::BroadcastFromRank0(int value) const {
  if (!initialised_) return value;
  MPI_Request request;
  MPI_Ibcast(&value, 1, MPI_INT, 0, MPI_COMM_WORLD, &request);
  Wait(request);
  return value;
}

void MpiWorld::Abort(int code) const {
  if (initialised_) MPI_Abort(MPI_COMM_WORLD, code);
  std::exit(code);
}

std::optional<CompareReport> RunComparisonOverRanks(const MpiWorld& world,
                                                    const CompareSettings& settings,
                                                    const fs::path& dir, int workers, bool progress,
                                                    const std::atomic<bool>& stop) {
  const auto start = std::chrono::steady_clock::now();
  const int n = world.size();
  const fs::path ranks_dir = dir / "ranks";
  // Rank 0 checks the directory and the settings; the others wait for its word.
  int status = 0;
  std::exception_ptr failure;
  if (world.rank() == 0) {
    try {
      if (settings.shard_count > 1)
        throw InputError("--shard: not with mpirun (the ranks are the shards)");
      PrepareComparisonDirectory(settings, dir);
      std::error_code ec;
      // Rank directories of another number of ranks: resuming needs that number.
      for (const auto& entry : fs::directory_iterator(ranks_dir, ec)) {
        int k = 0, of = 0, used = 0;
        const std::string base = entry.path().filename().string();
        if (std::sscanf(base.c_str(), "%d-of-%d%n", &k, &of, &used) == 2 &&
            used == static_cast<int>(base.size()) && of != n)
          throw InputError(fmt::format(
              "{}: holds a comparison run over {} MPI ranks; resume it with mpirun -np {}, or "
              "give another --out",
              dir.string(), of, of));
      }
      fs::create_directories(ranks_dir, ec);
      if (ec)
        throw InputError(fmt::format("{}: cannot create: {}", ranks_dir.string(), ec.message()));
    } catch (const InputError&) {
      status = 2;
      failure = std::current_exception();
    } catch (...) {
      status = 1;
      failure = std::current_exception();
    }
  }
  status = world.BroadcastFromRank0(status);
  if (failure) std::rethrow_exception(failure);
  if (status != 0) return std::nullopt;

  // This rank's shard.
  CompareSettings shard = settings;
  shard.shard_index = world.rank() + 1;
  shard.shard_count = n;
  CompareReport mine;
  try {
    // Rank 1 shows its own shard's progress: about 1/N of the comparison.
    mine = RunComparison(shard, ranks_dir / RankDirName(world.rank(), n), workers, progress, stop,
                         fmt::format("compare, rank 1 of {} (its shard {}/{})", n, 1, n));
  } catch (const std::exception& e) {
    std::cerr << fmt::format("intman: error: MPI rank {}/{}: {}\n", world.rank() + 1, n, e.what());
    world.Abort(dynamic_cast<const InputError*>(&e) ? 2 : 1);
  }
  const std::vector<long> all =
      world.AllGather({mine.jobs, mine.done_before, mine.ran, mine.failed, mine.check_violations,
                       mine.world_collisions, mine.interrupted ? 1L : 0L});
  CompareReport total;
  for (int r = 0; r < n; ++r) {
    const long* v = all.data() + 7 * r;
    total.jobs += v[0];
    total.done_before += v[1];
    total.ran += v[2];
    total.failed += v[3];
    total.check_violations += v[4];
    total.world_collisions += v[5];
    total.interrupted = total.interrupted || v[6] != 0;
  }
  if (world.rank() == 0 && !total.interrupted) {
    // The merged comparison, written apart and then moved into DIR: every
    // file it replaces there is one of an earlier merge of this comparison.
    std::vector<fs::path> shards;
    for (int r = 0; r < n; ++r) shards.push_back(ranks_dir / RankDirName(r, n));
    // A directory of this process's own (mkdtemp), so that removing it
    // removes nothing but the merge.
    const fs::path merged = MakeHiddenDirectory(dir, "merged");
    std::error_code ec;
    CompareReport m;
    try {
      m = MergeShards(shards, merged, settings.Worlds(), &stop);
    } catch (...) {
      fs::remove_all(merged, ec);
      throw;
    }
    for (const auto& entry : fs::directory_iterator(merged))
      if (entry.is_regular_file()) fs::rename(entry.path(), dir / entry.path().filename());
    fs::remove_all(merged, ec);
    total.plots_problem = m.plots_problem;
  }
  total.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return total;
}

}  // namespace intman
