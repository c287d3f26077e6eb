#include "quadsim/integrators/cvode_integrator.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <exception>
#include <limits>
#include <memory>
#include <sstream>
#include <type_traits>
#include <utility>
#include <vector>

#include <cvode/cvode.h>
#include <cvode/cvode_ls.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunmatrix/sunmatrix_dense.h>
#include <sunnonlinsol/sunnonlinsol_fixedpoint.h>
#include <sunnonlinsol/sunnonlinsol_newton.h>

#include "quadsim/integrators/cvode_kernels.hpp"
#include "quadsim/integrators/session.hpp"

namespace quadsim {
namespace {

// ---- RAII for the SUNDIALS handles ------------------------------------------------
struct ContextDeleter {
  void operator()(SUNContext context) const { SUNContext_Free(&context); }
};
struct VectorDeleter {
  void operator()(N_Vector v) const { N_VDestroy(v); }
};
struct MatrixDeleter {
  void operator()(SUNMatrix a) const { SUNMatDestroy(a); }
};
struct LinearSolverDeleter {
  void operator()(SUNLinearSolver ls) const { SUNLinSolFree(ls); }
};
struct NonlinearSolverDeleter {
  void operator()(SUNNonlinearSolver nls) const { SUNNonlinSolFree(nls); }
};
struct CvodeMemoryDeleter {
  void operator()(void* cvode_mem) const { CVodeFree(&cvode_mem); }
};
using ContextPtr = std::unique_ptr<std::remove_pointer_t<SUNContext>, ContextDeleter>;
using VectorPtr = std::unique_ptr<std::remove_pointer_t<N_Vector>, VectorDeleter>;
using MatrixPtr = std::unique_ptr<std::remove_pointer_t<SUNMatrix>, MatrixDeleter>;
using LinearSolverPtr = std::unique_ptr<std::remove_pointer_t<SUNLinearSolver>, LinearSolverDeleter>;
using NonlinearSolverPtr =
    std::unique_ptr<std::remove_pointer_t<SUNNonlinearSolver>, NonlinearSolverDeleter>;
using CvodeMemoryPtr = std::unique_ptr<void, CvodeMemoryDeleter>;

// CVodeGetReturnFlagName / CVodeGetLinReturnFlagName return a malloc'ed string.
std::string take_flag_name(char* name) {
  std::string result = name != nullptr ? name : "UNKNOWN";
  std::free(name);
  return result;
}

// What the C callbacks see through user_data.
struct CallbackData {
  std::string_view integrator_name;
  const OdeSystem& system;
  std::size_t n;
  std::vector<double> jacobian_row_major;
  std::exception_ptr exception;  // thrown by the system inside a callback
  std::string last_message;      // from CVODE's error handler
  // t of a non-finite derivative since the last successful step (NaN: none).
  double non_finite_rhs_t = std::numeric_limits<double>::quiet_NaN();
};

std::span<const double> view(N_Vector v, std::size_t n) { return {N_VGetArrayPointer(v), n}; }
std::span<double> view_mut(N_Vector v, std::size_t n) { return {N_VGetArrayPointer(v), n}; }

// ---- C trampolines (CVRhsFn, CVRootFn, CVLsJacFn, CVErrHandlerFn). Exceptions must
// not cross CVODE: they are kept and rethrown after CVODE returns the failure. --------
int rhs_trampoline(realtype t, N_Vector x, N_Vector dxdt, void* user_data) {
  auto& data = *static_cast<CallbackData*>(user_data);
  try {
    data.system.rhs(t, view(x, data.n), view_mut(dxdt, data.n));
    // A non-finite derivative is a recoverable failure: CVODE retries with a smaller
    // step, and reports a failure flag if that does not help.
    const std::span<const double> f = view(dxdt, data.n);
    if (!std::all_of(f.begin(), f.end(), [](double v) { return std::isfinite(v); })) {
      data.non_finite_rhs_t = t;
      return 1;
    }
    return 0;
  } catch (...) {
    data.exception = std::current_exception();
    return -1;  // unrecoverable
  }
}

int root_trampoline(realtype t, N_Vector x, realtype* g, void* user_data) {
  auto& data = *static_cast<CallbackData*>(user_data);
  try {
    const std::span<double> values(g, data.system.root_count());
    data.system.roots(t, view(x, data.n), values);
    // CVODE's root search would take a NaN for "no sign change" and carry on.
    const auto bad = std::find_if(values.begin(), values.end(), [](double v) { return !std::isfinite(v); });
    if (bad != values.end()) {
      std::ostringstream what;
      what.precision(17);
      what << "root function g[" << (bad - values.begin()) << "] = " << *bad;
      throw non_finite(data.integrator_name, what.str(), t, t);
    }
    return 0;
  } catch (...) {
    data.exception = std::current_exception();
    return -1;
  }
}

int jacobian_trampoline(realtype t, N_Vector x, N_Vector /*fx*/, SUNMatrix jac,
                                   void* user_data, N_Vector, N_Vector, N_Vector) {
  auto& data = *static_cast<CallbackData*>(user_data);
  try {
    data.system.jacobian(t, view(x, data.n), data.jacobian_row_major);
    for (std::size_t j = 0; j < data.n; ++j) {
      realtype* column = SUNDenseMatrix_Column(jac, static_cast<sunindextype>(j));
      for (std::size_t i = 0; i < data.n; ++i) column[i] = data.jacobian_row_major[i * data.n + j];
    }
    return 0;
  } catch (...) {
    data.exception = std::current_exception();
    return -1;
  }
}

void error_handler(int /*error_code*/, const char* module, const char* function,
                              char* message, void* user_data) {
  auto& data = *static_cast<CallbackData*>(user_data);
  data.last_message = std::string(module) + "::" + function + ": " + message;
}

// One CVODE run; members are destroyed in reverse order (cvode_mem first, context last).
class CvodeRun {
 public:
  CvodeRun(std::string_view name, CallbackData& data) : name_(name), data_(data) {
    SUNContext context = nullptr;
    if (SUNContext_Create(nullptr, &context) != 0) fail_allocation("SUNContext_Create");
    context_.reset(context);
  }

