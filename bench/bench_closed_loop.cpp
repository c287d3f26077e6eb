// Cost of the closed-loop RHS and of the full paper scenario per integrator.
// Run: build/bin/quadsim_bench --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
// bench/performance_table.py runs it against quadsim_bench_handwritten (bench/handwritten/).
#include <benchmark/benchmark.h>

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "quadsim/analysis/metrics.hpp"
#include "quadsim/bench/bare_hdf5/bare_hdf5_writer.hpp"
#include "quadsim/config/toml.hpp"
#include "quadsim/engine/closed_loop.hpp"
#include "quadsim/engine/simulation.hpp"
#include "quadsim/experiments/common/allocator.hpp"
#include "quadsim/experiments/common/reporting.hpp"
#include "quadsim/integrators/registry.hpp"
#include "quadsim/io/hdf5_file.hpp"
#include "quadsim/io/run_schema.hpp"

namespace quadsim {
namespace {

// One RHS evaluation for every reaching law (docs/model.md §4.3) and actuator (§3.4), tanh
// boundary layer; reaching_law:0/actuator:0 is the paper scenario's loop, the one
// quadsim_bench_handwritten times by the same name.
void BM_ClosedLoopRhs(benchmark::State& state) {
  Scenario sc = paper_scenario(static_cast<ReachingLaw>(state.range(0)));
  sc.actuator.kind = static_cast<ActuatorKind>(state.range(1));
  const ClosedLoop loop(sc);
  std::vector<double> x = loop.initial_state(), dx(x.size());
  x[plant_index::kPhi] = 0.01;
  x[plant_index::kXDot] = 0.3;
  double t = 0.0;
  for (auto _ : state) {
    loop.rhs(t, x, dx);
    benchmark::DoNotOptimize(dx.data());
    t += 1e-6;
  }
}
BENCHMARK(BM_ClosedLoopRhs)
    ->ArgsProduct({benchmark::CreateDenseRange(0, static_cast<int>(kReachingLawNames.size()) - 1, 1),
                   benchmark::CreateDenseRange(0, static_cast<int>(kActuatorNames.size()) - 1, 1)})
    ->ArgNames({"reaching_law", "actuator"});

// One RHS evaluation at the 2001 output samples of the paper run (rk45), in turn: the
// mean cost along the trajectory, where the surfaces sit inside the boundary layer and
// tanh costs more than at the fixed state above. This is the RHS time the integrator
// overhead is computed with (bench/performance_table.py).
void BM_ClosedLoopRhsAlongRun(benchmark::State& state) {
  Scenario sc = paper_scenario(ReachingLaw::kNominal);
  sc.integrator = "rk45";
  const RunResult run = simulate(sc);
  const ClosedLoop loop(sc);
  std::vector<std::vector<double>> xs;
  for (std::size_t r = 0; r < run.t.size(); ++r) {
    std::vector<double> x(run.state.row(r).begin(), run.state.row(r).end());
    x.insert(x.end(), run.aux_state.row(r).begin(), run.aux_state.row(r).end());
    xs.push_back(std::move(x));
  }
  std::vector<double> dx(loop.dimension());
  std::size_t i = 0;
  for (auto _ : state) {
    loop.rhs(run.t[i], xs[i], dx);
    benchmark::DoNotOptimize(dx.data());
    if (++i == xs.size()) i = 0;
  }
}
BENCHMARK(BM_ClosedLoopRhsAlongRun);

// The paper run's own right-hand sides (rk45, rtol 1e-6): every (t, x) the integrator
// evaluated, recorded once, then evaluated again in that order per iteration. Its time
// is "the RHS evaluations' cost" of one run, which a sweep's CPU time per run is set
// against (bench/sweep_throughput.py): the inputs the integrator gives, not a fixed
// state (BM_ClosedLoopRhs) or the output samples (BM_ClosedLoopRhsAlongRun).
void BM_PaperRunRhsEvaluations(benchmark::State& state) {
  Scenario sc = paper_scenario(ReachingLaw::kNominal);
  sc.integrator = "rk45";
  const ClosedLoop loop(sc);
  struct Recording final : OdeSystem {
    const ClosedLoop& loop;
    mutable std::vector<double> t;
    mutable std::vector<std::vector<double>> x;
    explicit Recording(const ClosedLoop& l) : loop(l) {}
    std::size_t dimension() const override { return loop.dimension(); }
    void rhs(double ti, std::span<const double> xi, std::span<double> dxdt) const override {
      t.push_back(ti);
      x.emplace_back(xi.begin(), xi.end());
      loop.rhs(ti, xi, dxdt);
    }
  } recording(loop);
  IntegratorOptions options = sc.integrator_options;
  options.max_steps = step_budget(sc);
  const auto integrator = make_integrator("rk45", options);
  integrator->integrate(recording, 0.0, loop.initial_state(), sc.t_final, output_grid(sc.t_final, sc.output_dt));
  std::vector<double> dx(loop.dimension());
  for (auto _ : state) {
    for (std::size_t i = 0; i < recording.t.size(); ++i) {
      loop.rhs(recording.t[i], recording.x[i], dx);
      benchmark::DoNotOptimize(dx.data());
    }
  }
  state.counters["rhs_evals"] = static_cast<double>(recording.t.size());
  state.counters["ns_per_eval"] = benchmark::Counter(static_cast<double>(recording.t.size()),
                                                     benchmark::Counter::kIsIterationInvariantRate |
                                                         benchmark::Counter::kInvert);
}
BENCHMARK(BM_PaperRunRhsEvaluations)->Unit(benchmark::kMillisecond);

// One full simulate() per iteration; the run's cost statistics as counters.
void time_runs(benchmark::State& state, const Scenario& sc) {
  IntegratorStats stats;
  for (auto _ : state) {
    const RunResult run = simulate(sc);
    if (!run.status.ok()) state.SkipWithError(run.status.text().c_str());
    stats = run.stats;
  }
  state.counters["steps"] = static_cast<double>(stats.steps);
  state.counters["rhs_evals"] = static_cast<double>(stats.rhs_evals);
  state.counters["events"] = static_cast<double>(stats.events);
  state.counters["jacobian_evals"] = static_cast<double>(stats.jacobian_evals);
}

void BM_PaperScenario(benchmark::State& state, std::string integrator) {
  Scenario sc = paper_scenario(ReachingLaw::kNominal);
  sc.integrator = integrator;
  time_runs(state, sc);
}
BENCHMARK_CAPTURE(BM_PaperScenario, cvode_bdf, std::string("cvode_bdf"))->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PaperScenario, cvode_adams, std::string("cvode_adams"))->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PaperScenario, rk45, std::string("rk45"))->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PaperScenario, rk4, std::string("rk4"))->Unit(benchmark::kMillisecond);

