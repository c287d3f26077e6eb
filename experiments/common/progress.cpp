#include "quadsim/experiments/common/progress.hpp"

#include <unistd.h>

#include <chrono>
#include <cstdio>

#include <fmt/format.h>

#include "quadsim/experiments/common/interrupts.hpp"

namespace quadsim::cli {

bool progress_wanted(bool quiet) { return !quiet && ::isatty(STDERR_FILENO) == 1; }

ProgressLine::ProgressLine(std::string label, double t_final, bool enabled, double delay_s)
    : label_(std::move(label)), t_final_(t_final), enabled_(enabled), delay_s_(delay_s) {
  if (enabled_) thread_ = std::thread([this] { draw_until_stopped(); });
}

ProgressLine::~ProgressLine() {
  if (!thread_.joinable()) return;
  {
    const std::lock_guard lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
  thread_.join();
}

void ProgressLine::draw_until_stopped() {
  using clock = std::chrono::steady_clock;
  const auto start = clock::now();
  bool shown = false;
  std::unique_lock lock(mutex_);
  while (!wake_.wait_for(lock, std::chrono::milliseconds(250), [this] { return stop_; })) {
    const double elapsed = std::chrono::duration<double>(clock::now() - start).count();
    if (elapsed < delay_s_) continue;
    const double t = clock_.load(std::memory_order_relaxed);
    // \r: back to the start of the line; ESC [K: erase the rest of it.
    const std::string line = fmt::format("\r{}: t = {:.4g} / {:g} s ({:.0f} %), {:.0f} s\033[K", label_, t, t_final_,
                                         100.0 * t / t_final_, elapsed);
    std::fputs(line.c_str(), stderr);
    std::fflush(stderr);
    if (!shown) set_progress_shown(true);
    shown = true;
  }
  if (shown) {
    std::fputs("\r\033[K", stderr);
    std::fflush(stderr);
    set_progress_shown(false);
  }
}

}  // namespace quadsim::cli