  SUNContext context() const { return context_.get(); }
  void* mem() const { return cvode_mem_.get(); }

  N_Vector make_vector(std::span<const double> values) {
    VectorPtr v(N_VNew_Serial(static_cast<sunindextype>(values.size()), context()));
    if (!v) fail_allocation("N_VNew_Serial");
    std::copy(values.begin(), values.end(), N_VGetArrayPointer(v.get()));
    cvode_kernels::use_fast_vector_operations(v.get());  // and so every clone CVODE makes of it
    vectors_.push_back(std::move(v));
    return vectors_.back().get();
  }

  void create(int method) {
    cvode_mem_.reset(CVodeCreate(method, context()));
    if (!cvode_mem_) fail_allocation("CVodeCreate");
    check(CVodeSetErrHandlerFn(mem(), error_handler, &data_), "CVodeSetErrHandlerFn");
  }

  void attach_dense_newton(N_Vector y, bool analytic_jacobian) {
    const auto n = static_cast<sunindextype>(data_.n);
    matrix_.reset(SUNDenseMatrix(n, n, context()));
    if (!matrix_) fail_allocation("SUNDenseMatrix");
    cvode_kernels::use_fast_matrix_operations(matrix_.get());
    linear_solver_.reset(cvode_kernels::make_dense_lu_solver(context(), n));
    if (!linear_solver_) fail_allocation("dense LU solver");
    check_ls(CVodeSetLinearSolver(mem(), linear_solver_.get(), matrix_.get()),
             "CVodeSetLinearSolver");
    if (analytic_jacobian) {
      data_.jacobian_row_major.resize(data_.n * data_.n);
      check_ls(CVodeSetJacFn(mem(), jacobian_trampoline), "CVodeSetJacFn");
    }
    attach_nonlinear_solver(SUNNonlinSol_Newton(y, context()), "SUNNonlinSol_Newton");
  }

