#include "quadsim/integrators/root_location.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <sstream>
#include <utility>

#include <boost/math/tools/toms748_solve.hpp>

namespace quadsim {
namespace {

// Sign change from g_a to g_b in a direction allowed by `direction` (CVodeSetRootDirection
// semantics): +1 rising, -1 falling, 0 none. g_b == 0 counts as reached.
int crossing_direction(double g_a, double g_b, int direction) {
  if (g_a < 0.0 && g_b >= 0.0 && direction >= 0) return +1;
  if (g_a > 0.0 && g_b <= 0.0 && direction <= 0) return -1;
  return 0;
}

}  // namespace

RootLocator::RootLocator(std::string_view integrator_name, const OdeSystem& system,
                         double time_tol, double t0, std::span<const double> x0,
                         long& root_evals)
    : name_(integrator_name),
      system_(system),
      time_tol_(time_tol),
      directions_(system.root_directions()),
      t_lo_(t0),
      t_hi_(t0),
      g_lo_(system.root_count()),
      g_hi_(system.root_count()),
      active_(system.root_count()),
      root_evals_(root_evals),
      g_trial_(system.root_count()),
      x_trial_(system.dimension()) {
  if (directions_.size() != g_lo_.size()) {
    throw std::invalid_argument("OdeSystem::root_directions() has " +
                                std::to_string(directions_.size()) + " entries, root_count() is " +
                                std::to_string(g_lo_.size()));
  }
  if (empty()) return;
  evaluate(t0, x0, g_lo_);
  for (std::size_t k = 0; k < g_lo_.size(); ++k) active_[k] = g_lo_[k] != 0.0;
}

void RootLocator::evaluate(double t, std::span<const double> x, std::vector<double>& g) const {
  ++root_evals_;
  system_.roots(t, x, g);
  const auto bad = std::find_if(g.begin(), g.end(), [](double v) { return !std::isfinite(v); });
  if (bad == g.end()) return;
  std::ostringstream what, step;
  what.precision(17);
  step.precision(17);
  what << "root function g[" << (bad - g.begin()) << "] = " << *bad;
  if (t_hi_ > t_lo_) step << " (step [" << t_lo_ << ", " << t_hi_ << "])";
  throw non_finite(name_, what.str(), t, t_lo_, step.str());
}

std::optional<RootEvent> RootLocator::check_step(double t_a, double t_b,
                                                 std::span<const double> x_b,
                                                 const StepInterpolant& x_of_t) {
  if (empty()) return std::nullopt;
  t_lo_ = t_a;
  t_hi_ = t_b;
  evaluate(t_b, x_b, g_hi_);
  return search(x_of_t);
}

std::optional<RootEvent> RootLocator::next_crossing(const StepInterpolant& x_of_t) {
  if (!last_crossing_) return std::nullopt;
  const RootEvent reported = *last_crossing_;
  // The rest of the step starts at the root, with g evaluated there.
  t_lo_ = reported.t;
  if (reported.t == t_hi_) {
    g_lo_ = g_hi_;
  } else {
    x_of_t(reported.t, x_trial_);
    evaluate(reported.t, x_trial_, g_lo_);
  }
  for (std::size_t k = 0; k < g_lo_.size(); ++k) {
    // A reported function whose crossing lies up to time_tol after t_lo_ may still be
    // zero or on its old side there: it waits until a step ends with it non-zero.
    active_[k] = reported.roots_found[k] != 0 ? g_lo_[k] * reported.roots_found[k] > 0.0
                                               : g_lo_[k] != 0.0;
  }
  return search(x_of_t);
}

std::optional<RootEvent> RootLocator::search(const StepInterpolant& x_of_t) {
  last_crossing_.reset();
  std::vector<double>& t_root = t_root_;
  std::vector<int>& direction = direction_;
  t_root.assign(g_lo_.size(), std::numeric_limits<double>::infinity());
  direction.assign(g_lo_.size(), 0);
  for (std::size_t k = 0; k < g_lo_.size(); ++k) {
    if (!active_[k] || t_lo_ >= t_hi_) continue;
    direction[k] = crossing_direction(g_lo_[k], g_hi_[k], directions_[k]);
    if (direction[k] == 0) continue;

    // g_k(t, x(t)) on the interpolant; the end values are the ones already known.
    auto g_k = [&](double t) {
      x_of_t(t, x_trial_);
      evaluate(t, x_trial_, g_trial_);
      return g_trial_[k];
    };
    // Stop when the bracket is below time_tol (or a few ulps of t, if that is larger).
    auto converged = [this](double a, double b) {
      return b - a <= std::max(time_tol_, 4.0 * std::numeric_limits<double>::epsilon() *
                                              std::max(std::abs(a), std::abs(b)));
    };
    std::uintmax_t max_iter = 200;
    const auto bracket = boost::math::tools::toms748_solve(g_k, t_lo_, t_hi_, g_lo_[k], g_hi_[k],
                                                           converged, max_iter);
    // The bracket keeps the sign of g_lo_ on the left: .second is past the crossing.
    t_root[k] = bracket.second;
  }

  const double t_first = *std::min_element(t_root.begin(), t_root.end());
  if (std::isinf(t_first)) {
    // Step done: its end values start the next step.
    for (std::size_t k = 0; k < g_lo_.size(); ++k) {
      if (!active_[k] && g_hi_[k] != 0.0) active_[k] = true;
    }
    g_lo_.swap(g_hi_);
    t_lo_ = t_hi_;
    return std::nullopt;
  }
  RootEvent crossing{t_first, std::vector<int>(g_lo_.size(), 0)};
  for (std::size_t k = 0; k < g_lo_.size(); ++k) {
    if (t_root[k] <= t_first + time_tol_) crossing.roots_found[k] = direction[k];
  }
  last_crossing_ = crossing;
  return crossing;
}

ExplicitStepSession::ExplicitStepSession(std::string_view name, const OdeSystem& system,
                                         const IntegratorOptions& options, double t0, std::span<const double> x0)
    : IntegratorSession(name, system, options, t0, x0), x_root_(x0.size()) {
  restart_roots(t0, x0);
}

void ExplicitStepSession::restart_roots(double t, std::span<const double> x) {
  inside_step_ = false;
  roots_.reset();  // (its reference to root_evals is bound anew)
  roots_.emplace(name(), system(), options().root_time_tol, t, x, stats_.root_evals);
}

void ExplicitStepSession::stop_at(const RootEvent& crossing, double t_a, const StepInterpolant& x_of_t) {
  if (crossing.t == t_b_) {
    std::copy(x_b_.begin(), x_b_.end(), x_root_.begin());
  } else {
    x_of_t(crossing.t, x_root_);
  }
  ++stats_.events;
  std::copy(crossing.roots_found.begin(), crossing.roots_found.end(), roots_found().begin());
  inside_step_ = true;
  report({t_a, crossing.t, x_root_, false, &x_of_t});
  stand_at(crossing.t, x_root_);
}

bool ExplicitStepSession::accept_step(double t_a, double t_b, std::span<const double> x_b,
                                      const StepInterpolant& x_of_t) {
  if (!std::all_of(x_b.begin(), x_b.end(), [](double v) { return std::isfinite(v); })) {
    std::ostringstream what;
    what.precision(17);
    what << "state at the end of the step from t = " << t_a;
    throw non_finite(name(), what.str(), t_b, t_a);
  }
  ++stats_.steps;  // a step with a non-finite end is not counted
  t_b_ = t_b;
  x_b_ = x_b;
  if (std::optional<RootEvent> crossing = roots_->check_step(t_a, t_b, x_b, x_of_t)) {
    stop_at(*crossing, t_a, x_of_t);
    return true;
  }
  report({t_a, t_b, x_b, true, &x_of_t});
  return false;
}

bool ExplicitStepSession::resume_step(const StepInterpolant& x_of_t) {
  const double t_root = t();
  inside_step_ = false;
  if (std::optional<RootEvent> crossing = roots_->next_crossing(x_of_t)) {
    stop_at(*crossing, t_root, x_of_t);
    return true;
  }
  report({t_root, t_b_, x_b_, true, &x_of_t});
  return false;
}

}  // namespace quadsim
