#pragma once
// One-step explicit Runge-Kutta integrators, in fixed-size buffers (no allocation, no
// SUNDIALS): the default integrator of the sampled loop and the fixed-step cross-check.
//
// Why one-step: the controller's output jumps at every 10 kHz sample. A multistep method
// (CVODE's BDF) must restart there and pays a new order-1 start and a Jacobian for it; a
// Runge-Kutta step carries no history, so an input jump costs it nothing.
//
// Error control of the embedded pairs (stated, so that a user can reason about it): every step
// estimates its local error e = h * sum_i (b_i - bhat_i) k_i from the embedded lower-order
// solution, and is accepted when
//     sqrt( mean_i ( e_i / (rtol * max(|x_i|, |x_new,i|) + rtol * scale_i) )^2 ) <= 1,
// with the same per-state scales as CVODE's absolute tolerances (SolverOptions). A rejected
// step is retried smaller; the next step grows by the usual factor 0.9 * err^(-1/(q+1)) within
// [0.2, 5] (q is the order of the embedded solution: the error estimate is of order q + 1).
// Integration is in local extrapolation mode: the higher-order solution is kept.
#include <array>

#include "suspftc/integrate/integrator.hpp"

namespace suspftc {

// An explicit Runge-Kutta pair with at most 7 stages: c, the lower-triangular a, the weights b
// of the propagated solution and bhat of the embedded one. fsal: the last stage is evaluated at
// the new state (a's last row equals b), so it is the next step's first stage.
struct ButcherTableau {
  static constexpr int kMaxStages = 7;
  const char* name;
  int stages;
  int order;           // of the propagated solution
  int embedded_order;  // of the error estimator's solution (0: no error estimate)
  bool fsal;
  std::array<double, kMaxStages> c;
  std::array<std::array<double, kMaxStages>, kMaxStages> a;
  std::array<double, kMaxStages> b;
  std::array<double, kMaxStages> bhat;
};

const ButcherTableau& dormand_prince_54();    // Dormand & Prince (1980), 7 stages, FSAL
const ButcherTableau& bogacki_shampine_32();  // Bogacki & Shampine (1989), 4 stages, FSAL
const ButcherTableau& classic_rk4();          // Kutta (1901), no error estimate

class ExplicitRkIntegrator final : public Integrator {
 public:
  // Adaptive (the tableau has an embedded pair): error control as above with the options'
  // relative_tolerance and scales, at most max_steps_per_sample steps per advance_to.
  // Fixed step (classic_rk4): the options' rk4_step_s, shortened so that every sample span is
  // an integer number of equal steps.
  ExplicitRkIntegrator(const OdeRhs& rhs, const SolverOptions& options,
                       const ButcherTableau& tableau);

  // A new initial value: t0, x0 (after an input jump: the first stage is evaluated anew). The
  // step size that the error control last chose is kept; it is a good guess, since only the
  // held input changed.
  void reset(double t0_s, const State& x0) override;
  // An FSAL pair keeps its last stage, f(t0, x0) under the previous command, and refreshes
  // its servo rows, when that stage was evaluated at exactly (t0, x0) (the last step landed
  // on the sample's end to the bit, as it does whenever t_end - t is exact). A sample costs
  // one right-hand side less; otherwise it is reset().
  void servo_jumped(double t0_s, const State& x0) override;
  AdvanceResult advance_to(double t_end_s, State& x) override;
  IntegratorStats stats() const override { return stats_; }
  const State* derivative_at(double t_s, const State& x) const override;

 private:
  // One attempted step of size h from (t_, x_) into x_new; returns the error norm (0 for a
  // fixed-step tableau), or a negative value when a derivative could not be evaluated.
  double attempt(double h, State& x_new);
  double attempt_bs32(double h, State& x_new);  // the same for bs32, each stage in one pass
  // The error test's norm of the estimate err of a step from x_ to x_new (the header's).
  double error_norm(const State& err, const State& x_new) const;
  bool adaptive() const { return tableau_.embedded_order > 0; }

  const OdeRhs& rhs_;
  const ButcherTableau& tableau_;
  SolverOptions options_;
  State abs_tol_;  // rtol * scale of each state
  double t_s_ = 0.0;
  State x_ = State::Zero();
  std::array<State, ButcherTableau::kMaxStages> k_{};
  bool first_stage_valid_ = false;   // k_[0] = f(k0_t_s_, x_) is known (FSAL or a rejected step)
  double k0_t_s_ = 0.0;              // where k_[0] was evaluated: t_, or the last stage's t_ + h
  double last_stage_t_s_ = 0.0;      // the time of the last stage attempt() evaluated
  double h_next_s_ = 0.0;            // the error control's next step; 0: none chosen yet
  double err_for_max_growth_ = 0.0;  // an error norm below this grows the step by the cap, 5
  IntegratorStats stats_;
  bool bs32_ = false;  // the tableau is bogacki_shampine_32(): attempt_bs32
};

}  // namespace suspftc
