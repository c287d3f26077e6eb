#include "quadsim/experiments/sweep/mpi_workers.hpp"

#include <fmt/format.h>
#include <mpi.h>

#include <algorithm>
#include <csignal>
#include <atomic>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <iostream>
#include <mutex>
#include <thread>

#include "quadsim/experiments/common/reporting.hpp"

namespace quadsim::cli {

namespace {

// Message tags. Requests carry {threads, wanted}; batches the run indices (none: no
// more work); rows one serialised SummaryRow; kFinished that a rank is done.
constexpr int kTagRequest = 1, kTagBatch = 2, kTagRow = 3, kTagFinished = 4, kTagStop = 5;
constexpr std::size_t kMaxBatch = 64;

void append_bytes(std::vector<char>& out, const void* p, std::size_t n) {
  const char* c = static_cast<const char*>(p);
  out.insert(out.end(), c, c + n);
}

std::vector<char> serialize(const SummaryRow& row) {
  std::vector<char> out;
  const std::uint64_t n = row.numbers.size(), m = row.text.size();
  append_bytes(out, &n, sizeof n);
  append_bytes(out, row.numbers.data(), n * sizeof(double));
  append_bytes(out, &m, sizeof m);
  for (const std::string& s : row.text) {
    const std::uint64_t len = s.size();
    append_bytes(out, &len, sizeof len);
    append_bytes(out, s.data(), len);
  }
  return out;
}

SummaryRow deserialize(const std::vector<char>& in) {
  SummaryRow row;
  std::size_t at = 0;
  const auto read = [&](void* p, std::size_t n) {
    if (at + n > in.size()) throw std::runtime_error("sweep: truncated row message");
    std::memcpy(p, in.data() + at, n);
    at += n;
  };
  std::uint64_t n = 0, m = 0;
  read(&n, sizeof n);
  row.numbers.resize(n);
  read(row.numbers.data(), n * sizeof(double));
  read(&m, sizeof m);
  for (std::uint64_t k = 0; k < m; ++k) {
    std::uint64_t len = 0;
    read(&len, sizeof len);
    std::string s(len, '\0');
    read(s.data(), len);
    row.text.push_back(std::move(s));
  }
  return row;
}

void broadcast_string(std::string& s, int root) {
  std::uint64_t n = s.size();
  MPI_Bcast(&n, 1, MPI_UINT64_T, root, MPI_COMM_WORLD);
  s.resize(n);
  if (n > 0) MPI_Bcast(s.data(), static_cast<int>(n), MPI_CHAR, root, MPI_COMM_WORLD);
}

// The run indices a remote rank has been given and not yet started.
class BatchQueue {
 public:
  void push(const std::vector<long>& batch) {
    {
      const std::lock_guard lock(mutex_);
      items_.insert(items_.end(), batch.begin(), batch.end());
    }
    ready_.notify_all();
  }
  void close() {
    {
      const std::lock_guard lock(mutex_);
      closed_ = true;
    }
    ready_.notify_all();
  }
  // Closed, and the runs not yet taken dropped.
  void drop_all() {
    {
      const std::lock_guard lock(mutex_);
      items_.clear();
      closed_ = true;
    }
    ready_.notify_all();
  }
  std::optional<long> take() {
    std::unique_lock lock(mutex_);
    ready_.wait(lock, [this] { return !items_.empty() || closed_; });
    if (items_.empty()) return std::nullopt;
    const long i = items_.front();
    items_.pop_front();
    return i;
  }
  std::size_t size() {
    const std::lock_guard lock(mutex_);
    return items_.size();
  }

