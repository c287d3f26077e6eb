// The standard IVP test problems (integrators/testset) and what the integrators
// achieve on them.
//
// Sources of the reference values used here (each also named where it is used):
//   [TS]  F. Mazzia, C. Magherini, Test Set for IVP Solvers, release 2.4, University
//         of Bari: problem files hires.f, vdpol.f, rober.f, orego.f (subroutine solut),
//         and the driver report.f (subroutine getscd) for the scd definition.
//   [HNW] E. Hairer, S. P. Norsett, G. Wanner, Solving Ordinary Differential Equations I,
//         2nd ed., Springer 1993, Sect. II.0: Arenstorf orbit, its initial value and
//         period T = 17.0652165601579625588917206249.
//   [CV]  SUNDIALS 6.x examples/cvode/serial/cvRoberts_dns.c (equations, tolerances,
//         output times, check_ans reference at t = 4e10) and its documented output
//         cvRoberts_dns.out (root times, outputs, final statistics): github.com/LLNL/
//         sundials at commit 5399b9e085e664a0787d0853f484aac192e87b65, the version
//         printed with CVodePrintAllStats, byte for byte the file Debian's 6.4.1
//         libsundials-dev installs in /usr/share/doc/libsundials-dev/examples.
//
// scd (significant correct digits) is the Test Set's: -log10 of the largest relative
// error over the components at t_end, relative in every component of hires, vdpol,
// rober and orego; for Arenstorf's two components whose reference is 0 the absolute
// error (see integrators/testset/problems.hpp).

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <ostream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "quadsim/integrators/integrator.hpp"
#include "quadsim/integrators/registry.hpp"
#include "quadsim/integrators/testset/problems.hpp"

