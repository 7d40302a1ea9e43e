#include "suspftc/solvers/cvode_integrator.hpp"

#include <cvode/cvode.h>
#include <fmt/format.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>

#include "suspftc/util/require.hpp"

namespace suspftc {
namespace {

void check_flag(int flag, const char* call) {
  if (flag < 0) throw std::runtime_error(fmt::format("CVODE: {} failed with code {}", call, flag));
}
template <typename T>
T* check_ptr(T* p, const char* call) {
  if (p == nullptr) throw std::runtime_error(fmt::format("CVODE: {} returned null", call));
  return p;
}

}  // namespace

struct CvodeIntegrator::Impl {
  const OdeRhs& rhs;
  SolverOptions options;
  SUNContext ctx = nullptr;
  N_Vector y = nullptr;
  N_Vector abstol = nullptr;
  SUNMatrix jac = nullptr;
  SUNLinearSolver ls = nullptr;
  void* mem = nullptr;
  bool initialised = false;
  bool fresh = false;  // reset since the last advance: the next step starts BDF order 1
  double t0 = 0.0;
  std::int64_t restarts = 0;
  std::int64_t jacobian_evals = 0;
  std::int64_t switch_events = 0;
  IntegratorStats before_restart;  // CVodeReInit zeroes CVODE's counters: keep the totals
  char last_error[200] = {0};      // filled by the error handler; no allocation in the loop

  Impl(const OdeRhs& r, const SolverOptions& o) : rhs(r), options(o) {}

  ~Impl() {
    // Reverse order of creation; every handle may still be null if construction failed.
    if (mem) CVodeFree(&mem);
    if (ls) SUNLinSolFree(ls);
    if (jac) SUNMatDestroy(jac);
    if (abstol) N_VDestroy(abstol);
    if (y) N_VDestroy(y);
    if (ctx) SUNContext_Free(&ctx);
  }

  // The C callback: never lets an exception through, returns >0 (recoverable: CVODE retries
  // with a smaller step) on a non-finite derivative.
  static int rhs_callback(realtype t, N_Vector yv, N_Vector ydot, void* user) {
    auto* self = static_cast<Impl*>(user);
    try {
      Eigen::Map<const State> x(N_VGetArrayPointer(yv));
      Eigen::Map<State> xd(N_VGetArrayPointer(ydot));
      State xs = x, xds;
      if (!self->rhs.evaluate(t, xs, xds)) return 1;
      xd = xds;
      return 0;
    } catch (...) {
      return -1;
    }
  }

  // Dense difference-quotient Jacobian into the preallocated SUNMatrix. CVODE's own
  // difference quotient clones an N_Vector on every call (a heap allocation in the step
  // loop); this one works in fixed-size Eigen buffers.
  static int jacobian_callback(realtype t, N_Vector yv, N_Vector fy, SUNMatrix jac, void* user,
                               N_Vector, N_Vector, N_Vector) {
    auto* self = static_cast<Impl*>(user);
    try {
      State x = Eigen::Map<const State>(N_VGetArrayPointer(yv));
      const Eigen::Map<const State> f0(N_VGetArrayPointer(fy));
      const double* ewt = N_VGetArrayPointer(self->abstol);
      const double srur = std::sqrt(std::numeric_limits<double>::epsilon());
      State f1;
      for (int j = 0; j < kNumStates; ++j) {
        const double xj = x[j];
        // Increment scaled by the state's own tolerance scale (as CVODE's DQ does).
        const double inc =
            std::max(srur * std::abs(xj), ewt[j] / self->options.relative_tolerance * srur);
        x[j] = xj + inc;
        if (!self->rhs.evaluate(t, x, f1)) return 1;
        x[j] = xj;
        double* col = SUNDenseMatrix_Column(jac, j);
        for (int i = 0; i < kNumStates; ++i) col[i] = (f1[i] - f0[i]) / inc;
      }
      ++self->jacobian_evals;
      return 0;
    } catch (...) {
      return -1;
    }
  }

  // The rhs's switching functions, for CVODE's root finding.
  static int root_callback(realtype t, N_Vector yv, realtype* g, void* user) {
    auto* self = static_cast<Impl*>(user);
    const State x = Eigen::Map<const State>(N_VGetArrayPointer(yv));
    return self->rhs.switches(t, x, g) ? 0 : -1;
  }

