#pragma once
// The sweep across MPI ranks (docs/sweeps.md §5): rank 0 reads the specification,
// computes runs on its own threads, hands out the others in batches to the ranks that
// ask for work, and alone writes the file. Built when CMake finds MPI.

#include <filesystem>
#include <map>
#include <vector>

#include "quadsim/ensemble/runner.hpp"
#include "quadsim/ensemble/sweep_job.hpp"

namespace quadsim::cli {

// MPI_Init_thread (only each process's main thread calls MPI) and MPI_Finalize, when
// the process was started by an MPI launcher; otherwise a session of one rank.
class MpiSession {
 public:
  MpiSession(int& argc, char**& argv);
  ~MpiSession();
  MpiSession(const MpiSession&) = delete;
  MpiSession& operator=(const MpiSession&) = delete;

  int rank() const { return rank_; }
  int size() const { return size_; }
  int ranks_on_this_node() const { return node_ranks_; }

  // Rank 0: sends the specification to the other ranks (they start working).
  void start(const ensemble::SweepJob& job, int threads_option, const std::filesystem::path& out);
  // Rank 0, when the sweep ends without start() (bad input): the other ranks exit with
  // this code too.
  void cancel(int exit_code);
  bool started() const { return started_; }

  // Ranks > 0: waits for the specification, then computes batches until rank 0 has no
  // more. Returns the exit code (rank 0's, when it cancels).
  int serve_rank();

 private:
  int rank_ = 0, size_ = 1, node_ranks_ = 1;
  bool initialized_ = false;
  bool started_ = false;
};

// Rank 0's view of the other ranks.
class MpiWorkers final : public ensemble::RemoteWorkers {
 public:
  MpiWorkers(const MpiSession& session, int local_threads);
  int threads() const override;
  bool poll(ensemble::WorkQueue& work, std::vector<ensemble::ComputedRow>& rows) override;
  bool finished() const override;
  void stop() override;
  [[noreturn]] void abort(int exit_code) override;

 private:
  int local_threads_ = 0;            // rank 0's, for batch sizes
  std::map<int, int> threads_;       // per remote rank, from its requests
  std::vector<bool> finished_;
};

}  // namespace quadsim::cli
