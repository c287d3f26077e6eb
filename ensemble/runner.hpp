#pragma once
// Running a sweep (docs/sweeps.md §4-§6), the library's: a pool of threads over the runs
// not yet in the file, rows appended and flushed as they complete, resuming, stopping
// when the caller asks (SweepHooks::stop_requested: the binary's signals, Python's
// KeyboardInterrupt), the final sorted file with the kept trajectories, the CSV export.
// Remote workers (MPI ranks) plug into the same loop. It installs no signal handler,
// never ends the process and prints only through the caller's hooks.

#include <atomic>
#include <condition_variable>
#include <deque>
#include <filesystem>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "quadsim/ensemble/sweep_job.hpp"

namespace quadsim::ensemble {

// The run indices still to compute, handed out one at a time (local threads) or in
// batches (remote ranks), sample by sample: every cell of sample 0, then every cell of
// sample 1, ... The runs already done are a bitmap, so that a sweep of 1e6 runs holds
// no list of them.
class WorkQueue {
 public:
  WorkQueue(long cells, long samples, std::vector<bool> done);
  std::optional<long> take();
  std::vector<long> take(std::size_t n);
  // Runs not yet handed out.
  std::size_t remaining() const;
  // Runs to compute when the queue was made.
  std::size_t total() const { return pending_; }
  void stop() { stopped_ = true; }
  bool stopped() const { return stopped_; }

 private:
  long cells_, samples_;
  std::vector<bool> done_;  // read only once made
  std::size_t pending_;
  std::atomic<long> next_{0};        // position in the sample-major order
  std::atomic<std::size_t> handed_{0};
  std::atomic<bool> stopped_{false};
};

// Results finished by worker threads, waiting for the thread that collects them.
template <class T>
class ResultQueue {
 public:
  void push(T item) {
    {
      const std::lock_guard lock(mutex_);
      items_.push_back(std::move(item));
    }
    ready_.notify_one();
  }
  // Moves every waiting result into out, waiting up to `timeout` for the first.
  void pop_all(std::vector<T>& out, std::chrono::milliseconds timeout) {
    std::unique_lock lock(mutex_);
    ready_.wait_for(lock, timeout, [this] { return !items_.empty(); });
    while (!items_.empty()) {
      out.push_back(std::move(items_.front()));
      items_.pop_front();
    }
  }

 private:
  std::mutex mutex_;
  std::condition_variable ready_;
  std::deque<T> items_;
};
using RowQueue = ResultQueue<ComputedRow>;

// The one pool of worker threads of every many-run computation (a sweep's rows in this
// process and on each MPI rank, the studies' runs): each thread takes an index from
// `take` until it has none and hands it to `task`.
class WorkerPool {
 public:
  WorkerPool(int threads, std::function<std::optional<long>()> take, std::function<void(long)> task);
  // A sweep's rows: the runs of `work`, computed (compute_row) into `rows`.
  WorkerPool(const SweepJob& job, WorkQueue& work, RowQueue& rows, int threads);
  ~WorkerPool();  // stops taking (no run starts any more) and joins
  void join();
  int threads() const { return static_cast<int>(threads_.size()); }
  bool idle() const { return active_ == 0; }

