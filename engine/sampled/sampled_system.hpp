#pragma once
// Sampled-data control (docs/model.md §15): a plant driven by a digital controller. The
// controller reads the state at the sample instants t_k = t0 + k / rate, computes what it
// holds (zero-order hold) until the next sample, and advances its own states in discrete
// time; between samples the plant is an ordinary ODE with that input held. Generic: the
// quadrotor closed loop is one SampledSystem, the scalar test problems are others.

#include <cstddef>
#include <span>
#include <vector>

namespace quadsim {

class SampledSystem {
 public:
  virtual ~SampledSystem() = default;
  // Size of the state integrated between samples (the controller's own states included:
  // they are held, with derivative 0).
  virtual std::size_t dimension() const = 0;
  // Number of values the controller holds between samples (its output and anything a
  // recording needs, e.g. the gains it used).
  virtual std::size_t held_count() const = 0;
  // The indices of x that are the controller's own states (advanced at the samples only).
  virtual std::vector<std::size_t> discrete_states() const = 0;

  // Between samples: dxdt = f(t, x, held). Must not keep state between calls.
  virtual void rhs(double t, std::span<const double> x, std::span<const double> held, std::span<double> dxdt) const = 0;
  // At the sample (t_k, x(t_k)): the values held from t_k on (held), and x with the
  // controller's states advanced to their values at the next sample (next; the other
  // components are not used).
  virtual void sample(double t, std::span<const double> x, std::span<double> held, std::span<double> next) const = 0;
  // Optional: df/dx between samples, row-major, for the held values (a method that uses a
  // Jacobian then gets it instead of difference quotients).
  virtual bool has_jacobian() const { return false; }
  virtual void jacobian(double /*t*/, std::span<const double> /*x*/, std::span<const double> /*held*/,
                        std::span<double> /*jac*/) const {}
};

// Options of the sampled driver (docs/model.md §15).
struct SampledOptions {
  double rate = 0.0;       // samples per unit time (Hz), > 0
  int delay_samples = 0;   // 0, or 1: what is computed at t_k is held from t_(k+1) on
};

// The sample instants in [t0, t_end]: t_k = t0 + k / rate for k = 0 .. K with
// K = floor((t_end - t0) * rate), counted with a relative tolerance of 1e-12 so that an
// interval that holds a whole number of periods ends with a sample at t_end.
long sample_count(double t0, double t_end, double rate);
// t_k, computed from k (never accumulated); the last one clipped to t_end.
double sample_time(double t0, double t_end, double rate, long k);

}  // namespace quadsim