  void attach_fixed_point(N_Vector y) {
    attach_nonlinear_solver(SUNNonlinSol_FixedPoint(y, 0, context()), "SUNNonlinSol_FixedPoint");
  }

  // Any flag < 0 is a failure: IntegrationError with the flag name, t and CVODE's message;
  // NON_FINITE when the right-hand side was non-finite since the last step and CVODE
  // gave up on it.
  void check(int flag, std::string_view call) const {
    if (flag >= 0) return;
    const bool rhs_flag = flag == CV_RHSFUNC_FAIL || flag == CV_FIRST_RHSFUNC_ERR || flag == CV_REPTD_RHSFUNC_ERR ||
                          flag == CV_UNREC_RHSFUNC_ERR || flag == CV_CONV_FAILURE || flag == CV_ERR_FAILURE;
    if (rhs_flag && !std::isnan(data_.non_finite_rhs_t) && !data_.exception) {
      double t_reached = data_.non_finite_rhs_t;
      CVodeGetCurrentTime(mem(), &t_reached);
      const std::string flag_name = take_flag_name(CVodeGetReturnFlagName(flag));
      throw non_finite(name_, "right-hand side", data_.non_finite_rhs_t, t_reached,
                       " (CVODE retried with smaller steps and returned " + flag_name + ")");
    }
    fail(take_flag_name(CVodeGetReturnFlagName(flag)), call);
  }
  void check_ls(int flag, std::string_view call) const {
    if (flag < 0) fail(take_flag_name(CVodeGetLinReturnFlagName(flag)), call);
  }

  // CVODE's counters (docs/model.md §8). The getters fail only without cvode_mem or a linear
  // solver; after an integration failure (strict = false) a failing getter must not
  // replace the error being reported, and leaves its counter at 0.
  IntegratorStats statistics(bool bdf, bool with_roots, bool strict) const {
    const auto get = [&](int flag, std::string_view call) {
      if (strict) check(flag, call);
    };
    const auto get_ls = [&](int flag, std::string_view call) {
      if (strict) check_ls(flag, call);
    };
    IntegratorStats stats;
    get(CVodeGetNumSteps(mem(), &stats.steps), "CVodeGetNumSteps");
    get(CVodeGetNumErrTestFails(mem(), &stats.rejected_steps), "CVodeGetNumErrTestFails");
    get(CVodeGetNumRhsEvals(mem(), &stats.rhs_evals), "CVodeGetNumRhsEvals");
    if (bdf) {
      long difference_quotient_rhs_evals = 0;
      get_ls(CVodeGetNumLinRhsEvals(mem(), &difference_quotient_rhs_evals),
             "CVodeGetNumLinRhsEvals");
      stats.rhs_evals += difference_quotient_rhs_evals;
      get_ls(CVodeGetNumJacEvals(mem(), &stats.jacobian_evals), "CVodeGetNumJacEvals");
    }
    get(CVodeGetNumNonlinSolvIters(mem(), &stats.nonlinear_iterations),
        "CVodeGetNumNonlinSolvIters");
    get(CVodeGetNumNonlinSolvConvFails(mem(), &stats.nonlinear_convergence_failures),
        "CVodeGetNumNonlinSolvConvFails");
    if (with_roots) get(CVodeGetNumGEvals(mem(), &stats.root_evals), "CVodeGetNumGEvals");
    return stats;
  }

  [[noreturn]] void fail(const std::string& flag_name, std::string_view call) const {
    if (data_.exception) std::rethrow_exception(data_.exception);
    double t_reached = std::numeric_limits<double>::quiet_NaN();
    if (mem() != nullptr) CVodeGetCurrentTime(mem(), &t_reached);
    std::ostringstream message;
    message.precision(17);
    message << name_ << ": " << call << " returned " << flag_name << " at t = " << t_reached;
    if (!data_.last_message.empty()) message << " (" << data_.last_message << ")";
    throw IntegrationError(RunStatus::Code::kSolverFailure, message.str(), t_reached, flag_name);
  }