// The rk45 paper run as `simulate --set integrator.name=rk45 --out f.h5` does it in its
// process: records streamed to a sink that keeps the metrics window, then the file and
// run attributes (metrics included). `hdf5` writes them with RunStreamWriter into a
// results file (uncompressed, simulate's default) and commits it; `discarded` does the
// same work with a sink that drops the rows. hdf5 against BM_PaperScenario/rk45 is the
// cost of writing the results (bench/performance_table.py). `bare_hdf5` writes the same
// file with bare HDF5 calls (bench/bare_hdf5/, the same file: BareHdf5Writer.*): the
// floor of the layout, against which hdf5 is the cost of ResultsFile's own work
// (docs/performance.md §11).
class DiscardingSink final : public RunSink {
 public:
  void begin(const RunResult& layout) override { benchmark::DoNotOptimize(layout.state.cols()); }
  void append(const RunResult& chunk) override { benchmark::DoNotOptimize(chunk.state.data.data()); }
};

enum class Output { kDiscarded, kHdf5, kBareHdf5 };

void BM_PaperScenarioOutput(benchmark::State& state, Output output, const std::string& integrator) {
  const config::LoadedConfig cfg = config::load_config(std::nullopt, {"integrator.name=" + integrator});
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("quadsim_bench_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::filesystem::path path = dir / "f.h5";
  IntegratorStats stats;
  for (auto _ : state) {
    RunOptions options;
    ensemble::keep_metrics_window(cfg.scenario, options);
    if (output != Output::kDiscarded) {
      // A new file each time, as `--out f.h5` writes one: deleting the previous file is
      // the file system's work of --overwrite, not of writing results, and stays untimed.
      state.PauseTiming();
      std::filesystem::remove(path);
      state.ResumeTiming();
    }
    if (output == Output::kBareHdf5) {
      bench::BareHdf5Writer writer(path, "run", ensemble::program_file_attributes(cfg, "simulate"));
      options.sink = &writer;
      const RunResult run = simulate(cfg.scenario, options);
      writer.finish(run_group_attributes(run, ensemble::run_attributes(cfg.scenario, run)));
      stats = run.stats;
    } else if (output == Output::kHdf5) {
      ResultsFile results = ResultsFile::create(path, /*overwrite=*/true);
      results.set_compression(0);
      results.set_file_attributes(ensemble::program_file_attributes(cfg, "simulate"));
      RunStreamWriter writer(results, "run", false, false);
      options.sink = &writer;
      const RunResult run = simulate(cfg.scenario, options);
      writer.finish(run, ensemble::run_attributes(cfg.scenario, run));
      results.commit();
      stats = run.stats;
    } else {
      DiscardingSink sink;
      options.sink = &sink;
      const RunResult run = simulate(cfg.scenario, options);
      const Attributes attributes = ensemble::run_attributes(cfg.scenario, run);
      benchmark::DoNotOptimize(attributes.data());
      stats = run.stats;
    }
  }
  std::filesystem::remove_all(dir);
  state.counters["rhs_evals"] = static_cast<double>(stats.rhs_evals);
}
BENCHMARK_CAPTURE(BM_PaperScenarioOutput, discarded, Output::kDiscarded, std::string("rk45"))
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PaperScenarioOutput, hdf5, Output::kHdf5, std::string("rk45"))->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PaperScenarioOutput, bare_hdf5, Output::kBareHdf5, std::string("rk45"))
    ->Unit(benchmark::kMillisecond);
