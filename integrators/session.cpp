#include "quadsim/integrators/session.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace quadsim {
namespace {

std::string text_of(double value) {
  std::ostringstream out;
  out.precision(17);
  out << value;
  return out.str();
}

double seconds_since(std::chrono::steady_clock::time_point begin) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count();
}

}  // namespace

void StepLimits::check(std::string_view who, long steps, double t, double t_end) const {
  if (stop_ != nullptr && stop_->load(std::memory_order_relaxed)) throw interrupted(who, steps, t, t_end);
  if (deadline_ && std::chrono::steady_clock::now() > *deadline_) throw time_budget_exceeded(who, steps, t, t_end);
  if (max_steps_ > 0 && steps >= max_steps_) throw step_budget_exceeded(who, steps, max_steps_, t, t_end);
}

IntegratorSession::IntegratorSession(std::string_view name, const OdeSystem& system, const IntegratorOptions& options,
                                     double t0, std::span<const double> x0)
    : name_(name), system_(system), options_(options), t_(t0), x_(x0.begin(), x0.end()),
      roots_found_(system.root_count(), 0) {}

IntegratorStats IntegratorSession::stats() const {
  IntegratorStats stats = do_stats();
  stats.wall_time_s = wall_time_s_;
  return stats;
}

void IntegratorSession::stand_at(double t, std::span<const double> x) {
  t_ = t;
  std::copy(x.begin(), x.end(), x_.begin());
}

Advance IntegratorSession::advance_to(double t_boundary) {
  if (failed_) throw std::logic_error(name_ + ": advance_to after a failure; reset() first");
  if (!(std::isfinite(t_boundary) && t_boundary >= t_))
    throw std::invalid_argument(name_ + "::advance_to: t_boundary = " + text_of(t_boundary) +
                                ": expected a finite time >= t = " + text_of(t_));
  if (const double committed = committed_to(); t_boundary < committed)
    throw std::invalid_argument(name_ + "::advance_to: t_boundary = " + text_of(t_boundary) +
                                " lies inside the step the last root was found in, which ends at t = " +
                                text_of(committed) + ": reset() at the root first");
  const auto begin = std::chrono::steady_clock::now();
  Advance advance;
  std::fill(roots_found_.begin(), roots_found_.end(), 0);
  try {
    advance.outcome = do_advance(t_boundary);
  } catch (const IntegrationError& error) {
    // The one place where a backend's failure becomes a status.
    failed_ = true;
    advance.outcome = Advance::Outcome::kFailed;
    advance.status = error.status();
    advance.flag = error.flag();
  }
  wall_time_s_ += seconds_since(begin);
  advance.t = advance.outcome == Advance::Outcome::kFailed ? advance.status.t_reached : t_;
  advance.x = x_;
  if (advance.outcome == Advance::Outcome::kRoot) advance.roots_found = roots_found_;
  return advance;
}

void IntegratorSession::reset(double t, std::span<const double> x, Restart restart) {
  if (x.size() != x_.size())
    throw std::invalid_argument(name_ + "::reset: x has size " + std::to_string(x.size()) + ", the system has dimension " +
                                std::to_string(x_.size()));
  if (!std::isfinite(t) || !std::all_of(x.begin(), x.end(), [](double v) { return std::isfinite(v); }))
    throw std::invalid_argument(name_ + "::reset: t = " + text_of(t) + " or x is not finite");
  const auto begin = std::chrono::steady_clock::now();
  do_reset(t, x, restart);
  stand_at(t, x);
  failed_ = false;
  wall_time_s_ += seconds_since(begin);
}

}  // namespace quadsim
