#pragma once
// Root functions that end a run when one of them falls through zero (the envelope of
// docs/model.md §13), appended to the root functions of any OdeSystem. They take no
// part in the mode logic of event mode: a stop function that falls ends the run.

#include <cstddef>
#include <span>
#include <vector>

#include "quadsim/integrators/ode_system.hpp"
#include "quadsim/integrators/run_status.hpp"

namespace quadsim {

class StopFunctions {
 public:
  virtual ~StopFunctions() = default;
  virtual std::size_t count() const = 0;
  // g_k(t, x) > 0 inside, falling through 0 where the run must end.
  virtual void values(double t, std::span<const double> x, std::span<double> g) const = 0;
  // The status of a run that stop function k ended at (t, x).
  virtual RunStatus stopped(std::size_t k, double t, std::span<const double> x) const = 0;
};

// `system` with the stop functions appended to its roots: roots 0 .. n-1 are the
// system's own, n .. n + stops.count() - 1 the stop functions (watched for falls only).
// Both must outlive it.
class StoppableSystem final : public OdeSystem {
 public:
  StoppableSystem(const OdeSystem& system, const StopFunctions& stops)
      : system_(system), stops_(stops), own_roots_(system.root_count()) {}

  std::size_t dimension() const override { return system_.dimension(); }
  void rhs(double t, std::span<const double> x, std::span<double> dxdt) const override { system_.rhs(t, x, dxdt); }
  std::size_t root_count() const override { return own_roots_ + stops_.count(); }
  void roots(double t, std::span<const double> x, std::span<double> g) const override {
    if (own_roots_ > 0) system_.roots(t, x, g.first(own_roots_));
    stops_.values(t, x, g.subspan(own_roots_));
  }
  std::vector<int> root_directions() const override {
    std::vector<int> directions = system_.root_directions();
    directions.resize(root_count(), -1);
    return directions;
  }
  bool has_jacobian() const override { return system_.has_jacobian(); }
  void jacobian(double t, std::span<const double> x, std::span<double> jac) const override {
    system_.jacobian(t, x, jac);
  }

  std::size_t own_root_count() const { return own_roots_; }

 private:
  const OdeSystem& system_;
  const StopFunctions& stops_;
  std::size_t own_roots_;
};

}  // namespace quadsim
