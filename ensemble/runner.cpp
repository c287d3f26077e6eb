#include "quadsim/ensemble/runner.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <exception>
#include <ctime>
#include <cstdio>
#include <fstream>
#include <thread>

#include "quadsim/config/attributes.hpp"
#include "quadsim/ensemble/run_file.hpp"
#include "quadsim/io/output_lock.hpp"
#include "quadsim/io/output_path.hpp"
#include "quadsim/io/run_schema.hpp"
#include "quadsim/ensemble/progress.hpp"

namespace quadsim::ensemble {

namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

// CPU time of the calling thread (s): what writing the rows costs, apart from the runs.
double thread_cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

// Thrown out of the final phase when the caller asks the sweep to stop there.
struct Interrupted {};

// The sweep's text and file access, through the caller's hooks: without them it prints
// nothing, never stops early and takes no lock.
struct Io {
  const SweepHooks* hooks = nullptr;
  void out(const std::string& text) const {
    if (hooks && hooks->write) hooks->write(text);
  }
  void err(const std::string& text) const {
    if (hooks && hooks->write_error)
      hooks->write_error(text);
    else
      out(text);
  }
  bool stop_requested() const { return hooks && hooks->stop_requested && hooks->stop_requested(); }
  std::shared_ptr<void> lock_files() const {
    return hooks && hooks->lock_files ? hooks->lock_files() : std::shared_ptr<void>();
  }
  Progress progress(long total, long done_before, bool enabled) const {
    const std::function<void(const std::string&)> write = [this](const std::string& text) { err(text); };
    return Progress(total, done_before, enabled && hooks && (hooks->write || hooks->write_error), write,
                    hooks != nullptr && hooks->terminal);
  }
};

// Takes the file lock again when it goes out of scope (also when unwinding).
struct Relock {
  std::shared_ptr<void>& lock;
  const Io& io;
  ~Relock() { lock = io.lock_files(); }
};

// Takes the file lock if the stack unwinds past it, so that the file objects declared
// before it are closed under the lock.
struct LockWhileUnwinding {
  std::shared_ptr<void>& lock;
  const Io& io;
  int exceptions = std::uncaught_exceptions();
  ~LockWhileUnwinding() {
    if (std::uncaught_exceptions() > exceptions) lock = io.lock_files();
  }
};

}  // namespace

// ---- queues and pool ---------------------------------------------------------------

WorkQueue::WorkQueue(long cells, long samples, std::vector<bool> done)
    : cells_(cells), samples_(samples), done_(std::move(done)) {
  pending_ = static_cast<std::size_t>(std::count(done_.begin(), done_.end(), false));
}

std::optional<long> WorkQueue::take() {
  const long total = cells_ * samples_;
  while (!stopped_) {
    const long k = next_.fetch_add(1);
    if (k >= total) return std::nullopt;
    // Position k of the sample-major order: sample k / cells, cell k % cells.
    const long index = (k % cells_) * samples_ + k / cells_;
    if (done_[static_cast<std::size_t>(index)]) continue;
    ++handed_;
    return index;
  }
  return std::nullopt;
}

std::vector<long> WorkQueue::take(std::size_t n) {
  std::vector<long> batch;
  while (batch.size() < n) {
    const auto i = take();
    if (!i) break;
    batch.push_back(*i);
  }
  return batch;
}

std::size_t WorkQueue::remaining() const {
  const std::size_t handed = handed_.load();
  return handed >= pending_ ? 0 : pending_ - handed;
}

WorkerPool::WorkerPool(int threads, std::function<std::optional<long>()> take, std::function<void(long)> task)
    : take_(std::move(take)), task_(std::move(task)) {
  for (int k = 0; k < threads; ++k)
    threads_.emplace_back([this] {
      while (!stopped_) {
        const std::optional<long> index = take_();
        if (!index) break;
        ++active_;
        task_(*index);
        --active_;
      }
    });
}

WorkerPool::WorkerPool(const SweepJob& job, WorkQueue& work, RowQueue& rows, int threads)
    : WorkerPool(
          threads, [&work] { return work.take(); }, [&job, &rows](long index) { rows.push(compute_row(job, index)); }) {}

