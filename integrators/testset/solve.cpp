#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <stdexcept>

#include "quadsim/integrators/registry.hpp"
#include "quadsim/integrators/testset/problems.hpp"

namespace quadsim::testset {
namespace {

// The Test Set's report.f: components with |ref| below this are not relative.
constexpr double kMinReference = 1.0e-200;
// report.f: an exact result counts as an error of uround = 1e-16.
constexpr double kExactError = 1.0e-16;

// Forwards to a system and counts the calls, independently of the integrator's
// own statistics (which a failed run does not return). The counters are the only
// state and do not influence any result.
class CountingSystem : public OdeSystem {
 public:
  explicit CountingSystem(const OdeSystem& system) : system_(system) {}

  std::size_t dimension() const override { return system_.dimension(); }
  void rhs(double t, std::span<const double> x, std::span<double> dxdt) const override {
    rhs_calls_.fetch_add(1, std::memory_order_relaxed);
    system_.rhs(t, x, dxdt);
  }
  std::size_t root_count() const override { return system_.root_count(); }
  void roots(double t, std::span<const double> x, std::span<double> g) const override {
    system_.roots(t, x, g);
  }
  std::vector<int> root_directions() const override { return system_.root_directions(); }
  bool has_jacobian() const override { return system_.has_jacobian(); }
  void jacobian(double t, std::span<const double> x, std::span<double> jac) const override {
    jacobian_calls_.fetch_add(1, std::memory_order_relaxed);
    system_.jacobian(t, x, jac);
  }

  long rhs_calls() const { return rhs_calls_.load(); }
  long jacobian_calls() const { return jacobian_calls_.load(); }

 private:
  const OdeSystem& system_;
  mutable std::atomic<long> rhs_calls_{0};
  mutable std::atomic<long> jacobian_calls_{0};
};

}  // namespace

Accuracy accuracy(const TestProblem& problem, std::span<const double> y, double rtol) {
  if (y.size() != problem.reference.size()) {
    throw std::invalid_argument("testset::accuracy(" + problem.name + "): state of size " +
                                std::to_string(y.size()) + ", reference of size " +
                                std::to_string(problem.reference.size()));
  }
  const std::vector<double> atol = problem.atol(rtol);
  double max_error = 0.0;
  double max_mixed_error = 0.0;
  for (std::size_t i = 0; i < y.size(); ++i) {
    const double ref = problem.reference[i];
    const double abs_error = std::abs(y[i] - ref);
    // Relative error; absolute where the reference is 0 (Arenstorf, see header).
    const double error = std::abs(ref) >= kMinReference ? abs_error / std::abs(ref) : abs_error;
    const double mixed = abs_error / (atol[i] / rtol + std::abs(ref));
    // NaN compares false: make a non-finite state count as no correct digit at all.
    max_error = std::isfinite(error) ? std::max(max_error, error) : HUGE_VAL;
    max_mixed_error = std::isfinite(mixed) ? std::max(max_mixed_error, mixed) : HUGE_VAL;
    if (max_error == HUGE_VAL) break;
  }
  if (max_error == 0.0) max_error = kExactError;
  if (max_mixed_error == 0.0) max_mixed_error = kExactError;
  return {-std::log10(max_error), -std::log10(max_mixed_error)};
}

std::string SolveResult::status_text() const {
  if (status.ok()) return "ok";
  if (status.code == RunStatus::Code::kMaxSteps) return "MAX_STEPS";
  return flag + ": " + status.message;
}

SolveResult solve(const TestProblem& problem, std::string_view integrator,
                  IntegratorOptions options) {
  const auto start = std::chrono::steady_clock::now();
  options.atol_vector = problem.atol(options.rtol);
  // One run to t_end; roots are recorded on the way, as cvRoberts_dns does.
  options.stop_at_roots = false;
  if (options.initial_time_scale == 0.0) options.initial_time_scale = problem.initial_time_scale;
  const CountingSystem counted(*problem.system);

  SolveResult result;
  result.output.dim = problem.dimension();
  try {
    IntegrationResult run = make_integrator(integrator, options)
                                ->integrate(counted, problem.t0, problem.y0, problem.t_end,
                                            problem.output_times);
    result.y_end = std::move(run.x_stop);
    for (RootEvent& event : run.root_events) {
      result.root_times.push_back(event.t);
      result.roots_found.push_back(std::move(event.roots_found));
    }
    result.output = std::move(run.output);
    result.stats = run.stats;
    result.status = RunStatus::success(run.t_stop);
  } catch (const IntegrationError& e) {
    result.status = e.status();
    result.flag = e.flag();
    result.stats = e.stats();  // what the failed run spent until it stopped
  }
  result.counted_rhs_evals = counted.rhs_calls();
  result.counted_jacobian_evals = counted.jacobian_calls();
  const std::chrono::duration<double> elapsed = std::chrono::steady_clock::now() - start;
  result.wall_time_s = elapsed.count();
  return result;
}

}  // namespace quadsim::testset