  static void error_handler(int code, const char* module, const char* function, char* msg,
                            void* user) {
    auto* self = static_cast<Impl*>(user);
    std::snprintf(self->last_error, sizeof(self->last_error), "%s %s (%d): %s", module, function,
                  code, msg);
  }
};

CvodeIntegrator::CvodeIntegrator(const OdeRhs& rhs, const SolverOptions& options)
    : impl_(std::make_unique<Impl>(rhs, options)) {
  validate(options);
  Impl& m = *impl_;
  check_flag(SUNContext_Create(nullptr, &m.ctx), "SUNContext_Create");
  m.y = check_ptr(N_VNew_Serial(kNumStates, m.ctx), "N_VNew_Serial");
  m.abstol = check_ptr(N_VNew_Serial(kNumStates, m.ctx), "N_VNew_Serial");
  N_VConst(0.0, m.y);

  Eigen::Map<State>(N_VGetArrayPointer(m.abstol)) = absolute_tolerances(options);
  const double rtol = options.relative_tolerance;

  m.mem = check_ptr(CVodeCreate(CV_BDF, m.ctx), "CVodeCreate");
  check_flag(CVodeSetErrHandlerFn(m.mem, &Impl::error_handler, &m), "CVodeSetErrHandlerFn");
  check_flag(CVodeInit(m.mem, &Impl::rhs_callback, 0.0, m.y), "CVodeInit");
  check_flag(CVodeSetUserData(m.mem, &m), "CVodeSetUserData");
  check_flag(CVodeSVtolerances(m.mem, rtol, m.abstol), "CVodeSVtolerances");
  m.jac = check_ptr(SUNDenseMatrix(kNumStates, kNumStates, m.ctx), "SUNDenseMatrix");
  m.ls = check_ptr(SUNLinSol_Dense(m.y, m.jac, m.ctx), "SUNLinSol_Dense");
  check_flag(CVodeSetLinearSolver(m.mem, m.ls, m.jac), "CVodeSetLinearSolver");
  check_flag(CVodeSetJacFn(m.mem, &Impl::jacobian_callback), "CVodeSetJacFn");
  check_flag(CVodeSetMaxNumSteps(m.mem, options.max_steps_per_sample), "CVodeSetMaxNumSteps");
  if (rhs.num_switches() > 0) {
    // Root finding on the switching functions: CVODE returns at each crossing, and advance_to
    // restarts it there (a unilateral tyre's contact change is a kink of f).
    check_flag(CVodeRootInit(m.mem, rhs.num_switches(), &Impl::root_callback), "CVodeRootInit");
    check_flag(CVodeSetNoInactiveRootWarn(m.mem), "CVodeSetNoInactiveRootWarn");
  }
  m.initialised = true;
}

CvodeIntegrator::~CvodeIntegrator() = default;

void CvodeIntegrator::reset(double t0_s, const State& x0) {
  Impl& m = *impl_;
  Eigen::Map<State>(N_VGetArrayPointer(m.y)) = x0;
  m.before_restart = stats();
  check_flag(CVodeReInit(m.mem, t0_s, m.y), "CVodeReInit");
  m.fresh = true;
  m.t0 = t0_s;
  ++m.restarts;
}

AdvanceResult CvodeIntegrator::advance_to(double t_end_s, State& x) {
  Impl& m = *impl_;
  AdvanceResult result;
  // There is no CVodeClearStopTime in 6.4: the stop time clears itself once reached, so it is
  // set again for every segment. It keeps CVODE from stepping past the next input jump.
  int flag = CVodeSetStopTime(m.mem, t_end_s);
  if (flag == CV_SUCCESS && m.fresh && m.options.initial_step_fraction > 0.0) {
    // After a restart CVODE would probe for a first step from scratch; a fraction of the
    // sample period is a good guess (the error test still shrinks it when needed).
    flag = CVodeSetInitStep(m.mem, m.options.initial_step_fraction * (t_end_s - m.t0));
  }
  m.fresh = false;
  realtype t_reached = 0.0;
  if (flag == CV_SUCCESS) flag = CVode(m.mem, t_end_s, m.y, &t_reached, CV_NORMAL);
  // A switching function crossed zero at t_reached (< t_end: CVODE located it to within its
  // root tolerance): restart the BDF history there, on the other side of the kink, and go on.
  long restarts_left = m.options.max_steps_per_sample;
  while (flag == CV_ROOT_RETURN && restarts_left-- > 0) {
    ++m.switch_events;
    m.before_restart = stats();
    flag = CVodeReInit(m.mem, t_reached, m.y);
    if (flag == CV_SUCCESS) flag = CVodeSetStopTime(m.mem, t_end_s);
    if (flag == CV_SUCCESS) flag = CVode(m.mem, t_end_s, m.y, &t_reached, CV_NORMAL);
  }
  if (flag == CV_ROOT_RETURN) flag = CV_TOO_MUCH_WORK;  // a crossing at every step: chattering
  x = Eigen::Map<const State>(N_VGetArrayPointer(m.y));
  if (flag < 0) {
    result.ok = false;
    result.code = flag;
    std::snprintf(result.message.data(), result.message.size(), "CVODE failed at t = %.9g s: %s",
                  static_cast<double>(t_reached),
                  m.last_error[0] ? m.last_error : CVodeGetReturnFlagName(flag));
  }
  return result;
}

IntegratorStats CvodeIntegrator::stats() const {
  const Impl& m = *impl_;
  IntegratorStats s = m.before_restart;
  long v = 0;
  if (CVodeGetNumSteps(m.mem, &v) == CV_SUCCESS) s.steps += v;
  if (CVodeGetNumRhsEvals(m.mem, &v) == CV_SUCCESS) s.rhs_evals += v;
  if (CVodeGetNumErrTestFails(m.mem, &v) == CV_SUCCESS) s.error_test_failures += v;
  if (CVodeGetNumNonlinSolvConvFails(m.mem, &v) == CV_SUCCESS) s.nonlinear_failures += v;
  s.restarts = m.restarts;
  s.jacobian_evals = m.jacobian_evals;
  s.switch_events = m.switch_events;
  return s;
}

}  // namespace suspftc