namespace quadsim::testset {
namespace {

const TestProblem& problem(const std::string& name) {
  const TestProblem* p = find_problem(name);
  if (p == nullptr) throw std::invalid_argument("no test problem " + name);
  return *p;
}

SolveResult solve_at(const std::string& name, const std::string& integrator, double rtol,
                     long max_steps = 1'000'000) {
  IntegratorOptions options;
  options.rtol = rtol;
  options.max_steps = max_steps;
  return solve(problem(name), integrator, options);
}

// ---- the registry ---------------------------------------------------------------

TEST(IvpTestset, RegistryHoldsEveryProblemOnce) {
  const std::vector<std::string> expected = {"hires", "vdpol", "rober", "orego", "arenstorf", "cvroberts"};
  std::vector<std::string> names;
  for (const TestProblem* p : all_problems()) names.push_back(p->name);
  EXPECT_EQ(names, expected);
  EXPECT_EQ(find_problem("nonesuch"), nullptr);

  for (const TestProblem* p : all_problems()) {
    SCOPED_TRACE(p->name);
    EXPECT_EQ(find_problem(p->name), p);
    ASSERT_NE(p->system, nullptr);
    EXPECT_EQ(p->system->dimension(), p->dimension());
    EXPECT_EQ(p->reference.size(), p->dimension());
    EXPECT_EQ(p->atol_per_rtol.size(), p->dimension());
    EXPECT_FALSE(p->description.empty());
    EXPECT_FALSE(p->source.empty());
    EXPECT_LT(p->t0, p->t_end);
    ASSERT_FALSE(p->output_times.empty());
    EXPECT_TRUE(std::is_sorted(p->output_times.begin(), p->output_times.end()));
    EXPECT_GE(p->output_times.front(), p->t0);
    EXPECT_EQ(p->output_times.back(), p->t_end);
    EXPECT_EQ(p->stiff, p->name != "arenstorf");
  }
}

TEST(IvpTestset, RoberOutputTimesAreLogSpaced) {
  const TestProblem& rober = problem("rober");
  // 0, then 4 per decade from 1e-5 to 1e11.
  ASSERT_EQ(rober.output_times.size(), 66u);
  EXPECT_EQ(rober.output_times[0], 0.0);
  for (std::size_t i = 2; i < rober.output_times.size(); ++i) {
    EXPECT_NEAR(rober.output_times[i] / rober.output_times[i - 1], std::pow(10.0, 0.25), 1e-12);
  }
}

// The registry's data, digit for digit as published (a second copy guards edits).
TEST(IvpTestset, ReferenceValuesAreThePublishedOnes) {
  // [TS] hires.f, solut ("true double precision RADAU5 on Cray C90").
  EXPECT_EQ(problem("hires").reference,
            (std::vector<double>{0.7371312573325668e-3, 0.1442485726316185e-3, 0.5888729740967575e-4,
                                 0.1175651343283149e-2, 0.2386356198831331e-2, 0.6238968252742796e-2,
                                 0.2849998395185769e-2, 0.2850001604814231e-2}));
  EXPECT_EQ(problem("hires").t_end, 321.8122);
  // [TS] vdpol.f, solut.
  EXPECT_EQ(problem("vdpol").reference, (std::vector<double>{0.1706167732170483e1, -0.8928097010247975e0}));
  // [TS] rober.f, solut.
  EXPECT_EQ(problem("rober").reference,
            (std::vector<double>{0.2083340149701255e-7, 0.8333360770334713e-13, 0.9999999791665050e0}));
  EXPECT_EQ(problem("rober").t_end, 1e11);
  // [TS] orego.f, solut.
  EXPECT_EQ(problem("orego").reference,
            (std::vector<double>{0.1000814870318523e1, 0.1228178521549917e4, 0.1320554942846706e3}));
  // [HNW] Sect. II.0: y(T) = y(0).
  EXPECT_EQ(problem("arenstorf").reference,
            (std::vector<double>{0.994, 0.0, 0.0, -2.00158510637908252240537862224}));
  EXPECT_EQ(problem("arenstorf").t_end, 17.0652165601579625588917206249);
  // [CV] cvRoberts_dns.c, check_ans.
  EXPECT_EQ(problem("cvroberts").reference,
            (std::vector<double>{5.2083495894337328e-08, 2.0833399429795671e-13, 9.9999994791629776e-01}));
  // [CV] cvRoberts_dns.c: RTOL 1e-4, ATOL (1e-8, 1e-14, 1e-6).
  const std::vector<double> atol = problem("cvroberts").atol(1e-4);
  ASSERT_EQ(atol.size(), 3u);
  EXPECT_DOUBLE_EQ(atol[0], 1e-8);
  EXPECT_DOUBLE_EQ(atol[1], 1e-14);
  EXPECT_DOUBLE_EQ(atol[2], 1e-6);
}

// ---- scd ----------------------------------------------------------------------------

TEST(IvpTestset, AccuracyIsTheTestSetScd) {
  const TestProblem& hires = problem("hires");
  std::vector<double> y = hires.reference;
  EXPECT_DOUBLE_EQ(accuracy(hires, y, 1e-8).scd, 16.0);  // report.f: exact -> uround 1e-16
  y[3] *= 1.0 + 1e-6;                                     // relative error 1e-6 in one component
  EXPECT_NEAR(accuracy(hires, y, 1e-8).scd, 6.0, 1e-9);
  // mescd: |err| / (atol/rtol + |ref|), atol/rtol = 1e-4 for hires.
  const double ref = hires.reference[3];
  EXPECT_NEAR(accuracy(hires, y, 1e-8).mescd, -std::log10(1e-6 * ref / (1e-4 + ref)), 1e-9);

  // Arenstorf: y2(T) = 0, measured absolutely.
  const TestProblem& arenstorf = problem("arenstorf");
  std::vector<double> x = arenstorf.reference;
  x[1] = 1e-7;
  EXPECT_NEAR(accuracy(arenstorf, x, 1e-8).scd, 7.0, 1e-9);

  std::vector<double> nan_state = hires.reference;
  nan_state[0] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(accuracy(hires, nan_state, 1e-8).scd, -HUGE_VAL);
}

// ---- Jacobians ------------------------------------------------------------------------

// J_ij against Richardson-extrapolated central differences (error O(h^4)).
void expect_jacobian_matches_differences(const OdeSystem& system, double t, std::vector<double> x) {
  const std::size_t n = system.dimension();
  ASSERT_TRUE(system.has_jacobian());
  std::vector<double> jac(n * n);
  system.jacobian(t, x, jac);
  const double x_scale = std::max(1e-300, *std::max_element(x.begin(), x.end(), [](double a, double b) {
    return std::abs(a) < std::abs(b);
  }));
  std::vector<double> f_plus(n), f_minus(n), f0(n);
  system.rhs(t, x, f0);
  auto central = [&](std::size_t j, double h, std::vector<double>& d) {
    const double xj = x[j];
    x[j] = xj + h;
    system.rhs(t, x, f_plus);
    x[j] = xj - h;
    system.rhs(t, x, f_minus);
    x[j] = xj;
    for (std::size_t i = 0; i < n; ++i) d[i] = (f_plus[i] - f_minus[i]) / (2.0 * h);
  };
  std::vector<double> d_h(n), d_h2(n);
  for (std::size_t j = 0; j < n; ++j) {
    const double h = 1e-5 * std::max(std::abs(x[j]), 1e-3 * std::abs(x_scale));
    central(j, h, d_h);
    central(j, h / 2.0, d_h2);
    for (std::size_t i = 0; i < n; ++i) {
      double row_max = 0.0;
      for (std::size_t k = 0; k < n; ++k) row_max = std::max(row_max, std::abs(jac[i * n + k]));
      const double difference = (4.0 * d_h2[i] - d_h[i]) / 3.0;
      // Truncation ~1e-7 of the row, rounding ~ eps |f_i| / h.
      const double tol = 1e-7 * row_max + 1e3 * std::numeric_limits<double>::epsilon() *
                                              (std::abs(f0[i]) + row_max * std::abs(x_scale)) / h;
      EXPECT_NEAR(jac[i * n + j], difference, tol) << "d f_" << i << " / d x_" << j;
    }
  }
}

TEST(IvpTestset, JacobiansMatchFiniteDifferences) {
  for (const TestProblem* p : all_problems()) {
    SCOPED_TRACE(p->name);
    // States: the initial value, the end-point reference, and a state a third of the
    // way along a cvode_bdf trajectory (not halfway: Arenstorf's orbit is symmetric and
    // crosses y2 = 0 there, as it does at t0 and t_end, which would hide y2 terms).
    IntegratorOptions options;
    options.rtol = 1e-6;
    const SolveResult run = solve(*p, "cvode_bdf", options);
    ASSERT_TRUE(run.ok()) << run.status_text();
    const std::size_t inner = run.output.size() / 3;
    const std::vector<double> x(run.output.state(inner).begin(), run.output.state(inner).end());
    expect_jacobian_matches_differences(*p->system, p->t0, p->y0);
    expect_jacobian_matches_differences(*p->system, p->t_end, p->reference);
    expect_jacobian_matches_differences(*p->system, run.output.t[inner], x);
  }
}

// ---- significant correct digits at rtol 1e-8 ------------------------------------------

struct ScdCase {
  std::string problem;
  std::string integrator;
  double rtol;  // adaptive methods
  int log2_steps;  // rk4: h = (t_end - t0) / 2^log2_steps
};

void PrintTo(const ScdCase& c, std::ostream* os) {
  *os << c.problem << " " << c.integrator;
  if (c.integrator == "rk4") {
    *os << " h = span / 2^" << c.log2_steps;
  } else {
    *os << " rtol " << c.rtol;
  }
}

std::string case_name(const testing::TestParamInfo<ScdCase>& info) {
  return info.param.problem + "_" + info.param.integrator;
}

class ScdAtTolerance : public testing::TestWithParam<ScdCase> {};

TEST_P(ScdAtTolerance, AtLeastFiveDigits) {
  const ScdCase& c = GetParam();
  const TestProblem& p = problem(c.problem);
  IntegratorOptions options;
  options.rtol = c.rtol;
  options.max_steps = 1'000'000;
  if (c.integrator == "rk4") options.h = (p.t_end - p.t0) / std::ldexp(1.0, c.log2_steps);
  const SolveResult run = solve(p, c.integrator, options);
  ASSERT_TRUE(run.ok()) << run.status_text();
  const Accuracy a = accuracy(p, run.y_end, c.rtol);
  EXPECT_GE(a.scd, 5.0) << "mescd " << a.mescd << ", " << run.stats.steps << " steps";
  // The integrator's own counters agree with the calls the system saw.
  EXPECT_EQ(run.stats.rhs_evals, run.counted_rhs_evals);
  EXPECT_EQ(run.stats.jacobian_evals, run.counted_jacobian_evals);
  if (c.integrator == "rk4") {
    EXPECT_EQ(run.stats.steps, 1L << c.log2_steps);
  }
}

INSTANTIATE_TEST_SUITE_P(
    IvpTestset, ScdAtTolerance,
    testing::Values(
        // Stiff Test Set problems with BDF at rtol 1e-8 (measured 6.3, 6.2, 7.0, 5.9).
        ScdCase{"hires", "cvode_bdf", 1e-8, 0}, ScdCase{"vdpol", "cvode_bdf", 1e-8, 0},
        ScdCase{"rober", "cvode_bdf", 1e-8, 0}, ScdCase{"orego", "cvode_bdf", 1e-8, 0},
        // Arenstorf, non-stiff: rk45 at 1e-8 (measured 5.3); rk4 with 2^19 steps
        // (measured 6.2; 2^18 give 4.96).
        ScdCase{"arenstorf", "rk45", 1e-8, 0}, ScdCase{"arenstorf", "rk4", 1e-8, 19},
        // CVODE's Adams reaches only 3-4.6 digits at rtol 1e-8 on this orbit (depending
        // on atol; the same numbers as CVODE 6.4.1 called directly with the same
        // settings), 5.5 at 1e-10: it needs rtol 1e-11 (measured 5.9) for 5 digits.
        ScdCase{"arenstorf", "cvode_adams", 1e-11, 0}),
    case_name);

// Tighter tolerances buy digits: from rtol 1e-6 to 1e-10 at least 2.5 of them
// (measured 3.3 - 4.0), i.e. the error follows the tolerance, not just meets a floor.
TEST(IvpTestset, ScdFollowsTheTolerance) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"hires", "cvode_bdf"}, {"vdpol", "cvode_bdf"}, {"rober", "cvode_bdf"},
      {"orego", "cvode_bdf"}, {"arenstorf", "rk45"}};
  for (const auto& [name, integrator] : cases) {
    SCOPED_TRACE(name + " " + integrator);
    const SolveResult loose = solve_at(name, integrator, 1e-6);
    const SolveResult tight = solve_at(name, integrator, 1e-10);
    ASSERT_TRUE(loose.ok()) << loose.status_text();
    ASSERT_TRUE(tight.ok()) << tight.status_text();
    const double gained = accuracy(problem(name), tight.y_end, 1e-10).scd -
                          accuracy(problem(name), loose.y_end, 1e-6).scd;
    EXPECT_GE(gained, 2.5);
  }
}