void for_each_index(std::size_t n, int threads, const std::function<void(std::size_t)>& task) {
  std::atomic<long> next{0};
  std::atomic<bool> failed{false};
  std::mutex error_mutex;
  std::exception_ptr error;
  {
    WorkerPool pool(
        std::max(1, std::min<int>(threads, static_cast<int>(std::max<std::size_t>(n, 1)))),
        [&]() -> std::optional<long> {
          const long i = next.fetch_add(1);
          if (failed || i >= static_cast<long>(n)) return std::nullopt;
          return i;
        },
        [&](long i) {
          try {
            task(static_cast<std::size_t>(i));
          } catch (...) {
            const std::lock_guard lock(error_mutex);
            if (!error) error = std::current_exception();
            failed = true;
          }
        });
    pool.join();  // every index taken (the destructor would stop the pool first)
  }
  if (error) std::rethrow_exception(error);
}

WorkerPool::~WorkerPool() {
  // Left early (an exception): no run is started any more. After a complete sweep the
  // queue is empty and stopping changes nothing.
  stopped_ = true;
  join();
}

void WorkerPool::join() {
  for (auto& t : threads_)
    if (t.joinable()) t.join();
}

// ---- checks --------------------------------------------------------------------------

void check_output(const SweepOptions& o) {
  if (o.resume && o.overwrite)
    throw ConfigError("--resume continues the sweep in the file, --overwrite replaces it: give one of them");
  if (o.threads < 1)
    throw ConfigError(fmt::format("--threads {}: expected an integer >= 1, or 0 for every core", o.threads));
  if (std::filesystem::exists(o.out) && !o.resume && !o.overwrite)
    throw ResultsFileError(fmt::format("{} exists; pass --resume to continue its sweep or --overwrite to replace it",
                                       o.out.string()));
  check_not_the_same({"results file", o.out}, {{"specification", o.specification}});
  check_output_file(o.out, true, /*create_folders=*/true);
  if (o.csv) {
    check_not_the_same({"--csv file", *o.csv}, {{"results file", o.out}, {"specification", o.specification}});
    std::error_code ec;
    if (o.resume && std::filesystem::exists(std::filesystem::symlink_status(*o.csv, ec)))
      throw ResultsFileError(fmt::format("{} exists; --resume replaces no file: remove it or give another --csv",
                                         o.csv->string()));
    check_output_file(*o.csv, o.overwrite, /*create_folders=*/true);
  }
}

// ---- the final file ------------------------------------------------------------------

