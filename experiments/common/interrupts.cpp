#include "quadsim/experiments/common/interrupts.hpp"

#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <csignal>
#include <cstdio>
#include <iterator>

#include "quadsim/io/output_path.hpp"

namespace quadsim::cli {

namespace {

struct Message {
  char text[160];
  std::size_t size;
};

constexpr int kSignals[] = {SIGINT, SIGTERM, SIGHUP};
Message g_messages[3];
volatile std::sig_atomic_t g_child = 0;
volatile std::sig_atomic_t g_progress_shown = 0;

void write_all(const char* text, std::size_t size) {
  while (size > 0) {
    const ssize_t n = ::write(STDERR_FILENO, text, size);
    if (n <= 0) return;
    text += n;
    size -= static_cast<std::size_t>(n);
  }
}

extern "C" void on_interrupt(int signal_number) {
  remove_registered_temporaries();
  if (g_child > 0) ::kill(static_cast<pid_t>(g_child), signal_number);
  if (g_progress_shown) write_all("\r\033[K", 4);
  for (std::size_t i = 0; i < std::size(kSignals); ++i)
    if (kSignals[i] == signal_number) write_all(g_messages[i].text, g_messages[i].size);
  ::_exit(128 + signal_number);
}

}  // namespace

void install_interrupt_handlers(const char* program) {
  const char* names[] = {"SIGINT", "SIGTERM", "SIGHUP"};
  struct sigaction action {};
  action.sa_handler = on_interrupt;
  sigemptyset(&action.sa_mask);
  for (const int s : kSignals) sigaddset(&action.sa_mask, s);  // one handler at a time
  for (std::size_t i = 0; i < std::size(kSignals); ++i) {
    const int n = std::snprintf(g_messages[i].text, sizeof g_messages[i].text, "%s: interrupted by %s\n", program,
                                names[i]);
    g_messages[i].size = n > 0 ? std::min<std::size_t>(static_cast<std::size_t>(n), sizeof g_messages[i].text - 1) : 0;
    // A signal the caller ignores (nohup, a background job of a script) stays ignored.
    struct sigaction current {};
    if (::sigaction(kSignals[i], nullptr, &current) == 0 && current.sa_handler == SIG_IGN) continue;
    ::sigaction(kSignals[i], &action, nullptr);
  }
}

void set_child_process(pid_t pid) { g_child = static_cast<std::sig_atomic_t>(pid); }

void set_progress_shown(bool shown) { g_progress_shown = shown ? 1 : 0; }

}  // namespace quadsim::cli
