#pragma once
// Progress of a sweep on stderr: runs done / total, failures by status, runs per second,
// ETA. One line refreshed in place on a terminal, a line every few seconds otherwise.

#include <chrono>
#include <functional>
#include <map>
#include <optional>
#include <string>

namespace quadsim::ensemble {

class Progress {
 public:
  // done_before: runs already in the file (resumed); enabled: false prints nothing.
  // write: where the text goes (default: stderr); terminal: whether one line is refreshed
  // in place (default: whether stderr is a terminal).
  Progress(long total, long done_before, bool enabled, std::function<void(const std::string&)> write = {},
           std::optional<bool> terminal = std::nullopt);

  void add(int status_code);
  // Prints when due (terminal: every 0.25 s; otherwise every 10 s).
  void maybe_print();
  // The final line (and the newline a refreshed line needs).
  void finish();

  long done() const { return done_before_ + new_runs_; }
  long new_runs() const { return new_runs_; }
  double elapsed_s() const;
  // "ok 5200, ENVELOPE 300" over the runs of this session.
  std::string status_counts() const;

 private:
  // "sweep: 120/5500 runs (2.2 %), 3 failed (ENVELOPE 3), 4.1 runs/s, ETA 21:52"
  std::string line() const;
  std::string framed(const std::string& text, bool last) const;
  void emit(const std::string& text) const;
  long total_, done_before_, new_runs_ = 0;
  bool enabled_, terminal_;
  std::function<void(const std::string&)> write_;
  std::map<int, long> by_status_;
  std::chrono::steady_clock::time_point start_, last_print_;
  bool printed_ = false;
};

// The name of a status code ("ok", "ENVELOPE", ...) or "code N".
std::string status_code_name(int code);

}  // namespace quadsim::ensemble