namespace {

struct FinalReport {
  std::size_t rows = 0;
  std::size_t trajectories = 0;
};

// Rewrites the partial file as the final one: the summary sorted by index, then the
// kept trajectories, read from the files written with their rows (a run
// whose file is missing, from a sweep begun by an earlier version, is integrated again:
// a run is a pure function of the specification and its index), committed atomically
// over the partial file; then the kept files are removed.
FinalReport finalize(const SweepJob& job, const SweepOptions& options, int threads, const Io& io,
                     const OutputLock& out_lock) {
  std::shared_ptr<void> lock = io.lock_files();
  FinalReport report;
  const SummaryTableReader partial(options.out);
  ResultsFile file = ResultsFile::create(options.out, true, out_lock);
  file.set_compression(4);  // written once, at the end: the smaller file pays
  file.set_file_attributes(sweep_file_attributes(job, true));
  report.rows = write_summary_table(file, job.schema, partial, {{"rows", static_cast<long>(partial.rows())}});

  const TrajectorySelection& save = job.config.spec.save;
  if (save.mode != TrajectorySelection::Mode::kNone) {
    const std::vector<double> index = partial.numbers("index");
    const std::vector<double> code = partial.numbers("status_code");
    std::vector<std::pair<long, int>> selected;
    for (std::size_t r = 0; r < index.size(); ++r) {
      const long i = static_cast<long>(index[r]);
      if (save.selects(i, code[r] != 0.0)) selected.emplace_back(i, static_cast<int>(code[r]));
    }
    std::sort(selected.begin(), selected.end());
    selected.erase(std::unique(selected.begin(), selected.end(),
                               [](const auto& a, const auto& b) { return a.first == b.first; }),
                   selected.end());
    std::vector<std::pair<long, int>> again;
    for (const auto& [i, row_code] : selected) {
      if (io.stop_requested()) throw Interrupted{};
      const std::filesystem::path kept = kept_run_file(job, options.out, i);
      if (!std::filesystem::exists(kept)) {
        again.emplace_back(i, row_code);
        continue;
      }
      // The run as its file holds it (datasets, statistics, configuration), written again:
      // the same datasets and attributes (its wall time included).
      const std::string name = run_group_name(job, i);
      const Scenario scenario = config::scenario_from_attributes(Hdf5Reader(kept), "/runs/" + name);
      write_run(file, name, scenario, read_run(kept, name));
      ++report.trajectories;
    }
    if (!again.empty())
      io.err(fmt::format("sweep: {} kept run(s) without their file (a sweep begun by an earlier version): "
                         "integrated again\n",
                         again.size()));
    const std::size_t batch = static_cast<std::size_t>(std::max(1, threads));
    for (std::size_t b = 0; b < again.size(); b += batch) {
      if (io.stop_requested()) throw Interrupted{};
      const std::size_t n = std::min(batch, again.size() - b);
      std::vector<std::string> errors(n);
      std::vector<std::pair<Scenario, RunResult>> runs;
      {
        lock.reset();  // the runs need no file
        const Relock relock{lock, io};
        runs = run_all<std::pair<Scenario, RunResult>>(n, threads, [&](std::size_t k) {
          std::pair<Scenario, RunResult> out;
          try {
            out.second = simulate_run(job, again[b + k].first, &out.first);
          } catch (const std::exception& e) {
            errors[k] = e.what();
          }
          return out;
        });
      }
      for (std::size_t k = 0; k < n; ++k) {
        const auto [i, row_code] = again[b + k];
        if (!errors[k].empty()) {
          io.err(fmt::format("sweep: run {}: no trajectory kept: {}\n", i, errors[k]));
          continue;
        }
        const RunResult& result = runs[k].second;
        if (static_cast<int>(result.status.code) != row_code)
          io.err(fmt::format("sweep: run {} integrated again ended with {} where its row says {}\n", i,
                             status_code_name(static_cast<int>(result.status.code)), status_code_name(row_code)));
        write_run(file, run_group_name(job, i), runs[k].first, result);
        ++report.trajectories;
      }
    }
  }
  file.commit();
  std::error_code ec;
  std::filesystem::remove_all(kept_runs_folder(options.out), ec);  // what is left of it is harmless
  return report;
}

std::string csv_field(const std::string& s) {
  std::string out = "\"";
  for (char c : s) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

}  // namespace

void write_csv(const std::filesystem::path& results, const std::filesystem::path& csv) {
  const SummaryTableReader table(results);
  const std::vector<std::string> names = table.column_names();
  std::vector<std::vector<double>> numbers(names.size());
  std::vector<std::vector<std::string>> strings(names.size());
  std::vector<bool> is_string(names.size());
  for (std::size_t c = 0; c < names.size(); ++c) {
    is_string[c] = table.is_string_column(names[c]);
    if (is_string[c])
      strings[c] = table.strings(names[c]);
    else
      numbers[c] = table.numbers(names[c]);
  }
  const std::filesystem::path temporary = csv.string() + ".tmp";
  {
    std::ofstream out(temporary);
    if (!out) throw ResultsFileError(fmt::format("{}: cannot write", temporary.string()));
    for (std::size_t c = 0; c < names.size(); ++c) out << (c ? "," : "") << names[c];
    out << "\n";
    for (std::size_t r = 0; r < table.rows(); ++r) {
      for (std::size_t c = 0; c < names.size(); ++c) {
        if (c) out << ",";
        if (is_string[c])
          out << csv_field(strings[c][r]);
        else
          out << fmt::format("{}", numbers[c][r]);
      }
      out << "\n";
    }
    if (!out) throw ResultsFileError(fmt::format("{}: write failed", temporary.string()));
  }
  std::filesystem::rename(temporary, csv);
}

// ---- the sweep -------------------------------------------------------------------------

namespace {

// Until the runs are handed out, a sweep that ends (complete already, a file it cannot
// resume, a path another writer holds) tells the other processes there is no work: each
// request is answered with an empty batch until every one has finished. Without it they
// would wait for batches for ever.
class ReleaseRemotesUnlessStarted {
 public:
  ReleaseRemotesUnlessStarted(RemoteWorkers* remote, const SweepSpec& spec) : remote_(remote), spec_(spec) {}
  ReleaseRemotesUnlessStarted(const ReleaseRemotesUnlessStarted&) = delete;
  ReleaseRemotesUnlessStarted& operator=(const ReleaseRemotesUnlessStarted&) = delete;
  void started() { remote_ = nullptr; }
  ~ReleaseRemotesUnlessStarted() {
    if (remote_ == nullptr) return;
    try {
      WorkQueue none(spec_.cells(), spec_.samples, std::vector<bool>(static_cast<std::size_t>(spec_.runs()), true));
      std::vector<ComputedRow> ignored;
      while (!remote_->finished())
        if (!remote_->poll(none, ignored)) std::this_thread::sleep_for(std::chrono::milliseconds(1));
    } catch (...) {  // the sweep's own error is the one to report
    }
  }