 private:
  void attach_nonlinear_solver(SUNNonlinearSolver nls, std::string_view what) {
    nonlinear_solver_.reset(nls);
    if (!nonlinear_solver_) fail_allocation(what);
    check(CVodeSetNonlinearSolver(mem(), nonlinear_solver_.get()), "CVodeSetNonlinearSolver");
  }

  [[noreturn]] void fail_allocation(std::string_view what) const {
    throw IntegrationError(RunStatus::Code::kSolverFailure, std::string(name_) + ": " + std::string(what) + " failed",
                           0.0, "CV_MEM_FAIL");
  }

  std::string_view name_;
  CallbackData& data_;
  ContextPtr context_;
  std::vector<VectorPtr> vectors_;
  MatrixPtr matrix_;
  LinearSolverPtr linear_solver_;
  NonlinearSolverPtr nonlinear_solver_;
  CvodeMemoryPtr cvode_mem_;
};

// The stepping session: one CVODE instance, re-initialised (CVodeReInit) at every reset.
class CvodeSession final : public IntegratorSession {
 public:
  CvodeSession(CvodeIntegrator::Method method, const OdeSystem& system, const IntegratorOptions& options, double t0,
               std::span<const double> x0);

 private:
  Advance::Outcome do_advance(double t_boundary) override;
  void do_reset(double t, std::span<const double> x, Restart restart) override;
  IntegratorStats do_stats() const override;
  // After a root CVODE stands at the end of the step it found the root in
  // (CVodeSetStopTime refuses a stop before it).
  double committed_to() const override { return after_root_ ? std::max(t(), t_step_end_) : t(); }

  // x(s) on the last step, from CVODE's Nordsieck history (CVodeGetDky).
  struct Interpolant {
    CvodeSession* session;
    void operator()(double s, std::span<double> out) const {
      CvodeSession& c = *session;
      c.run_.check(CVodeGetDky(c.run_.mem(), s, 0, c.y_sample_), "CVodeGetDky");
      const double* v = N_VGetArrayPointer(c.y_sample_);
      std::copy(v, v + c.n_, out.begin());
    }
  };