// The same at the paper scenario's default integrator (cvode_bdf): the write is the same
// work, the run it is added to three times longer.
BENCHMARK_CAPTURE(BM_PaperScenarioOutput, discarded_cvode_bdf, Output::kDiscarded, std::string("cvode_bdf"))
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PaperScenarioOutput, hdf5_cvode_bdf, Output::kHdf5, std::string("cvode_bdf"))
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PaperScenarioOutput, bare_hdf5_cvode_bdf, Output::kBareHdf5, std::string("cvode_bdf"))
    ->Unit(benchmark::kMillisecond);

// The write alone, outside any run: the rk45 paper run's records, made once, written to
// a new file per iteration through ResultsFile (`hdf5`) and with bare HDF5 calls
// (`bare_hdf5`), in one piece of 2001 rows. With the caches warm from the previous
// write, this is the least the layout costs (docs/performance.md §11).
void BM_ResultsWriteOnly(benchmark::State& state, Output output) {
  const config::LoadedConfig cfg = config::load_config(std::nullopt, {"integrator.name=rk45"});
  RunOptions options;
  ensemble::keep_metrics_window(cfg.scenario, options);
  const RunResult run = simulate(cfg.scenario, options);
  const Attributes run_attrs = ensemble::run_attributes(cfg.scenario, run);
  const Attributes file_attrs = ensemble::program_file_attributes(cfg, "simulate");
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("quadsim_bench_write_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::filesystem::path path = dir / "f.h5";
  for (auto _ : state) {
    state.PauseTiming();
    std::filesystem::remove(path);
    state.ResumeTiming();
    if (output == Output::kBareHdf5) {
      bench::BareHdf5Writer writer(path, "run", file_attrs);
      writer.begin(run);
      writer.append(run);
      writer.finish(run_group_attributes(run, run_attrs));
    } else {
      ResultsFile results = ResultsFile::create(path, /*overwrite=*/true);
      results.set_compression(0);
      results.set_file_attributes(file_attrs);
      write_run(results, "run", run, run_attrs, /*write_events=*/false);
      results.commit();
    }
  }
  std::filesystem::remove_all(dir);
}
BENCHMARK_CAPTURE(BM_ResultsWriteOnly, hdf5, Output::kHdf5)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_ResultsWriteOnly, bare_hdf5, Output::kBareHdf5)->Unit(benchmark::kMicrosecond);

