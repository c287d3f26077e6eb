#pragma once
// How a run ended: a code to branch on, the time reached, and a message for people.
// Text is made from the code at the edges (files, summaries), never compared
// (docs/results_format.md §4 lists the codes as written to files).

#include <array>
#include <cmath>
#include <limits>
#include <string>
#include <string_view>

namespace quadsim {

struct RunStatus {
  enum class Code {
    kOk = 0,
    kMaxSteps = 1,        // the step budget (integrator.max_steps) ran out
    kStepUnderflow = 2,   // the step size fell below round-off of t
    kNonFinite = 3,       // a state or root function became NaN or infinite
    kSolverFailure = 4,   // any other integrator failure (a CVODE flag, a throwing RHS)
    kEventRate = 5,       // event mode: more events per second of simulated time than allowed
    kZeno = 6,            // event mode: events accumulate without progress in time
    kEnvelope = 7,        // the state left the configured envelope (tilt, position error)
    kTimeBudget = 8,      // the run's wall-time budget ran out (RunOptions::wall_time_budget_s)
    kInterrupted = 9,     // stopped on request (RunOptions::stop: Ctrl-C in Python's quadsim.simulate)
  };

  Code code = Code::kOk;
  double t_reached = std::numeric_limits<double>::quiet_NaN();  // s
  std::string message;  // empty when ok

  bool ok() const { return code == Code::kOk; }
  // "ok", or the failure message: the `status` text of results files.
  std::string text() const { return ok() ? std::string("ok") : message; }

  static RunStatus success(double t_end) { return {Code::kOk, t_end, {}}; }
};

// Names of the codes, indexed by their value: "ok", "MAX_STEPS", ...
inline constexpr std::array<std::string_view, 10> kRunStatusNames = {
    "ok", "MAX_STEPS", "STEP_SIZE_UNDERFLOW", "NON_FINITE", "SOLVER_FAILURE", "EVENT_RATE", "ZENO", "ENVELOPE",
    "TIME_BUDGET", "INTERRUPTED"};

inline std::string_view status_name(RunStatus::Code code) { return kRunStatusNames[static_cast<std::size_t>(code)]; }

}  // namespace quadsim
