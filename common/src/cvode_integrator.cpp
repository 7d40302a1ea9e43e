#include "suspftc/integrate/cvode_integrator.hpp"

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

void validate(const SolverOptions& o) {
  require_positive("solver.relative_tolerance", o.relative_tolerance);
  require_positive("solver.position_scale_m", o.position_scale_m);
  require_positive("solver.velocity_scale_m_s", o.velocity_scale_m_s);
  require_positive("solver.pressure_scale_pa", o.pressure_scale_pa);
  require_positive("solver.spool_scale_m", o.spool_scale_m);
  require_positive("solver.angle_scale_rad", o.angle_scale_rad);
  require_positive("solver.rate_scale_rad_s", o.rate_scale_rad_s);
  require_positive("solver.rk4_step_s", o.rk4_step_s);
  require_in_range("solver.initial_step_fraction", o.initial_step_fraction, 0.0, 1.0);
  require_at_least("solver.max_steps_per_sample", o.max_steps_per_sample, 1);
}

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

  double* atol = N_VGetArrayPointer(m.abstol);
  const double rtol = options.relative_tolerance;
  for (int i = 0; i < kNumCorners; ++i) {
    atol[idx::unsprung_height(i)] = rtol * options.position_scale_m;
    atol[idx::unsprung_velocity(i)] = rtol * options.velocity_scale_m_s;
    atol[idx::load_pressure(i)] = rtol * options.pressure_scale_pa;
    atol[idx::spool_position(i)] = rtol * options.spool_scale_m;
  }
  atol[idx::kHeave] = rtol * options.position_scale_m;
  atol[idx::kHeaveVelocity] = rtol * options.velocity_scale_m_s;
  atol[idx::kPitch] = atol[idx::kRoll] = rtol * options.angle_scale_rad;
  atol[idx::kPitchRate] = atol[idx::kRollRate] = rtol * options.rate_scale_rad_s;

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
  return s;
}

Rk4Integrator::Rk4Integrator(const OdeRhs& rhs, double step_s) : rhs_(rhs), step_s_(step_s) {
  require_positive("solver.rk4_step_s", step_s);
}

void Rk4Integrator::reset(double t0_s, const State& x0) {
  t_s_ = t0_s;
  x_ = x0;
  ++stats_.restarts;
}

AdvanceResult Rk4Integrator::advance_to(double t_end_s, State& x) {
  AdvanceResult result;
  // An integer number of equal substeps lands exactly on t_end.
  const double span = t_end_s - t_s_;
  const long n = std::max(1L, static_cast<long>(std::ceil(span / step_s_ - 1e-9)));
  const double h = span / static_cast<double>(n);
  State k1, k2, k3, k4, tmp;
  bool ok = true;
  for (long i = 0; i < n && ok; ++i) {
    const double t = t_s_ + static_cast<double>(i) * h;
    ok = rhs_.evaluate(t, x_, k1);
    tmp = x_ + 0.5 * h * k1;
    ok = ok && rhs_.evaluate(t + 0.5 * h, tmp, k2);
    tmp = x_ + 0.5 * h * k2;
    ok = ok && rhs_.evaluate(t + 0.5 * h, tmp, k3);
    tmp = x_ + h * k3;
    ok = ok && rhs_.evaluate(t + h, tmp, k4);
    x_ += (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    stats_.steps += 1;
    stats_.rhs_evals += 4;
  }
  if (!ok || !x_.allFinite()) {
    result.ok = false;
    result.code = -1;
    std::snprintf(result.message.data(), result.message.size(),
                  "RK4: non-finite state or derivative near t = %.9g s", t_s_);
  }
  t_s_ = t_end_s;
  x = x_;
  return result;
}

std::unique_ptr<Integrator> make_integrator(const OdeRhs& rhs, const SolverOptions& options) {
  validate(options);
  if (options.kind == IntegratorKind::kRk4)
    return std::make_unique<Rk4Integrator>(rhs, options.rk4_step_s);
  return std::make_unique<CvodeIntegrator>(rhs, options);
}

}  // namespace suspftc
