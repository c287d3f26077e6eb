// consumer CONFIG.toml REFERENCE.h5: runs the scenario through the installed public API
// and checks it against REFERENCE.h5, the in-tree simulate binary's file for the same
// configuration: every sample of every dataset and every step counter must be equal.
// Also integrates x' = -x on [0, 1] with an integrator of the registry: x(1) = exp(-1).
// Exit code 0 when everything agrees.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <span>

#include <quadsim/engine/simulation.hpp>
#include <quadsim/config/toml.hpp>
#include <quadsim/integrators/registry.hpp>
#include <quadsim/io/run_schema.hpp>

namespace {

struct Decay final : quadsim::OdeSystem {
  std::size_t dimension() const override { return 1; }
  void rhs(double, std::span<const double> x, std::span<double> dxdt) const override { dxdt[0] = -x[0]; }
};

int count_differences(const char* name, const std::vector<double>& a, const std::vector<double>& b) {
  if (a.size() != b.size()) {
    std::printf("%s: %zu values, reference %zu\n", name, a.size(), b.size());
    return 1;
  }
  int differ = 0;
  for (std::size_t i = 0; i < a.size(); ++i) differ += a[i] != b[i];
  if (differ) std::printf("%s: %d of %zu values differ\n", name, differ, a.size());
  return differ;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: consumer CONFIG.toml REFERENCE.h5\n");
    return 2;
  }
  const quadsim::config::LoadedConfig config = quadsim::config::load_config(std::filesystem::path(argv[1]), {});
  const quadsim::RunResult run = quadsim::simulate(config.scenario);
  const quadsim::RunResult reference = quadsim::read_run(argv[2], "run");

  int differ = count_differences("t", run.t, reference.t);
  differ += count_differences("state", run.state.data, reference.state.data);
  differ += count_differences("aux_state", run.aux_state.data, reference.aux_state.data);
  differ += count_differences("control", run.control.data, reference.control.data);
  differ += count_differences("surface", run.surface.data, reference.surface.data);
  differ += count_differences("gain", run.gain.data, reference.gain.data);
  differ += count_differences("reference", run.reference.data, reference.reference.data);
  for (const auto& [name, member] : quadsim::kStatsCounters)
    if (run.stats.*member != reference.stats.*member) {
      std::printf("%s: %ld, reference %ld\n", name, run.stats.*member, reference.stats.*member);
      ++differ;
    }
  const std::size_t n = run.t.size();
  std::printf("%s: %zu samples, %ld events, final x = %.17g m, reference file x = %.17g m\n", run.status.text().c_str(),
              n, run.stats.events, n ? run.state(n - 1, 6) : NAN, n ? reference.state(n - 1, 6) : NAN);

  quadsim::IntegratorOptions options;
  options.rtol = 1e-10;
  options.atol = 1e-12;
  const double x0 = 1.0, t_out = 1.0;
  const auto result = quadsim::make_integrator("cvode_bdf", options)->integrate(Decay{}, 0.0, {&x0, 1}, 1.0, {&t_out, 1});
  const double error = std::abs(result.x_stop[0] - std::exp(-1.0));
  std::printf("cvode_bdf on x' = -x: |x(1) - exp(-1)| = %.3g\n", error);
  if (error > 1e-8) ++differ;

  if (differ || !run.status.ok()) {
    std::printf("FAILED: %d differences\n", differ);
    return 1;
  }
  std::printf("equal to the reference file\n");
  return 0;
}
