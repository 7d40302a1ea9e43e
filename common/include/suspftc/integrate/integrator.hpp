#pragma once
// The integrator seam: the sampled loop advances the plant through this interface and does
// not know which numerical method sits behind it: an embedded explicit Runge-Kutta pair (the
// default, solvers/explicit_rk.hpp), CVODE (the tight reference) or a fixed-step RK4. The seam
// and the solver options are plain C++ (a scenario holds the options); the methods behind it,
// and make_integrator that picks one, are the solvers module's (solvers/make_integrator.hpp).
#include <array>
#include <cstdint>

#include "suspftc/model/state.hpp"

namespace suspftc {

// The continuous-time system between two sample instants (inputs held). Implementations
// must not throw: they return false when the derivative cannot be evaluated (non-finite).
class OdeRhs {
 public:
  virtual ~OdeRhs() = default;
  virtual bool evaluate(double t_s, const State& x, State& xdot) const noexcept = 0;
  // After a jump of the held servo command at (t, x), nothing else of the input changed:
  // rewrite, in xdot = f(t, x) as evaluated under the previous command, the rows that the
  // command enters, so that xdot is f(t, x) under the new one, to the bit. Returns false when
  // this system cannot (the integrator then evaluates f afresh), or when a row is not finite.
  virtual bool refresh_servo_rows(double /*t_s*/, const State& /*x*/,
                                  State& /*xdot*/) const noexcept {
    return false;
  }
  // Switching functions g(t, x): where one crosses zero, f has a kink (a unilateral tyre's
  // contact opening or closing; f stays continuous). num_switches() is how many (0: none).
  // An integrator with root finding (CVODE) stops at each crossing and restarts there, so that
  // its multistep history never straddles the kink; the one-step pairs need none (their error
  // test sees the kink and shortens the step across it).
  virtual int num_switches() const noexcept { return 0; }
  virtual bool switches(double /*t_s*/, const State& /*x*/, double* /*g*/) const noexcept {
    return false;
  }
};

struct IntegratorStats {
  std::int64_t steps = 0;
  std::int64_t rhs_evals = 0;
  std::int64_t jacobian_evals = 0;
  std::int64_t error_test_failures = 0;
  std::int64_t nonlinear_failures = 0;
  std::int64_t restarts = 0;
  // Of the restarts, those after a servo-command jump that kept f(t0, x0) and refreshed its
  // servo rows: each is one right-hand side less in rhs_evals.
  std::int64_t servo_refreshes = 0;
  std::int64_t switch_events = 0;  // crossings of a switching function the solver stopped at
};

struct AdvanceResult {
  bool ok = true;
  int code = 0;                     // solver's own return code (0 on success)
  std::array<char, 256> message{};  // what went wrong, NUL-terminated; empty on success
};

enum class IntegratorKind {
  kBs32,    // Bogacki-Shampine 3(2), adaptive, one-step (the default: docs/performance.md)
  kDopri5,  // Dormand-Prince 5(4), adaptive, one-step
  kCvode,   // CVODE BDF/Newton/dense: the tight reference (restarts at every input jump)
  kRk4,     // classic RK4 at the fixed step rk4_step_s: a cross-check without error control
};

struct SolverOptions {
  IntegratorKind kind = IntegratorKind::kBs32;
  // The relative tolerance of every adaptive method (dopri5, bs32: the local error test of
  // explicit_rk.hpp; cvode: CVODE's own). solver.kind: cvode at 1e-10 is the tight reference.
  double relative_tolerance = 1e-6;
  // Absolute tolerance of each state = relative_tolerance * its nominal scale. The scales
  // respect what each state is: pressures ~1e6 Pa, spools ~1e-4 m, positions ~1e-2 m.
  double position_scale_m = 1e-2;
  double velocity_scale_m_s = 1e-1;
  double pressure_scale_pa = 1e6;
  double spool_scale_m = 1e-4;
  double angle_scale_rad = 1e-2;
  double rate_scale_rad_s = 1e-1;
  long max_steps_per_sample = 100000;  // any adaptive method: more is a solver failure
  // CVODE's first step after each restart, as a fraction of the segment; 0 lets CVODE guess.
  double initial_step_fraction = 0.5;
  double rk4_step_s = 1e-5;  // fixed step of the RK4 cross-check integrator
};

void validate(const SolverOptions& options);  // throws std::invalid_argument naming the field

// The absolute tolerance of each state: relative_tolerance * its scale.
State absolute_tolerances(const SolverOptions& options);

class Integrator {
 public:
  virtual ~Integrator() = default;
  // (Re)start from (t0, x0). Called at t = 0 and after every jump of the held input (a jump of
  // the servo command alone: servo_jumped), so that multistep history never straddles a
  // discontinuity of the held input.
  virtual void reset(double t0_s, const State& x0) = 0;
  // The same restart when only the held servo command jumped at (t0, x0): a method that kept
  // f(t0, x0) (an FSAL pair) may refresh its servo rows instead of evaluating it again
  // (OdeRhs::refresh_servo_rows). The result is the same, to the bit.
  virtual void servo_jumped(double t0_s, const State& x0) { reset(t0_s, x0); }
  // Integrate from the current time to exactly t_end_s, writing the state there into x.
  virtual AdvanceResult advance_to(double t_end_s, State& x) = 0;
  virtual IntegratorStats stats() const = 0;
  // f(t, x) as the method last evaluated it (under the input then held, or refreshed since by
  // servo_jumped), when it kept it and it was evaluated at exactly (t, x): an FSAL pair's last
  // stage. nullptr otherwise (CVODE, RK4, or any other time or state).
  virtual const State* derivative_at(double /*t_s*/, const State& /*x*/) const { return nullptr; }
};

}  // namespace suspftc