 private:
  std::function<std::optional<long>()> take_;
  std::function<void(long)> task_;
  std::atomic<bool> stopped_{false};
  std::vector<std::thread> threads_;
  std::atomic<int> active_{0};
};

// task(0) .. task(n - 1) on `threads` threads of the pool, each task independent; the
// first exception is rethrown after every thread has finished (no task starts after it).
void for_each_index(std::size_t n, int threads, const std::function<void(std::size_t)>& task);

// Runs task(0) .. task(n - 1) on `threads` threads of the pool and returns the results in
// index order. A task's exception is rethrown (the first, after every thread has
// finished). stop_requested, polled every 50 ms, stops the pool (the tasks in progress
// finish) and throws SweepInterrupted; progress(done) is called as tasks finish.
template <class R>
std::vector<R> run_all(std::size_t n, int threads, const std::function<R(std::size_t)>& task,
                       const std::function<bool()>& stop_requested = {},
                       const std::function<void(std::size_t done)>& progress = {});

// Other processes computing rows (MPI ranks), serviced from the writer's loop.
class RemoteWorkers {
 public:
  virtual ~RemoteWorkers() = default;
  // Worker threads on all other processes (for batch sizes and the summary).
  virtual int threads() const = 0;
  // Hands out batches from `work` on request and collects finished rows; returns
  // whether anything arrived.
  virtual bool poll(WorkQueue& work, std::vector<ComputedRow>& rows) = 0;
  // Every other process has been told there is no more work and has finished.
  virtual bool finished() const = 0;
  // Tells every other process to start no more runs: each finishes the runs it has in
  // progress, sends their rows and finishes (then poll() until finished()).
  virtual void stop() = 0;
  // Ends every process (after an interruption), with this exit code: for the caller,
  // after run_sweep threw SweepInterrupted.
  [[noreturn]] virtual void abort(int exit_code) = 0;
};

// What a front end plugs into a sweep: where its text goes, when it stops, the lock
// around the results file.
struct SweepHooks {
  // Polled by the thread that collects the rows, at least every 50 ms. True stops the
  // sweep: no run is started any more, the runs in progress (of this process) finish and
  // their rows are kept (written and flushed when there is a file), and SweepInterrupted
  // is thrown.
  std::function<bool()> stop_requested;
  // The summary lines (stdout for the binary); without it the sweep prints nothing.
  std::function<void(const std::string&)> write;
  // Progress and warnings (stderr for the binary); without it they go to `write`.
  std::function<void(const std::string&)> write_error;
  // Progress refreshed in place (a terminal), else a line every 10 s.
  bool terminal = false;
  // Held around every use of the results file: the HDF5 library is the serial build,
  // which the caller may use from other threads (Python: the GIL, which h5py holds
  // for its own calls). An empty function: no lock.
  std::function<std::shared_ptr<void>()> lock_files;
};

// Thrown by run_sweep and compute_sweep_rows when SweepHooks::stop_requested said so.
struct SweepInterrupted {
  long done = 0;   // runs whose rows are complete (in the file, with one)
  long total = 0;  // runs of the sweep
  bool finalizing = false;  // every row was in; stopped while the final file was written
};

struct SweepOptions {
  std::filesystem::path out;
  std::optional<std::filesystem::path> csv;
  std::filesystem::path specification;  // the input file, if any: no output may be it
  int threads = 1;
  bool resume = false;
  bool overwrite = false;
  bool quiet = false;
  const SweepHooks* hooks = nullptr;
};

// Before anything is computed: the outputs can be written (exit 2 otherwise). The
// output rule (docs/results_format.md §1): --out and --csv are regular files replaced
// only with --overwrite (an existing CSV is refused with --resume too), neither is the
// specification, and they are not the same file.
void check_output(const SweepOptions& options);

// Runs the sweep in this process (plus `remote`, if given), writes and finalises the
// file, prints the summary through the hooks. Returns 0 when the sweep is complete (runs
// that failed are results); throws SweepInterrupted when the hooks stopped it, ConfigError
// for a file that holds another sweep.
int run_sweep(const SweepJob& job, const SweepOptions& options, RemoteWorkers* remote = nullptr);

// Every run of the sweep on `threads` worker threads, without a file: the rows sorted by
// run index, as run_sweep's file holds them. Progress on stderr (or to hooks->write)
// when `progress`.
std::vector<SummaryRow> compute_sweep_rows(const SweepJob& job, int threads, bool progress,
                                           const SweepHooks* hooks = nullptr);

// The summary table of a sweep file as CSV: a header of column names, then one line per
// row; NaN as "nan", strings quoted.
void write_csv(const std::filesystem::path& results, const std::filesystem::path& csv);

// ---- run_all ----------------------------------------------------------------------

template <class R>
std::vector<R> run_all(std::size_t n, int threads, const std::function<R(std::size_t)>& task,
                       const std::function<bool()>& stop_requested, const std::function<void(std::size_t)>& progress) {
  std::vector<R> results(n);
  std::atomic<long> next{0};
  std::mutex error_mutex;
  std::exception_ptr error;
  ResultQueue<std::size_t> finished;
  std::atomic<bool> stop{false};
  std::size_t done = 0;
  {
    WorkerPool pool(
        std::max(1, std::min<int>(threads, static_cast<int>(std::max<std::size_t>(n, 1)))),
        [&]() -> std::optional<long> {
          if (stop) return std::nullopt;
          const long i = next.fetch_add(1);
          return i < static_cast<long>(n) ? std::optional<long>(i) : std::nullopt;
        },
        [&](long i) {
          try {
            results[static_cast<std::size_t>(i)] = task(static_cast<std::size_t>(i));
          } catch (...) {
            const std::lock_guard lock(error_mutex);
            if (!error) error = std::current_exception();
            stop = true;
          }
          finished.push(static_cast<std::size_t>(i));
        });
    std::vector<std::size_t> arrived;
    while (done < n && !stop) {
      if (stop_requested && stop_requested()) {
        stop = true;
        break;
      }
      arrived.clear();
      finished.pop_all(arrived, std::chrono::milliseconds(50));
      done += arrived.size();
      if (progress && !arrived.empty()) progress(done);
    }
  }  // joins: the tasks in progress finish
  if (error) std::rethrow_exception(error);
  if (stop) {
    std::vector<std::size_t> rest;
    finished.pop_all(rest, std::chrono::milliseconds(0));
    throw SweepInterrupted{static_cast<long>(done + rest.size()), static_cast<long>(n), false};
  }
  return results;
}

}  // namespace quadsim::ensemble
