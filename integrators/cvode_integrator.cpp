#include "integrators/cvode_integrator.hpp"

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

#include "integrators/cvode_kernels.hpp"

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

}  // namespace

CvodeIntegrator::CvodeIntegrator(Method method, const IntegratorOptions& options)
    : Integrator(options), method_(method) {}

std::string_view CvodeIntegrator::name() const {
  return method_ == Method::kBdf ? "cvode_bdf" : "cvode_adams";
}

void CvodeIntegrator::do_integrate(const OdeSystem& system, double t0, std::span<const double> x0, double t_end,
                       std::span<const double> output_times, IntegrationResult& result) const {
  const IntegratorOptions& opts = options();
  const std::size_t n = x0.size();
  const std::size_t root_count = system.root_count();
  std::vector<int> directions = system.root_directions();
  if (directions.size() != root_count) {
    throw std::invalid_argument("OdeSystem::root_directions() has " +
                                std::to_string(directions.size()) + " entries, root_count() is " +
                                std::to_string(root_count));
  }

  CallbackData data{name(), system, n, {}, nullptr, {}};
  CvodeRun run(name(), data);
  N_Vector y = run.make_vector(x0);
  N_Vector y_sample = run.make_vector(x0);

  run.create(method_ == Method::kBdf ? CV_BDF : CV_ADAMS);
  void* mem = run.mem();
  run.check(CVodeInit(mem, rhs_trampoline, t0, y), "CVodeInit");
  run.check(CVodeSetUserData(mem, &data), "CVodeSetUserData");
  if (opts.atol_vector.empty()) {
    run.check(CVodeSStolerances(mem, opts.rtol, opts.atol), "CVodeSStolerances");
  } else {
    N_Vector atol = run.make_vector(opts.atol_vector);  // CVODE keeps a copy
    run.check(CVodeSVtolerances(mem, opts.rtol, atol), "CVodeSVtolerances");
  }
  if (method_ == Method::kBdf) {
    run.attach_dense_newton(y, system.has_jacobian());
  } else {
    run.attach_fixed_point(y);
  }
  // The step budget is enforced below, one CV_ONE_STEP call per step.
  run.check(CVodeSetMaxNumSteps(mem, std::numeric_limits<long>::max()), "CVodeSetMaxNumSteps");
  run.check(CVodeSetStopTime(mem, t_end), "CVodeSetStopTime");
  if (opts.h_initial > 0.0) run.check(CVodeSetInitStep(mem, opts.h_initial), "CVodeSetInitStep");
  if (opts.h_max > 0.0) run.check(CVodeSetMaxStep(mem, opts.h_max), "CVodeSetMaxStep");
  if (root_count > 0) {
    run.check(CVodeRootInit(mem, static_cast<int>(root_count), root_trampoline), "CVodeRootInit");
    run.check(CVodeSetRootDirection(mem, directions.data()), "CVodeSetRootDirection");
    run.check(CVodeSetNoInactiveRootWarn(mem), "CVodeSetNoInactiveRootWarn");
  }

  result.output.dim = n;
  result.steps.dim = n;
  result.roots_found.assign(root_count, 0);
  std::size_t next_output = 0;
  while (next_output < output_times.size() && output_times[next_output] <= t0) {
    result.output.push(output_times[next_output++], x0);
  }
  if (opts.record_steps) result.steps.push(t0, x0);

  // In CV_ONE_STEP mode CVODE reads tout on the first call only, as the scale of its
  // initial-step estimate (cvHin bounds h0 by |tout - t0| / 10 and from below by
  // 100 uround |tout|); a CV_NORMAL loop would pass its first output time there.
  const double tout = opts.initial_time_scale > 0.0 ? std::min(t0 + opts.initial_time_scale, t_end)
                                                    : t_end;

  const bool bdf = method_ == Method::kBdf;
  try {
    long steps = 0;
    double t_previous = t0;
    for (;;) {
      if (steps >= opts.max_steps || opts.deadline) {
        double t_reached = t0;
        CVodeGetCurrentTime(mem, &t_reached);
        check_deadline(opts, name(), steps, t_reached, t_end);
        if (steps >= opts.max_steps) throw step_budget_exceeded(name(), steps, opts.max_steps, t_reached, t_end);
      }
      realtype t_ret = t0;
      const int flag = CVode(mem, tout, y, &t_ret, CV_ONE_STEP);
      // CVODE may recover from a failed callback by cutting the step; a thrown exception
      // is final all the same.
      if (data.exception) std::rethrow_exception(data.exception);
      run.check(flag, "CVode");
      run.check(CVodeGetNumSteps(mem, &steps), "CVodeGetNumSteps");
      if (flag == CV_SUCCESS && !(t_ret > t_previous)) {
        // Cutting the step to round-off did not get past a non-finite derivative.
        if (!std::isnan(data.non_finite_rhs_t))
          throw non_finite(name(), "right-hand side", data.non_finite_rhs_t, t_ret,
                           " (CVODE cut its step to round-off without getting past it)");
        // The step no longer changes t (CVODE warns "t + h = t" and carries on).
        std::ostringstream message;
        message.precision(17);
        message << name() << ": STEP_SIZE_UNDERFLOW: no progress at t = " << t_ret;
        if (!data.last_message.empty()) message << " (" << data.last_message << ")";
        throw IntegrationError(RunStatus::Code::kStepUnderflow, message.str(), t_ret, "STEP_SIZE_UNDERFLOW");
      }
      t_previous = t_ret;
      data.non_finite_rhs_t = std::numeric_limits<double>::quiet_NaN();  // recovered, if it happened

      const std::span<const double> x = view(y, n);
      if (!std::all_of(x.begin(), x.end(), [](double v) { return std::isfinite(v); }))
        throw non_finite(name(), "state", t_ret, t_ret);
      // Outputs inside the last step, from CVODE's Nordsieck interpolant.
      while (next_output < output_times.size() && output_times[next_output] <= t_ret) {
        const double t_out = output_times[next_output++];
        if (t_out == t_ret) {
          result.output.push(t_out, x);
        } else {
          run.check(CVodeGetDky(mem, t_out, 0, y_sample), "CVodeGetDky");
          result.output.push(t_out, view(y_sample, n));
        }
      }

      const bool at_end = flag == CV_TSTOP_RETURN || t_ret >= t_end;
      if (flag == CV_ROOT_RETURN) {
        RootEvent event{t_ret, std::vector<int>(root_count, 0)};
        run.check(CVodeGetRootInfo(mem, event.roots_found.data()), "CVodeGetRootInfo");
        result.root_events.push_back(std::move(event));
        if (opts.stop_at_roots) {
          if (opts.record_steps) result.steps.push(t_ret, x);  // the stop state
          result.roots_found = result.root_events.back().roots_found;
          result.stop = StopReason::kRoot;
          result.t_stop = t_ret;
          result.x_stop.assign(x.begin(), x.end());
          break;
        }
        // The next CVode call returns the rest of the same step (CVODE goes on from its
        // own history, as cvRoberts_dns does after CV_ROOT_RETURN); a root at the very
        // end of the step is the step's end.
        double t_step_end = t_ret;
        run.check(CVodeGetCurrentTime(mem, &t_step_end), "CVodeGetCurrentTime");
        if (opts.record_steps && t_step_end == t_ret) result.steps.push(t_ret, x);
        if (!at_end) continue;
      } else {
        if (opts.record_steps) result.steps.push(t_ret, x);
        if (!at_end) continue;
      }
      result.stop = StopReason::kReachedEnd;
      result.t_stop = t_ret;
      result.x_stop.assign(x.begin(), x.end());
      break;
    }
  } catch (IntegrationError& error) {
    // Whatever failed (a flag, a callback, the budget), the run so far goes with it.
    IntegratorStats stats = run.statistics(bdf, root_count > 0, /*strict=*/false);
    stats.events = static_cast<long>(result.root_events.size());
    error.set_partial(std::move(result.output), std::move(result.steps), stats);
    throw;
  }
  result.stats = run.statistics(bdf, root_count > 0, /*strict=*/true);
  result.stats.events = static_cast<long>(result.root_events.size());
}

}  // namespace quadsim
