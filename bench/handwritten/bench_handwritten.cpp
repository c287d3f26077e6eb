// The hand-written closed loop (handwritten_loop.hpp) under the names quadsim_bench uses
// for the same work, so that the two binaries can be run side by side
// (bench/performance_table.py, bench/compare.py).
#include <benchmark/benchmark.h>
#include <malloc.h>

#include "quadsim/bench/handwritten/handwritten_loop.hpp"

namespace handwritten {
namespace {

// The state quadsim_bench's BM_ClosedLoopRhs evaluates at: rest, phi = 0.01, x_dot = 0.3.
void BM_ClosedLoopRhs(benchmark::State& state) {
  State x{}, dx{};
  x[0] = 0.01;
  x[7] = 0.3;
  double t = 0.0;
  for (auto _ : state) {
    rhs(t, x, dx);
    benchmark::DoNotOptimize(dx.data());
    t += 1e-6;
  }
}
// nominal reaching law, ideal actuator: the only configuration written by hand.
BENCHMARK(BM_ClosedLoopRhs)->Args({0, 0})->ArgNames({"reaching_law", "actuator"});

// One RHS at the 2001 output samples of the paper run (rk45), in turn, as quadsim_bench's
// BM_ClosedLoopRhsAlongRun.
void BM_ClosedLoopRhsAlongRun(benchmark::State& state) {
  const Run run = run_rk45(1e-6, 1e-8);
  State dx{};
  std::size_t i = 0;
  for (auto _ : state) {
    rhs(run.t[i], run.state[i], dx);
    benchmark::DoNotOptimize(dx.data());
    if (++i == run.t.size()) i = 0;
  }
}
BENCHMARK(BM_ClosedLoopRhsAlongRun);

template <class RunFn>
void time_runs(benchmark::State& state, RunFn run_once) {
  Run run;
  for (auto _ : state) {
    run = run_once();
    benchmark::DoNotOptimize(run.state.data());
  }
  state.counters["steps"] = static_cast<double>(run.steps);
  state.counters["rhs_evals"] = static_cast<double>(run.rhs_evals);
}

// The paper scenario at the engine's defaults: rtol 1e-6, atol 1e-8, rk4 h = 1e-3.
void BM_PaperScenario_rk45(benchmark::State& state) {
  time_runs(state, [] { return run_rk45(1e-6, 1e-8); });
}
void BM_PaperScenario_rk4(benchmark::State& state) {
  time_runs(state, [] { return run_rk4(1e-3); });
}
void BM_PaperScenario_cvode_bdf(benchmark::State& state) {
  time_runs(state, [] { return run_cvode_bdf(1e-6, 1e-8); });
}
BENCHMARK(BM_PaperScenario_cvode_bdf)->Name("BM_PaperScenario/cvode_bdf")->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PaperScenario_rk45)->Name("BM_PaperScenario/rk45")->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PaperScenario_rk4)->Name("BM_PaperScenario/rk4")->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace handwritten

// The allocator set as the engine's programs set it (docs/performance.md §5): the same
// memory behaviour on both sides of the comparison.
int main(int argc, char** argv) {
  mallopt(M_MMAP_THRESHOLD, 32 << 20);
  mallopt(M_TRIM_THRESHOLD, 256 << 20);
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