// integrator.jacobian (docs/model.md §8.1): cvode_bdf with CVODE's difference quotients
// against the closed loop's analytic Jacobian, on the stiff dc_motor case (k_m = 5000 1/s,
// rtol 1e-8, atol 1e-10; docs/model.md §3.4) and on the paper scenario at the defaults.
// bench/jacobian_compare.py runs the pairs alternately and prints the ratios.
Scenario stiff_dc_motor() {
  Scenario sc = paper_scenario(ReachingLaw::kNominal);
  sc.actuator.kind = ActuatorKind::kDcMotor;
  sc.actuator.motor.k_m = 5000.0;
  sc.integrator_options.rtol = 1e-8;
  sc.integrator_options.atol = 1e-10;
  return sc;
}
void BM_CvodeBdfJacobian(benchmark::State& state, Scenario sc, JacobianSource jacobian) {
  sc.integrator = "cvode_bdf";
  sc.jacobian = jacobian;
  time_runs(state, sc);
}
BENCHMARK_CAPTURE(BM_CvodeBdfJacobian, stiff_dc_motor_difference_quotient, stiff_dc_motor(),
                  JacobianSource::kDifferenceQuotient)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_CvodeBdfJacobian, stiff_dc_motor_analytic, stiff_dc_motor(), JacobianSource::kAnalytic)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_CvodeBdfJacobian, paper_difference_quotient, paper_scenario(ReachingLaw::kNominal),
                  JacobianSource::kDifferenceQuotient)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_CvodeBdfJacobian, paper_analytic, paper_scenario(ReachingLaw::kNominal),
                  JacobianSource::kAnalytic)->Unit(benchmark::kMillisecond);

// One Jacobian of the closed loop: the analytic one, and the n right-hand sides a
// difference-quotient Jacobian costs (CVODE's dense one evaluates f once per column).
ClosedLoop jacobian_loop(ActuatorKind actuator) {
  Scenario sc = paper_scenario(ReachingLaw::kNominal);
  sc.actuator.kind = actuator;
  sc.jacobian = JacobianSource::kAnalytic;
  return ClosedLoop(sc);
}
std::vector<double> jacobian_state(const ClosedLoop& loop) {
  std::vector<double> x = loop.initial_state();
  x[plant_index::kPhi] = 0.01;
  x[plant_index::kXDot] = 0.3;
  return x;
}
void BM_ClosedLoopJacobian(benchmark::State& state) {
  const ClosedLoop loop = jacobian_loop(static_cast<ActuatorKind>(state.range(0)));
  const std::vector<double> x = jacobian_state(loop);
  std::vector<double> jac(x.size() * x.size());
  double t = 0.0;
  for (auto _ : state) {
    loop.jacobian(t, x, jac);
    benchmark::DoNotOptimize(jac.data());
    t += 1e-6;
  }
}
BENCHMARK(BM_ClosedLoopJacobian)->Arg(0)->Arg(2)->ArgName("actuator");
void BM_ClosedLoopDifferenceQuotientJacobian(benchmark::State& state) {
  const ClosedLoop loop = jacobian_loop(static_cast<ActuatorKind>(state.range(0)));
  std::vector<double> x = jacobian_state(loop), f(x.size());
  double t = 0.0;
  for (auto _ : state) {
    for (std::size_t j = 0; j < x.size(); ++j) {
      const double saved = x[j];
      x[j] += 1e-8 * std::max(1.0, std::abs(saved));
      loop.rhs(t, x, f);
      benchmark::DoNotOptimize(f.data());
      x[j] = saved;
    }
    t += 1e-6;
  }
}
BENCHMARK(BM_ClosedLoopDifferenceQuotientJacobian)->Arg(0)->Arg(2)->ArgName("actuator");