 private:
  RemoteWorkers* remote_;
  const SweepSpec& spec_;
};

}  // namespace

int run_sweep(const SweepJob& job, const SweepOptions& options, RemoteWorkers* remote) {
  const SweepSpec& spec = job.config.spec;
  const long total = spec.runs();
  const Io io{options.hooks};
  ReleaseRemotesUnlessStarted release(remote, spec);
  // One writer per output, from before its file is read to its final file: a second
  // sweep (or any writer) of the same path is refused at once (io/output_lock.hpp).
  create_output_folders(options.out);
  const OutputLock out_lock = OutputLock::acquire(options.out);
  std::shared_ptr<void> lock = io.lock_files();

  std::vector<bool> done(static_cast<std::size_t>(total), false);
  std::optional<SummaryTableReader> previous;
  // A file --resume cannot read (truncated, overwritten): an input error, one line, at
  // once (the partial file opens with bounded metadata retries, io/hdf5_handle.hpp).
  const auto damaged = [&](const std::exception& e) {
    return ResultsFileError(fmt::format("{} is damaged ({}); remove it or run without --resume",
                                        options.out.string(), e.what()));
  };
  if (options.resume && std::filesystem::exists(options.out)) {
    std::string theirs;
    try {
      previous.emplace(options.out);
      theirs =
          previous->has_file_attribute("sweep.fingerprint") ? previous->string_file_attribute("sweep.fingerprint") : "";
    } catch (const ResultsFileError& e) {
      throw damaged(e);
    }
    if (theirs.empty())
      throw ResultsFileError(fmt::format("{} has no sweep.fingerprint: not a sweep file, or damaged; remove it or run "
                                         "without --resume",
                                         options.out.string()));
    if (theirs != job.fingerprint)
      throw ConfigError(fmt::format("{} holds another sweep (fingerprint {}, this specification's is {}): resume "
                                    "with the same specification and --set options, or pass --overwrite",
                                    options.out.string(), theirs, job.fingerprint));
    try {
      for (double i : previous->numbers("index"))
        if (i >= 0 && i < total) done[static_cast<std::size_t>(i)] = true;
    } catch (const ResultsFileError& e) {
      throw damaged(e);
    }
  }
  WorkQueue work(spec.cells(), spec.samples, std::move(done));
  const long done_before = total - static_cast<long>(work.total());
  const bool complete_already = previous && work.total() == 0 && previous->has_file_attribute("sweep.state") &&
                                previous->string_file_attribute("sweep.state") == "complete";
  if (complete_already) {
    previous.reset();
    if (!options.quiet) io.out(fmt::format("sweep: {} is complete ({} runs); nothing to do\n", options.out.string(), total));
    if (options.csv) write_csv(options.out, *options.csv);
    return 0;
  }

  std::optional<SummaryTableWriter> writer;
  const LockWhileUnwinding unwinding{lock, io};
  try {
    writer.emplace(SummaryTableWriter::create(options.out, job.schema, sweep_file_attributes(job, false),
                                              previous ? &*previous : nullptr));
  } catch (const ResultsIoError& e) {
    if (!previous) throw;
    throw damaged(e);  // its rows could not be read back
  }
  previous.reset();
  lock.reset();
  release.started();  // from here on the loop below serves them

  // A write that fails (a full disk) ends the sweep with the operating system's reason
  // and what is kept: the rows flushed before it are in the file, and --resume goes on
  // from them.
  std::size_t rows_kept = writer->rows();
  const auto kept_hint = [&](const ResultsIoError& e) {
    return ResultsIoError(fmt::format("{}; {} keeps the {} rows written before it: make room and run the same "
                                      "command with --resume",
                                      e.what(), options.out.string(), rows_kept));
  };
  const auto flush_rows = [&] {
    try {
      writer->flush();
    } catch (const ResultsIoError& e) {
      throw kept_hint(e);
    }
    rows_kept = writer->rows();
  };
  const auto close_rows = [&] {
    try {
      writer->close();
    } catch (const ResultsIoError& e) {
      throw kept_hint(e);
    }
  };

  RowQueue rows;
  Progress progress = io.progress(total, done_before, !options.quiet);
  const std::size_t code_slot = number_slot(job, "status_code");
  const std::size_t wall_slot = number_slot(job, "wall_time_s");
  double run_seconds = 0.0;
  const auto started = Clock::now();
  const double writer_cpu_start = thread_cpu_seconds();

  {
    WorkerPool pool(job, work, rows, options.threads);
    std::vector<ComputedRow> incoming;
    // A kept run's file before its row: a row in the file means its trajectory is kept.
    const auto take_in = [&](const ComputedRow& r) {
      if (r.kept) {
        const auto file_lock = io.lock_files();
        try {
          write_kept_run(job, options.out, r.index, *r.kept);
        } catch (const ResultsIoError& e) {
          throw kept_hint(e);
        }
      }
      writer->append(r.row);
      progress.add(static_cast<int>(r.row.numbers[code_slot]));
    };
    std::size_t received = 0;
    const std::size_t expected = work.total();
    auto last_flush = Clock::now();
    double flush_cost = 0.0;
    while (received < expected || (remote && !remote->finished())) {
      if (io.stop_requested()) {
        // No run starts any more; the runs in progress finish, here and on the other
        // processes, and their rows are kept with the others; then every process ends
        // normally (the caller's exit code is 128 + the signal on all of them).
        work.stop();
        if (remote) remote->stop();
        pool.join();
        incoming.clear();
        rows.pop_all(incoming, std::chrono::milliseconds(0));
        for (const ComputedRow& r : incoming) take_in(r);
        while (remote && !remote->finished()) {
          incoming.clear();
          if (!remote->poll(work, incoming)) std::this_thread::sleep_for(std::chrono::milliseconds(1));
          for (const ComputedRow& r : incoming) take_in(r);
        }
        lock = io.lock_files();
        close_rows();
        writer.reset();
        lock.reset();
        progress.finish();
        throw SweepInterrupted{progress.done(), total, false};
      }
      incoming.clear();
      rows.pop_all(incoming, std::chrono::milliseconds(remote ? 1 : 50));
      if (remote) remote->poll(work, incoming);
      for (const ComputedRow& r : incoming) {
        take_in(r);
        run_seconds += r.row.numbers[wall_slot];
      }
      received += incoming.size();
      // Flush often enough that a completed run reaches the file within a second at most,
      // rarely enough that flushing (tens of microseconds per column) stays a small share
      // of the writer thread's time: every 0.2 s, or 50 times the recent flush cost.
      if (writer->buffered() > 0 &&
          (received == expected || seconds_since(last_flush) >= std::clamp(50.0 * flush_cost, 0.2, 1.0))) {
        // The cost in CPU time: on a loaded machine the wall time of a flush is mostly
        // waiting for a core.
        const double t = thread_cpu_seconds();
        {
          const auto flush_lock = io.lock_files();
          flush_rows();
        }
        const double cost = thread_cpu_seconds() - t;
        flush_cost = flush_cost == 0.0 ? cost : 0.8 * flush_cost + 0.2 * cost;
        last_flush = Clock::now();
      }
      progress.maybe_print();
    }
    pool.join();
  }
  lock = io.lock_files();
  close_rows();
  writer.reset();
  lock.reset();
  progress.finish();
  const double elapsed = seconds_since(started);
  const double writer_cpu = thread_cpu_seconds() - writer_cpu_start;

  FinalReport report;
  const int all_threads = options.threads + (remote ? remote->threads() : 0);
  try {
    // The kept trajectories are integrated again here, on this process's threads only
    // (the remote ranks have finished).
    report = finalize(job, options, options.threads, io, out_lock);
  } catch (const Interrupted&) {
    throw SweepInterrupted{total, total, true};
  } catch (const ResultsIoError& e) {
    throw ResultsIoError(fmt::format("{}; every row is in {}: make room and run the same command with --resume to "
                                     "finish it",
                                     e.what(), options.out.string()));
  }
  if (options.csv) {
    lock = io.lock_files();
    write_csv(options.out, *options.csv);
    lock.reset();
  }

  if (!options.quiet) {
    const long fresh = progress.new_runs();
    io.out(fmt::format(
        "sweep: {} runs complete ({} in this session: {:.1f} s, {:.1f} runs/s on {} thread{}{}); status: {}\n", total,
        fresh, elapsed, elapsed > 0 ? fresh / elapsed : 0.0, options.threads, options.threads == 1 ? "" : "s",
        remote ? fmt::format(" + {} on other ranks", remote->threads()) : "", progress.status_counts()));
    if (fresh > 0 && elapsed > 0)
      io.out(fmt::format(
          "  the runs' own time: {:.1f} s, {:.1f} % of {} threads x {:.1f} s; writing the rows: {:.3f} s CPU "
          "({:.2f} % of the runs' time)\n",
          run_seconds, 100.0 * run_seconds / (all_threads * elapsed), all_threads, elapsed, writer_cpu,
          100.0 * writer_cpu / run_seconds));
    io.out(fmt::format("  wrote {} (/sweep: {} rows{})\n", options.out.string(), report.rows,
                       report.trajectories ? fmt::format("; /runs: {} trajectories", report.trajectories) : ""));
    if (options.csv) io.out(fmt::format("  wrote {}\n", options.csv->string()));
  }
  return 0;
}

std::vector<SummaryRow> compute_sweep_rows(const SweepJob& job, int threads, bool show_progress,
                                           const SweepHooks* hooks) {
  const SweepSpec& spec = job.config.spec;
  const long total = spec.runs();
  const Io io{hooks};
  WorkQueue work(spec.cells(), spec.samples, std::vector<bool>(static_cast<std::size_t>(total), false));
  RowQueue queue;
  Progress progress = io.progress(total, 0, show_progress);
  const std::size_t code_slot = number_slot(job, "status_code");
  std::vector<SummaryRow> rows;
  rows.reserve(static_cast<std::size_t>(total));
  bool stopped = false;
  {
    WorkerPool pool(job, work, queue, threads);
    std::vector<ComputedRow> incoming;
    while (rows.size() < static_cast<std::size_t>(total)) {
      if (io.stop_requested()) {
        stopped = true;
        work.stop();
        break;
      }
      incoming.clear();
      queue.pop_all(incoming, std::chrono::milliseconds(50));
      for (ComputedRow& r : incoming) {
        progress.add(static_cast<int>(r.row.numbers[code_slot]));
        rows.push_back(std::move(r.row));
      }
      progress.maybe_print();
    }
  }  // joins: the runs in progress finish
  if (stopped) {
    std::vector<ComputedRow> rest;
    queue.pop_all(rest, std::chrono::milliseconds(0));
    for (const ComputedRow& r : rest) progress.add(static_cast<int>(r.row.numbers[code_slot]));
    progress.finish();
    throw SweepInterrupted{progress.done(), total, false};
  }
  progress.finish();
  std::sort(rows.begin(), rows.end(),
            [](const SummaryRow& a, const SummaryRow& b) { return a.numbers.front() < b.numbers.front(); });
  return rows;
}

}  // namespace quadsim::ensemble