  bool bdf_;
  std::size_t n_;
  CallbackData data_;
  CvodeRun run_;
  N_Vector y_ = nullptr;
  N_Vector y_sample_ = nullptr;
  bool with_roots_;
  double tout_ = 0.0;          // the tout of every CV_ONE_STEP call since the last (re)init
  bool first_call_ = true;     // no CVode call since the last (re)init
  double tstop_ = std::numeric_limits<double>::quiet_NaN();
  double t_previous_ = 0.0;    // s: where the last step (or its part) ended
  // A root was returned inside a step that ends at t_step_end_ (the next call returns its rest).
  bool after_root_ = false;
  double t_step_end_ = 0.0;
  IntegratorStats before_reset_;  // of the segments before the last reset
  Interpolant interpolant_{this};
};

CvodeSession::CvodeSession(CvodeIntegrator::Method method, const OdeSystem& system, const IntegratorOptions& opts,
                           double t0, std::span<const double> x0)
    : IntegratorSession(method == CvodeIntegrator::Method::kBdf ? "cvode_bdf" : "cvode_adams", system, opts, t0, x0),
      bdf_(method == CvodeIntegrator::Method::kBdf),
      n_(x0.size()),
      data_{name(), system, n_, {}, nullptr, {}},
      run_(name(), data_),
      with_roots_(system.root_count() > 0),
      t_previous_(t0) {
  const std::size_t root_count = system.root_count();
  std::vector<int> directions = system.root_directions();
  if (directions.size() != root_count) {
    throw std::invalid_argument("OdeSystem::root_directions() has " +
                                std::to_string(directions.size()) + " entries, root_count() is " +
                                std::to_string(root_count));
  }
  y_ = run_.make_vector(x0);
  y_sample_ = run_.make_vector(x0);
  run_.create(bdf_ ? CV_BDF : CV_ADAMS);
  void* mem = run_.mem();
  run_.check(CVodeInit(mem, rhs_trampoline, t0, y_), "CVodeInit");
  run_.check(CVodeSetUserData(mem, &data_), "CVodeSetUserData");
  if (opts.atol_vector.empty()) {
    run_.check(CVodeSStolerances(mem, opts.rtol, opts.atol), "CVodeSStolerances");
  } else {
    N_Vector atol = run_.make_vector(opts.atol_vector);  // CVODE keeps a copy
    run_.check(CVodeSVtolerances(mem, opts.rtol, atol), "CVodeSVtolerances");
  }
  if (bdf_) {
    run_.attach_dense_newton(y_, system.has_jacobian());
  } else {
    run_.attach_fixed_point(y_);
  }
  // The step budget is the session's (StepLimits), checked before every CV_ONE_STEP call.
  run_.check(CVodeSetMaxNumSteps(mem, std::numeric_limits<long>::max()), "CVodeSetMaxNumSteps");
  if (opts.h_initial > 0.0) run_.check(CVodeSetInitStep(mem, opts.h_initial), "CVodeSetInitStep");
  if (opts.h_max > 0.0) run_.check(CVodeSetMaxStep(mem, opts.h_max), "CVodeSetMaxStep");
  if (root_count > 0) {
    run_.check(CVodeRootInit(mem, static_cast<int>(root_count), root_trampoline), "CVodeRootInit");
    run_.check(CVodeSetRootDirection(mem, directions.data()), "CVodeSetRootDirection");
    run_.check(CVodeSetNoInactiveRootWarn(mem), "CVodeSetNoInactiveRootWarn");
  }
}

IntegratorStats CvodeSession::do_stats() const {
  IntegratorStats stats = before_reset_;
  if (!first_call_) {
    // After a failure a failing getter must not replace the error being reported: the
    // getters fail only without cvode_mem or a linear solver, and leave their counter at 0.
    IntegratorStats current = run_.statistics(bdf_, with_roots_, /*strict=*/false);
    current.events = 0;
    stats += current;
  }
  return stats;
}

void CvodeSession::do_reset(double t, std::span<const double> x, Restart /*restart: order 1, estimated*/) {
  // CVodeReInit sets CVODE's counters to 0, and the linear solver's at the first step
  // after it: the statistics so far are kept here (and only if a step was tried since
  // the last (re)init, before which the linear solver's counters are still the old ones).
  const long events = before_reset_.events;
  before_reset_ = do_stats();
  before_reset_.events = events;
  std::copy(x.begin(), x.end(), N_VGetArrayPointer(y_));
  run_.check(CVodeReInit(run_.mem(), t, y_), "CVodeReInit");
  first_call_ = true;
  tstop_ = std::numeric_limits<double>::quiet_NaN();  // set again by the next advance
  t_previous_ = t;
  after_root_ = false;
  data_.exception = nullptr;
  data_.last_message.clear();
  data_.non_finite_rhs_t = std::numeric_limits<double>::quiet_NaN();
}

Advance::Outcome CvodeSession::do_advance(double t_end) {
  const IntegratorOptions& opts = options();
  void* mem = run_.mem();
  const StepInterpolant x_of_t(interpolant_);
  const std::span<const double> x = view(y_, n_);
  if (after_root_) {
    // The step that held the root: a root at its very end is the step's end; otherwise
    // the next call returns its rest.
    after_root_ = false;
    if (t_step_end_ == t_previous_) report({t_previous_, t_previous_, x, true, &x_of_t});
  }
  if (t_previous_ >= t_end) {
    stand_at(t_previous_, x);
    return Advance::Outcome::kReached;
  }
  if (!(tstop_ == t_end)) {
    run_.check(CVodeSetStopTime(mem, t_end), "CVodeSetStopTime");
    tstop_ = t_end;
  }
  if (first_call_) {
    // In CV_ONE_STEP mode CVODE reads tout on the first call only, as the scale of its
    // initial-step estimate (cvHin bounds h0 by |tout - t0| / 10 and from below by
    // 100 uround |tout|); a CV_NORMAL loop would pass its first output time there.
    tout_ = opts.initial_time_scale > 0.0 ? std::min(t() + opts.initial_time_scale, t_end) : t_end;
  }
  for (;;) {
    long steps_now = 0;
    if (!first_call_) run_.check(CVodeGetNumSteps(mem, &steps_now), "CVodeGetNumSteps");
    if (limits().any()) {
      double t_reached = t_previous_;
      if (!first_call_) CVodeGetCurrentTime(mem, &t_reached);
      check_limits(before_reset_.steps + steps_now, t_reached, t_end);
    }
    realtype t_ret = t_previous_;
    const int flag = CVode(mem, tout_, y_, &t_ret, CV_ONE_STEP);
    first_call_ = false;
    // CVODE may recover from a failed callback by cutting the step; a thrown exception
    // is final all the same.
    if (data_.exception) std::rethrow_exception(data_.exception);
    run_.check(flag, "CVode");
    if (flag == CV_SUCCESS && !(t_ret > t_previous_)) {
      // Cutting the step to round-off did not get past a non-finite derivative.
      if (!std::isnan(data_.non_finite_rhs_t))
        throw non_finite(name(), "right-hand side", data_.non_finite_rhs_t, t_ret,
                         " (CVODE cut its step to round-off without getting past it)");
      // The step no longer changes t (CVODE warns "t + h = t" and carries on).
      std::ostringstream message;
      message.precision(17);
      message << name() << ": STEP_SIZE_UNDERFLOW: no progress at t = " << t_ret;
      if (!data_.last_message.empty()) message << " (" << data_.last_message << ")";
      throw IntegrationError(RunStatus::Code::kStepUnderflow, message.str(), t_ret, "STEP_SIZE_UNDERFLOW");
    }
    data_.non_finite_rhs_t = std::numeric_limits<double>::quiet_NaN();  // recovered, if it happened
    if (!std::all_of(x.begin(), x.end(), [](double v) { return std::isfinite(v); }))
      throw non_finite(name(), "state", t_ret, t_ret);

    const double t_start = t_previous_;
    t_previous_ = t_ret;
    if (flag == CV_ROOT_RETURN) {
      run_.check(CVodeGetRootInfo(mem, roots_found().data()), "CVodeGetRootInfo");
      ++before_reset_.events;
      run_.check(CVodeGetCurrentTime(mem, &t_step_end_), "CVodeGetCurrentTime");
      after_root_ = true;
      report({t_start, t_ret, x, false, &x_of_t});
      stand_at(t_ret, x);
      return Advance::Outcome::kRoot;
    }
    report({t_start, t_ret, x, true, &x_of_t});
    if (flag == CV_TSTOP_RETURN || t_ret >= t_end) {
      stand_at(t_ret, x);
      return Advance::Outcome::kReached;
    }
  }
}

}  // namespace

CvodeIntegrator::CvodeIntegrator(Method method, const IntegratorOptions& options)
    : Integrator(options), method_(method) {}

std::string_view CvodeIntegrator::name() const {
  return method_ == Method::kBdf ? "cvode_bdf" : "cvode_adams";
}

std::unique_ptr<IntegratorSession> CvodeIntegrator::make_session(const OdeSystem& system, double t0,
                                                                 std::span<const double> x0) const {
  return std::make_unique<CvodeSession>(method_, system, options(), t0, x0);
}

}  // namespace quadsim