// Event mode (ideal sign, docs/event_mode.md) against the boundary layer tanh with eps = 1e-3, on
// the paper scenario at each integrator's default options.
void BM_PaperSwitching(benchmark::State& state, std::string integrator, bool event_mode,
                       ReachingLaw law = ReachingLaw::kNominal) {
  Scenario sc = paper_scenario(law);
  sc.integrator = integrator;
  if (event_mode) {
    sc.controller.switching = Switching::kSign;
    sc.controller.switching_mode = SwitchingMode::kEvent;
  } else {
    sc.controller.epsilon = 1e-3;
  }
  time_runs(state, sc);
}
BENCHMARK_CAPTURE(BM_PaperSwitching, event_cvode_bdf, std::string("cvode_bdf"), true)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PaperSwitching, tanh1e-3_cvode_bdf, std::string("cvode_bdf"), false)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PaperSwitching, event_cvode_adams, std::string("cvode_adams"), true)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PaperSwitching, tanh1e-3_cvode_adams, std::string("cvode_adams"), false)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PaperSwitching, event_rk45, std::string("rk45"), true)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PaperSwitching, tanh1e-3_rk45, std::string("rk45"), false)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PaperSwitching, event_rk4, std::string("rk4"), true)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PaperSwitching, tanh1e-3_rk4, std::string("rk4"), false)->Unit(benchmark::kMillisecond);
// Super-twisting: event mode through its second-order sliding sets (docs/event_mode.md §10)
// against its boundary layer eps = 1e-3.
BENCHMARK_CAPTURE(BM_PaperSwitching, st_event_cvode_bdf, std::string("cvode_bdf"), true, ReachingLaw::kSuperTwisting)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PaperSwitching, st_tanh1e-3_cvode_bdf, std::string("cvode_bdf"), false, ReachingLaw::kSuperTwisting)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PaperSwitching, st_event_cvode_adams, std::string("cvode_adams"), true, ReachingLaw::kSuperTwisting)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PaperSwitching, st_tanh1e-3_cvode_adams, std::string("cvode_adams"), false,
                  ReachingLaw::kSuperTwisting)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PaperSwitching, st_event_rk45, std::string("rk45"), true, ReachingLaw::kSuperTwisting)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PaperSwitching, st_tanh1e-3_rk45, std::string("rk45"), false, ReachingLaw::kSuperTwisting)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PaperSwitching, st_event_rk4, std::string("rk4"), true, ReachingLaw::kSuperTwisting)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PaperSwitching, st_tanh1e-3_rk4, std::string("rk4"), false, ReachingLaw::kSuperTwisting)
    ->Unit(benchmark::kMillisecond);

// The paper scenario under a sampled controller (docs/model.md §15): the loop resets the
// integrator's session at every sample (docs/model.md §8.4). The targets of the
// sampled-data work compare cvode_bdf with rk45 at 10 kHz, and cvode_bdf at 1 kHz with
// BM_PaperScenario/cvode_bdf (docs/performance.md §14).
void BM_PaperSampled(benchmark::State& state, std::string integrator, double rate, JacobianSource jacobian) {
  Scenario sc = paper_scenario(ReachingLaw::kNominal);
  sc.integrator = integrator;
  sc.controller.sample_rate = rate;
  sc.jacobian = jacobian;
  time_runs(state, sc);
}
BENCHMARK_CAPTURE(BM_PaperSampled, cvode_bdf_1kHz, std::string("cvode_bdf"), 1e3, JacobianSource::kDifferenceQuotient)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PaperSampled, cvode_bdf_analytic_1kHz, std::string("cvode_bdf"), 1e3, JacobianSource::kAnalytic)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PaperSampled, rk45_1kHz, std::string("rk45"), 1e3, JacobianSource::kDifferenceQuotient)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PaperSampled, cvode_bdf_10kHz, std::string("cvode_bdf"), 1e4, JacobianSource::kDifferenceQuotient)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PaperSampled, cvode_bdf_analytic_10kHz, std::string("cvode_bdf"), 1e4, JacobianSource::kAnalytic)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PaperSampled, rk45_10kHz, std::string("rk45"), 1e4, JacobianSource::kDifferenceQuotient)
    ->Unit(benchmark::kMillisecond);

// The shipped missions (experiments/configs/waypoints.toml, figure_eight.toml), loaded
// as a user's file is: the components' cost beside the paper scenario's fast path.
void BM_Mission(benchmark::State& state, std::string file, std::string integrator) {
  Scenario sc;
  try {
    sc = config::load_config(std::filesystem::path(QUADSIM_CONFIGS_DIR) / file, {}).scenario;
  } catch (const std::exception& e) {
    state.SkipWithError(e.what());
    return;
  }
  sc.integrator = integrator;
  time_runs(state, sc);
}
BENCHMARK_CAPTURE(BM_Mission, waypoints_cvode_bdf, std::string("waypoints.toml"), std::string("cvode_bdf"))
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Mission, waypoints_rk45, std::string("waypoints.toml"), std::string("rk45"))
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Mission, figure_eight_cvode_bdf, std::string("figure_eight.toml"), std::string("cvode_bdf"))
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Mission, figure_eight_rk45, std::string("figure_eight.toml"), std::string("rk45"))
    ->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace quadsim

// The allocator as every quadsim program sets it (docs/performance.md §5), so that the
// runs here see the memory behaviour of the simulate process they stand for.
int main(int argc, char** argv) {
  quadsim::cli::keep_freed_memory();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
