#include "quadsim/ensemble/progress.hpp"

#include <fmt/format.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <utility>

#include "quadsim/integrators/run_status.hpp"

namespace quadsim::ensemble {

std::string status_code_name(int code) {
  if (code >= 0 && static_cast<std::size_t>(code) < kRunStatusNames.size())
    return std::string(kRunStatusNames[static_cast<std::size_t>(code)]);
  return fmt::format("code {}", code);
}

Progress::Progress(long total, long done_before, bool enabled, std::function<void(const std::string&)> write,
                   std::optional<bool> terminal)
    : total_(total),
      done_before_(done_before),
      enabled_(enabled),
      terminal_(terminal.value_or(::isatty(STDERR_FILENO) == 1)),
      write_(std::move(write)),
      start_(std::chrono::steady_clock::now()),
      last_print_(start_) {}

// On a terminal the line overwrites the last one (carriage return, erase to the end).
std::string Progress::framed(const std::string& text, bool last) const {
  if (!terminal_) return text + "\n";
  std::string out = "\r";
  out += text;
  out += "\033[K";
  if (last) out += "\n";
  return out;
}

void Progress::emit(const std::string& text) const {
  if (write_) {
    write_(text);
    return;
  }
  std::fputs(text.c_str(), stderr);
  std::fflush(stderr);
}

void Progress::add(int status_code) {
  ++new_runs_;
  ++by_status_[status_code];
}

double Progress::elapsed_s() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
}

std::string Progress::status_counts() const {
  std::string out;
  for (const auto& [code, n] : by_status_) out += fmt::format("{}{} {}", out.empty() ? "" : ", ", status_code_name(code), n);
  return out.empty() ? "none" : out;
}

std::string Progress::line() const {
  const double t = elapsed_s();
  const double rate = t > 0.0 ? new_runs_ / t : 0.0;
  long failed = 0;
  std::string failures;
  for (const auto& [code, n] : by_status_) {
    if (code == 0) continue;
    failed += n;
    failures += fmt::format("{}{} {}", failures.empty() ? "" : ", ", status_code_name(code), n);
  }
  const long left = total_ - done();
  std::string eta = "ETA --";
  if (rate > 0.0) {
    const long s = std::lround(left / rate);
    eta = s >= 3600 ? fmt::format("ETA {}:{:02}:{:02}", s / 3600, (s / 60) % 60, s % 60)
                    : fmt::format("ETA {}:{:02}", s / 60, s % 60);
  }
  return fmt::format("sweep: {}/{} runs ({:.1f} %), {} failed{}, {:.1f} runs/s, {}", done(), total_,
                     total_ > 0 ? 100.0 * done() / total_ : 100.0, failed,
                     failures.empty() ? "" : " (" + failures + ")", rate, eta);
}

void Progress::maybe_print() {
  if (!enabled_) return;
  const auto now = std::chrono::steady_clock::now();
  const double since = std::chrono::duration<double>(now - last_print_).count();
  if (since < (terminal_ ? 0.25 : 10.0)) return;
  last_print_ = now;
  printed_ = true;
  emit(framed(line(), false));
}

void Progress::finish() {
  if (!enabled_) return;
  emit(framed(line(), true));
}

}  // namespace quadsim::ensemble