 private:
  std::mutex mutex_;
  std::condition_variable ready_;
  std::deque<long> items_;
  bool closed_ = false;
};

}  // namespace

namespace {

// Started by an MPI launcher (mpirun, mpiexec, srun): its environment says so. Without
// one the binary runs threaded only and never initialises MPI.
bool launched_by_mpi() {
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_RANK", "PMI_SIZE"})
    if (std::getenv(v)) return true;
  return false;
}

}  // namespace

MpiSession::MpiSession(int& argc, char**& argv) {
  if (!launched_by_mpi()) return;
  initialized_ = true;
  int provided = 0;
  MPI_Init_thread(&argc, &argv, MPI_THREAD_FUNNELED, &provided);
  MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
  MPI_Comm_size(MPI_COMM_WORLD, &size_);
  MPI_Comm node;
  MPI_Comm_split_type(MPI_COMM_WORLD, MPI_COMM_TYPE_SHARED, rank_, MPI_INFO_NULL, &node);
  MPI_Comm_size(node, &node_ranks_);
  MPI_Comm_free(&node);
}

MpiSession::~MpiSession() {
  if (initialized_) MPI_Finalize();
}

void MpiSession::start(const ensemble::SweepJob& job, int threads_option, const std::filesystem::path& out) {
  if (size_ <= 1) return;
  int go[2] = {1, threads_option};
  MPI_Bcast(go, 2, MPI_INT, 0, MPI_COMM_WORLD);
  // The specification as read and the overrides, so that every rank builds the same job
  // without reading the file itself.
  std::string text = job.config.file_text, origin = job.config.origin;
  broadcast_string(text, 0);
  broadcast_string(origin, 0);
  std::uint64_t n = job.config.overrides.size();
  MPI_Bcast(&n, 1, MPI_UINT64_T, 0, MPI_COMM_WORLD);
  for (std::string o : job.config.overrides) broadcast_string(o, 0);
  // Where the ranks write the runs whose trajectories the sweep keeps (beside --out).
  std::string out_path = std::filesystem::absolute(out).string();
  broadcast_string(out_path, 0);
  started_ = true;
}

void MpiSession::cancel(int exit_code) {
  if (size_ <= 1 || started_) return;
  int go[2] = {0, exit_code};
  MPI_Bcast(go, 2, MPI_INT, 0, MPI_COMM_WORLD);
}

int MpiSession::serve_rank() {
  // Rank 0 stops the sweep (SIGINT, SIGTERM, SIGHUP: its rows kept, its file closed) and
  // then these ranks: mpirun forwards a signal it gets to every rank, and a rank that died
  // of it would leave rank 0 without its rows.
  for (const int signal : {SIGINT, SIGTERM, SIGHUP}) std::signal(signal, SIG_IGN);
  int go[2] = {0, 0};
  MPI_Bcast(go, 2, MPI_INT, 0, MPI_COMM_WORLD);
  if (go[0] == 0) return go[1];
  std::string text, origin;
  broadcast_string(text, 0);
  broadcast_string(origin, 0);
  std::uint64_t n = 0;
  MPI_Bcast(&n, 1, MPI_UINT64_T, 0, MPI_COMM_WORLD);
  std::vector<std::string> overrides(n);
  for (std::string& o : overrides) broadcast_string(o, 0);
  std::string out_path;
  broadcast_string(out_path, 0);
  const int cores = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  const int threads = go[1] > 0 ? go[1] : std::max(1, cores / node_ranks_);

  ensemble::SweepJob job;
  try {
    job = ensemble::make_sweep_job(config::load_sweep_config(text, origin, overrides));
  } catch (const std::exception& e) {
    std::cerr << fmt::format("sweep (rank {}): {}\n", rank_, e.what());
    MPI_Abort(MPI_COMM_WORLD, kExitBadInput);
  }

  BatchQueue queue;
  ensemble::RowQueue rows;
  // The pool of every many-run computation (ensemble/runner.hpp), fed by rank 0's batches.
  std::atomic<int> running{0};
  ensemble::WorkerPool pool(
      threads, [&queue] { return queue.take(); },
      [&](long i) {
        ++running;
        rows.push(ensemble::compute_row(job, i));
        --running;
      });
  // A kept run's file before its row goes to rank 0 (this thread is the rank's only user
  // of HDF5).
  const auto send = [&](const ensemble::ComputedRow& r) {
    if (r.kept) ensemble::write_kept_run(job, out_path, r.index, *r.kept);
    const std::vector<char> bytes = serialize(r.row);
    MPI_Send(bytes.data(), static_cast<int>(bytes.size()), MPI_CHAR, 0, kTagRow, MPI_COMM_WORLD);
  };

  bool outstanding = false, no_more = false;
  const auto request = [&] {
    int msg[2] = {threads, threads};
    MPI_Send(msg, 2, MPI_INT, 0, kTagRequest, MPI_COMM_WORLD);
    outstanding = true;
  };
  request();
  std::vector<ensemble::ComputedRow> done;
  while (true) {
    done.clear();
    rows.pop_all(done, std::chrono::milliseconds(1));
    for (const ensemble::ComputedRow& r : done) send(r);
    int arrived = 0;
    MPI_Status status;
    // Rank 0 was stopped (a signal): the runs not started are dropped, those in
    // progress finish and their rows go to rank 0 before this rank finishes.
    int stop = 0;
    MPI_Iprobe(0, kTagStop, MPI_COMM_WORLD, &stop, MPI_STATUS_IGNORE);
    if (stop) {
      int unused = 0;
      MPI_Recv(&unused, 1, MPI_INT, 0, kTagStop, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
      queue.drop_all();
      no_more = true;
    }
    MPI_Iprobe(0, kTagBatch, MPI_COMM_WORLD, &arrived, &status);
    if (arrived) {
      int n = 0;
      MPI_Get_count(&status, MPI_LONG, &n);
      std::vector<long> batch(static_cast<std::size_t>(n));
      MPI_Recv(batch.data(), n, MPI_LONG, 0, kTagBatch, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
      outstanding = false;
      if (batch.empty()) {
        no_more = true;
        queue.close();
      } else if (!no_more) {
        queue.push(batch);
      }
    }
    // Ask for more while the threads still have work, so that they never wait for it.
    if (!no_more && !outstanding && queue.size() < static_cast<std::size_t>(threads)) request();
    if (no_more && queue.size() == 0 && running == 0) {
      pool.join();  // the threads have seen the queue closed
      done.clear();
      rows.pop_all(done, std::chrono::milliseconds(0));
      for (const ensemble::ComputedRow& r : done) send(r);
      break;
    }
  }
  pool.join();
  int bye = threads;
  MPI_Send(&bye, 1, MPI_INT, 0, kTagFinished, MPI_COMM_WORLD);
  return kExitOk;
}

MpiWorkers::MpiWorkers(const MpiSession& session, int local_threads)
    : local_threads_(local_threads), finished_(static_cast<std::size_t>(session.size()), false) {
  finished_[0] = true;
}

int MpiWorkers::threads() const {
  int n = 0;
  for (const auto& [rank, t] : threads_) n += t;
  return n;
}

bool MpiWorkers::poll(ensemble::WorkQueue& work, std::vector<ensemble::ComputedRow>& rows) {
  bool any = false;
  while (true) {
    int arrived = 0;
    MPI_Status status;
    MPI_Iprobe(MPI_ANY_SOURCE, MPI_ANY_TAG, MPI_COMM_WORLD, &arrived, &status);
    if (!arrived) return any;
    any = true;
    const int from = status.MPI_SOURCE;
    if (status.MPI_TAG == kTagRequest) {
      int msg[2] = {1, 1};
      MPI_Recv(msg, 2, MPI_INT, from, kTagRequest, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
      threads_[from] = msg[0];
      // Guided batches: large while much is left, down to one run per thread at the end,
      // so that ranks finish together even when run costs differ by orders of magnitude.
      const std::size_t all_threads = static_cast<std::size_t>(std::max(1, local_threads_ + threads()));
      const std::size_t guided = std::min(kMaxBatch, work.remaining() / (4 * all_threads));
      const std::vector<long> batch = work.take(std::max<std::size_t>(static_cast<std::size_t>(msg[1]), guided));
      MPI_Send(batch.data(), static_cast<int>(batch.size()), MPI_LONG, from, kTagBatch, MPI_COMM_WORLD);
    } else if (status.MPI_TAG == kTagRow) {
      int n = 0;
      MPI_Get_count(&status, MPI_CHAR, &n);
      std::vector<char> bytes(static_cast<std::size_t>(n));
      MPI_Recv(bytes.data(), n, MPI_CHAR, from, kTagRow, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
      rows.push_back({0, deserialize(bytes), nullptr});  // its kept run, if any, is on disk already
    } else if (status.MPI_TAG == kTagFinished) {
      int t = 0;
      MPI_Recv(&t, 1, MPI_INT, from, kTagFinished, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
      finished_[static_cast<std::size_t>(from)] = true;
    } else {
      throw std::runtime_error(fmt::format("sweep: unexpected MPI message tag {} from rank {}", status.MPI_TAG, from));
    }
  }
}

bool MpiWorkers::finished() const {
  return std::all_of(finished_.begin(), finished_.end(), [](bool f) { return f; });
}

void MpiWorkers::stop() {
  int unused = 0;
  for (std::size_t rank = 1; rank < finished_.size(); ++rank)
    if (!finished_[rank]) MPI_Send(&unused, 1, MPI_INT, static_cast<int>(rank), kTagStop, MPI_COMM_WORLD);
}

void MpiWorkers::abort(int exit_code) {
  MPI_Abort(MPI_COMM_WORLD, exit_code);
  std::_Exit(exit_code);
}

}  // namespace quadsim::cli