// rk4 is fourth order: halving h gains log10(16) = 1.2 digits.
TEST(IvpTestset, Rk4IsFourthOrderOnArenstorf) {
  const TestProblem& p = problem("arenstorf");
  auto scd_with = [&](int log2_steps) {
    IntegratorOptions options;
    options.h = (p.t_end - p.t0) / std::ldexp(1.0, log2_steps);
    const SolveResult run = solve(p, "rk4", options);
    EXPECT_TRUE(run.ok()) << run.status_text();
    return accuracy(p, run.y_end, options.rtol).scd;
  };
  const double order = (scd_with(19) - scd_with(18)) / std::log10(2.0);
  EXPECT_NEAR(order, 4.0, 0.3);
}

// Explicit methods on a stiff problem use up the step budget: a status, not a throw.
TEST(IvpTestset, ExplicitMethodOnStiffProblemReportsMaxSteps) {
  const SolveResult run = solve_at("vdpol", "rk45", 1e-6, 20'000);
  EXPECT_EQ(run.status_text(), "MAX_STEPS");
  EXPECT_EQ(run.status.code, RunStatus::Code::kMaxSteps);
  EXPECT_EQ(run.stats.steps, 20'000);
  EXPECT_GT(run.stats.rhs_evals, 6 * 20'000);  // counted calls: >= 6 stages per step
  EXPECT_TRUE(run.y_end.empty());
}

// ---- cvRoberts_dns ------------------------------------------------------------------------

// solve() runs cvroberts as the example does: one CVODE BDF run with Newton, dense
// linear solver and analytic Jacobian, RTOL 1e-4, the vector ATOL (1e-8, 1e-14, 1e-6),
// roots recorded without stopping, h0 chosen by CVODE for a first tout of T1 = 0.4.
SolveResult solve_like_the_example() {
  const TestProblem& p = problem("cvroberts");
  IntegratorOptions options;
  options.rtol = p.source_rtol;
  return solve(p, "cvode_bdf", options);
}

// [CV] cvRoberts_dns.out: "At t = 2.6391e-01 ... rootsfound[] = 0 1" and
// "At t = 2.0790e+07 ... rootsfound[] = -1 0". Checked to 4 significant
// digits: |t - t_doc| <= 5e-4 |t_doc|. The run is the example's own
// computation, so its roots also print as the example's 5 digits ("%0.4e").
TEST(IvpTestset, CvRobertsRootsAreTheExamplesToFourDigits) {
  const TestProblem& p = problem("cvroberts");
  const std::vector<std::string> documented = {"2.6391e-01", "2.0790e+07"};
  const std::vector<std::vector<int>> documented_flags = {{0, 1}, {-1, 0}};
  ASSERT_EQ(p.roots.size(), 2u);  // the registry holds the same (a second copy guards edits)
  for (std::size_t k = 0; k < 2; ++k) {
    EXPECT_EQ(p.roots[k].t, std::stod(documented[k]));
    EXPECT_EQ(documented_flags[k][p.roots[k].function], p.roots[k].direction);
  }

  const SolveResult run = solve_like_the_example();
  ASSERT_TRUE(run.ok()) << run.status_text();
  ASSERT_EQ(run.root_times.size(), 2u);
  EXPECT_EQ(run.stats.events, 2);
  for (std::size_t k = 0; k < 2; ++k) {
    SCOPED_TRACE("root " + std::to_string(k));
    const double t_documented = std::stod(documented[k]);
    EXPECT_EQ(run.roots_found[k], documented_flags[k]);
    EXPECT_NEAR(run.root_times[k], t_documented, 5e-4 * t_documented);
    char printed[32];
    std::snprintf(printed, sizeof printed, "%0.4e", run.root_times[k]);
    EXPECT_EQ(printed, documented[k]) << "t = " << run.root_times[k];
  }
}

// The rest of [CV] cvRoberts_dns.out: the printed states at the output times (7 digits)
// and the final statistics. The example has no stop time and interpolates y(4e10) from
// a step to 4.115e10; here the last step ends at t_end, so y(4e10) is compared with
// check_ans's reference instead.
TEST(IvpTestset, CvRobertsOutputsAndStatisticsAreTheExamples) {
  const TestProblem& p = problem("cvroberts");
  const SolveResult run = solve_like_the_example();
  ASSERT_TRUE(run.ok()) << run.status_text();
  struct Printed {
    double t;
    std::vector<double> y;
  };
  const std::vector<Printed> printed = {
      {4.0e-01, {9.851641e-01, 3.386242e-05, 1.480205e-02}},
      {4.0e+00, {9.055097e-01, 2.240338e-05, 9.446793e-02}},
      {4.0e+01, {7.158017e-01, 9.185037e-06, 2.841892e-01}},
      {4.0e+02, {4.505360e-01, 3.223271e-06, 5.494608e-01}},
      {4.0e+03, {1.832299e-01, 8.944378e-07, 8.167692e-01}},
      {4.0e+04, {3.898902e-02, 1.622006e-07, 9.610108e-01}},
      {4.0e+05, {4.936383e-03, 1.984224e-08, 9.950636e-01}},
      {4.0e+06, {5.168093e-04, 2.068293e-09, 9.994832e-01}},
      {4.0e+07, {5.202440e-05, 2.081083e-10, 9.999480e-01}},
      {4.0e+08, {5.201061e-06, 2.080435e-11, 9.999948e-01}},
      {4.0e+09, {5.258603e-07, 2.103442e-12, 9.999995e-01}},
  };
  ASSERT_EQ(run.output.size(), p.output_times.size());
  for (std::size_t i = 0; i < printed.size(); ++i) {
    SCOPED_TRACE("t = " + std::to_string(printed[i].t));
    EXPECT_NEAR(run.output.t[i], printed[i].t, 1e-12 * printed[i].t);
    for (std::size_t j = 0; j < 3; ++j) {
      // "%14.6e": half a unit in the 7th significant digit.
      const double half_unit = 0.5e-6 * std::pow(10.0, std::floor(std::log10(printed[i].y[j])));
      EXPECT_NEAR(run.output.state(i)[j], printed[i].y[j], half_unit) << "y" << j + 1;
    }
  }
  // "Steps = 542", "Error test fails = 22", "RHS fn evals = 754", "LS RHS fn evals = 0",
  // "Jac fn evals = 11". ("Root fn evals = 570" counts the g evaluations CV_NORMAL
  // makes at each tout, which one CV_ONE_STEP run has no reason to make.)
  EXPECT_EQ(run.stats.steps, 542);
  EXPECT_EQ(run.stats.rejected_steps, 22);
  EXPECT_EQ(run.stats.rhs_evals, 754);
  EXPECT_EQ(run.stats.jacobian_evals, 11);

  // [CV] check_ans: WRMS norm of y(4e10) - ref with weights 1 / (rtol |ref| + 10 atol) < 1.
  ASSERT_EQ(run.output.t.back(), p.t_end);
  const std::vector<double> atol = p.atol(p.source_rtol);
  double sum = 0.0;
  for (std::size_t i = 0; i < 3; ++i) {
    const double weighted = (run.y_end[i] - p.reference[i]) / (p.source_rtol * std::abs(p.reference[i]) + 10.0 * atol[i]);
    sum += weighted * weighted;
  }
  EXPECT_LT(std::sqrt(sum / 3.0), 1.0);
}

// [CV] cvRoberts_dns.out: "Initial step size = 8.236259832589498e-14". The example sets
// no h0; CVODE estimates it for its first call CVode(tout = T1 = 0.4). Without the
// problem's initial_time_scale the estimate is made for t_end = 4e10 instead: 1.49e-8,
// and the roots move to 2.6400e-01 and 2.0799e+07 (measured), 3.7e-4 and 4.3e-4 from
// the printed ones, which they no longer equal when rounded to 4 digits.
TEST(IvpTestset, CvRobertsFirstStepIsTheExamples) {
  const TestProblem& p = problem("cvroberts");
  EXPECT_EQ(p.initial_time_scale, p.output_times.front() - p.t0);
  IntegratorOptions options;
  options.rtol = p.source_rtol;
  options.atol_vector = p.atol(p.source_rtol);
  options.record_steps = true;
  options.stop_at_roots = false;
  options.initial_time_scale = p.initial_time_scale;
  const IntegrationResult run =
      make_integrator("cvode_bdf", options)->integrate(*p.system, p.t0, p.y0, p.t_end, {});
  ASSERT_GE(run.steps.size(), 2u);
  EXPECT_DOUBLE_EQ(run.steps.t[1] - p.t0, 8.236259832589498e-14);

  options.initial_time_scale = 0.0;
  const IntegrationResult for_t_end =
      make_integrator("cvode_bdf", options)->integrate(*p.system, p.t0, p.y0, p.t_end, {});
  EXPECT_GT(for_t_end.steps.t[1] - p.t0, 1e-9);
}

// The example's printed roots carry its own error at rtol 1e-4: converged (rtol 1e-10
// and 1e-12 agree to 1e-9) they are 2.6401908e-01 and 2.0795497e+07, 4.1e-4 and 2.6e-4
// away from the printed ones (so those are 4-digit accurate only in this 5e-4 sense).
TEST(IvpTestset, CvRobertsConvergedRoots) {
  const TestProblem& p = problem("cvroberts");
  const SolveResult tight = solve_at("cvroberts", "cvode_bdf", 1e-10);
  const SolveResult tighter = solve_at("cvroberts", "cvode_bdf", 1e-12);
  ASSERT_TRUE(tight.ok()) << tight.status_text();
  ASSERT_TRUE(tighter.ok()) << tighter.status_text();
  ASSERT_EQ(tight.root_times.size(), p.roots.size());
  ASSERT_EQ(tighter.root_times.size(), p.roots.size());
  for (std::size_t k = 0; k < p.roots.size(); ++k) {
    SCOPED_TRACE("root " + std::to_string(k));
    EXPECT_EQ(tight.roots_found[k], tighter.roots_found[k]);
    EXPECT_NEAR(tight.root_times[k], p.roots[k].t, 5e-4 * p.roots[k].t);
    EXPECT_NEAR(tighter.root_times[k], tight.root_times[k], 1e-8 * tight.root_times[k]);
  }
}

// rk4 with h = 4e10 / 2^8 overflows in its first step: the interpolated root function
// is not finite, which is an error, not a root at t = NaN.
TEST(IvpTestset, CvRobertsRk4OverflowIsNonFinite) {
  const TestProblem& p = problem("cvroberts");
  IntegratorOptions options;
  options.h = (p.t_end - p.t0) / 256.0;
  const SolveResult run = solve(p, "rk4", options);
  EXPECT_EQ(run.status_text().rfind("NON_FINITE: rk4: NON_FINITE root function g[", 0), 0u) << run.status_text();
  EXPECT_EQ(run.status.code, RunStatus::Code::kNonFinite);
  EXPECT_TRUE(run.root_times.empty());
  EXPECT_TRUE(run.y_end.empty());
}

}  // namespace
}  // namespace quadsim::testset
