#pragma once
// Standard initial value test problems , as OdeSystems, with the reference
// solutions their sources publish, so that every integrator can be measured the way
// the numerical-ODE community measures codes:
//
//   hires      HIRES, 8 states, stiff                    Test Set for IVP Solvers
//   vdpol      Van der Pol, eps = 1e-6, stiff            Test Set for IVP Solvers
//   rober      Robertson kinetics on [0, 1e11], stiff    Test Set for IVP Solvers
//   orego      Oregonator, stiff                         Test Set for IVP Solvers
//   arenstorf  Arenstorf orbit, one period, non-stiff    Hairer, Norsett, Wanner I
//   cvroberts  Robertson on [0, 4e10] with two roots     SUNDIALS cvRoberts_dns
//
// Test Set: F. Mazzia and C. Magherini, "Test Set for IVP Solvers", release 2.4,
// University of Bari, 2008 (the Fortran problem files hires.f, vdpol.f, rober.f,
// orego.f: subroutines feval, jeval, init and solut).

#include <cstddef>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "quadsim/integrators/integrator.hpp"
#include "quadsim/integrators/ode_system.hpp"
#include "quadsim/integrators/run_status.hpp"

namespace quadsim::testset {

// A root the source documents: root function `function` crossed zero at time t.
struct DocumentedRoot {
  std::size_t function = 0;
  int direction = 0;  // +1 rising, -1 falling (CVodeGetRootInfo's sign)
  double t = 0.0;
};

struct TestProblem {
  std::string name;         // short name: hires, vdpol, rober, orego, arenstorf, cvroberts
  std::string description;  // one line
  std::string source;       // where the equations, data and reference come from
  bool stiff = false;
  double t0 = 0.0;
  double t_end = 0.0;
  std::vector<double> y0;
  // y(t_end) to the digits the source gives (Arenstorf: y0, the orbit is periodic).
  std::vector<double> reference;
  std::vector<double> output_times;  // inside [t0, t_end]; log-spaced for rober
  // Absolute tolerance per component for a relative tolerance rtol:
  // atol_i = atol_per_rtol[i] * rtol, passed as IntegratorOptions::atol_vector.
  std::vector<double> atol_per_rtol;
  // The tolerance the source itself runs the problem at (cvroberts: 1e-4), else 0.
  double source_rtol = 0.0;
  // IntegratorOptions::initial_time_scale of the source's run (cvroberts: its first
  // tout, T1 = 0.4, which sets CVODE's initial step), else 0.
  double initial_time_scale = 0.0;
  std::vector<DocumentedRoot> roots;  // documented roots, in time order
  const OdeSystem* system = nullptr;

  std::size_t dimension() const { return y0.size(); }
  std::vector<double> atol(double rtol) const;  // atol_per_rtol * rtol
};

// Every problem, in the order of the table above. The objects live for the program.
std::vector<const TestProblem*> all_problems();

// nullptr for an unknown name.
const TestProblem* find_problem(std::string_view name);

// "hires, vdpol, ..." for messages.
std::string problem_names();

// ---- accuracy ---------------------------------------------------------------

// Significant correct digits at the end point, as the Test Set's driver computes
// them (report.f, subroutine getscd):
//   scd   = -log10(max_i |y_i - ref_i| / |ref_i|)                  relative error
//   mescd = -log10(max_i |y_i - ref_i| / (atol_i / rtol + |ref_i|)) mixed error
// The Test Set uses the relative error for every component of hires, vdpol, rober
// and orego (absolute error only for its problem medakzo, none of ours), and skips
// components whose reference is below 1e-200 in magnitude. No Test Set problem here
// has such a component; Arenstorf's y2 and y1' return to exactly 0, and for those
// two this project uses the absolute error instead of skipping them. An exact
// match counts as an error of 1e-16 (the Test Set's uround).
struct Accuracy {
  double scd = 0.0;
  double mescd = 0.0;
};
Accuracy accuracy(const TestProblem& problem, std::span<const double> y, double rtol);

// ---- running a problem ------------------------------------------------------

// What solve() measured in one run.
struct SolveResult {
  RunStatus status;
  std::string flag;  // the integrator's flag of a failure ("MAX_STEPS", "CV_CONV_FAILURE", ...)
  bool ok() const { return status.ok(); }
  // "ok", "MAX_STEPS" (the step budget options.max_steps ran out), or
  // "<flag>: <message>" of the IntegrationError: the status column of ivp_testset.
  std::string status_text() const;
  std::vector<double> y_end;  // state at t_end when ok
  // Every root crossing, in order, with CVodeGetRootInfo-style flags per root function.
  std::vector<double> root_times;
  std::vector<std::vector<int>> roots_found;
  Trajectory output;      // samples at problem.output_times
  // A failed run has no statistics of its own: then rhs_evals and jacobian_evals are
  // the counted calls below, steps is the budget for MAX_STEPS and -1 for other failures.
  IntegratorStats stats;
  // Calls of rhs and jacobian counted by solve() itself (rhs including difference
  // quotients), an independent check of the integrator's counters.
  long counted_rhs_evals = 0;
  long counted_jacobian_evals = 0;
  double wall_time_s = 0.0;  // whole solve
};

// Integrates the problem from t0 to t_end in one make_integrator(integrator, options)
// run with options.atol_vector = problem.atol(options.rtol) and stop_at_roots = false:
// roots are recorded and the integration goes on, as cvRoberts_dns calls CVode again
// after CV_ROOT_RETURN. options.initial_time_scale, if 0, becomes the problem's.
// IntegrationError and StepBudgetExceeded become a status; bad options still throw.
SolveResult solve(const TestProblem& problem, std::string_view integrator,
                  IntegratorOptions options);

}  // namespace quadsim::testset
