#include "suspftc/solvers/explicit_rk.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "suspftc/util/require.hpp"

namespace suspftc {

const ButcherTableau& dormand_prince_54() {
  static constexpr ButcherTableau kTableau{
      "dopri5",
      7,
      5,
      4,
      true,
      {0.0, 1.0 / 5, 3.0 / 10, 4.0 / 5, 8.0 / 9, 1.0, 1.0},
      {{{},
        {1.0 / 5},
        {3.0 / 40, 9.0 / 40},
        {44.0 / 45, -56.0 / 15, 32.0 / 9},
        {19372.0 / 6561, -25360.0 / 2187, 64448.0 / 6561, -212.0 / 729},
        {9017.0 / 3168, -355.0 / 33, 46732.0 / 5247, 49.0 / 176, -5103.0 / 18656},
        {35.0 / 384, 0.0, 500.0 / 1113, 125.0 / 192, -2187.0 / 6784, 11.0 / 84}}},
      {35.0 / 384, 0.0, 500.0 / 1113, 125.0 / 192, -2187.0 / 6784, 11.0 / 84, 0.0},
      {5179.0 / 57600, 0.0, 7571.0 / 16695, 393.0 / 640, -92097.0 / 339200, 187.0 / 2100,
       1.0 / 40}};
  return kTableau;
}

const ButcherTableau& bogacki_shampine_32() {
  static constexpr ButcherTableau kTableau{
      "bs32",
      4,
      3,
      2,
      true,
      {0.0, 1.0 / 2, 3.0 / 4, 1.0},
      {{{}, {1.0 / 2}, {0.0, 3.0 / 4}, {2.0 / 9, 1.0 / 3, 4.0 / 9}}},
      {2.0 / 9, 1.0 / 3, 4.0 / 9, 0.0},
      {7.0 / 24, 1.0 / 4, 1.0 / 3, 1.0 / 8}};
  return kTableau;
}

const ButcherTableau& classic_rk4() {
  static constexpr ButcherTableau kTableau{"rk4",
                                           4,
                                           4,
                                           0,
                                           false,
                                           {0.0, 1.0 / 2, 1.0 / 2, 1.0},
                                           {{{}, {1.0 / 2}, {0.0, 1.0 / 2}, {0.0, 0.0, 1.0}}},
                                           {1.0 / 6, 1.0 / 3, 1.0 / 3, 1.0 / 6},
                                           {}};
  return kTableau;
}

ExplicitRkIntegrator::ExplicitRkIntegrator(const OdeRhs& rhs, const SolverOptions& options,
                                           const ButcherTableau& tableau)
    : rhs_(rhs), tableau_(tableau), options_(options) {
  validate(options_);
  abs_tol_ = absolute_tolerances(options_);
  if (adaptive()) err_for_max_growth_ = std::pow(0.9 / 5.0, tableau_.embedded_order + 1.0);
  bs32_ = &tableau_ == &bogacki_shampine_32();
}

void ExplicitRkIntegrator::reset(double t0_s, const State& x0) {
  t_s_ = t0_s;
  x_ = x0;
  first_stage_valid_ = false;
  ++stats_.restarts;
}

const State* ExplicitRkIntegrator::derivative_at(double t_s, const State& x) const {
  // Exactly: the same time (not within an ulp: the road is a function of it) and state. (==
  // takes -0.0 for +0.0; the callers pass the state this integrator returned, so the two are
  // the same bits.)
  const bool kept = tableau_.fsal && first_stage_valid_ && t_s_ == t_s && k0_t_s_ == t_s && x == x_;
  return kept ? &k_[0] : nullptr;
}

void ExplicitRkIntegrator::servo_jumped(double t0_s, const State& x0) {
  if (derivative_at(t0_s, x0) && rhs_.refresh_servo_rows(t0_s, x_, k_[0])) {
    ++stats_.restarts;
    ++stats_.servo_refreshes;
    return;
  }
  reset(t0_s, x0);
}

double ExplicitRkIntegrator::attempt(double h, State& x_new) {
  const ButcherTableau& tb = tableau_;
  if (!first_stage_valid_) {
    ++stats_.rhs_evals;
    if (!rhs_.evaluate(t_s_, x_, k_[0])) return -1.0;
    first_stage_valid_ = true;
    k0_t_s_ = t_s_;
  }
  if (bs32_) return attempt_bs32(h, x_new);
  State stage;
  for (int s = 1; s < tb.stages; ++s) {
    stage = x_;
    for (int j = 0; j < s; ++j) {
      if (tb.a[s][j] != 0.0) stage += (h * tb.a[s][j]) * k_[j];
    }
    ++stats_.rhs_evals;
    last_stage_t_s_ = t_s_ + tb.c[s] * h;
    if (!rhs_.evaluate(last_stage_t_s_, stage, k_[s])) return -1.0;
  }
  if (tb.fsal) {
    x_new = stage;  // the last stage is the propagated solution
  } else {
    x_new = x_;
    for (int j = 0; j < tb.stages; ++j) x_new += (h * tb.b[j]) * k_[j];
  }
  if (!all_finite(x_new)) return -1.0;
  if (!adaptive()) return 0.0;
  State err = State::Zero();
  for (int j = 0; j < tb.stages; ++j) {
    const double w = tb.b[j] - tb.bhat[j];
    if (w != 0.0) err += (h * w) * k_[j];
  }
  return error_norm(err, x_new);
}

double ExplicitRkIntegrator::error_norm(const State& err, const State& x_new) const {
  const State weight =
      options_.relative_tolerance * x_.cwiseAbs().cwiseMax(x_new.cwiseAbs()) + abs_tol_;
  return std::sqrt((err.cwiseQuotient(weight)).squaredNorm() / kNumStates);
}

double ExplicitRkIntegrator::attempt_bs32(double h, State& x_new) {
  // attempt() with bs32's coefficients written out: each stage and the error estimate in one
  // pass over the states instead of one per coefficient. Every element is the same sum, in the
  // same order, of the same products as in the generic loop (and the norm is taken of the same
  // expression), so the result is that loop's to the bit. (The generic error estimate starts
  // from zero, which can turn a -0.0 into +0.0; only its square enters the norm.)
  constexpr double kA10 = 1.0 / 2, kA21 = 3.0 / 4, kA30 = 2.0 / 9, kA31 = 1.0 / 3, kA32 = 4.0 / 9;
  constexpr double kW0 = 2.0 / 9 - 7.0 / 24, kW1 = 1.0 / 3 - 1.0 / 4, kW2 = 4.0 / 9 - 1.0 / 3,
                   kW3 = 0.0 - 1.0 / 8;  // b - bhat
  const ButcherTableau& tb = tableau_;
  State stage = x_ + (h * kA10) * k_[0];
  stats_.rhs_evals += 1;
  if (!rhs_.evaluate(t_s_ + tb.c[1] * h, stage, k_[1])) return -1.0;
  stage = x_ + (h * kA21) * k_[1];
  stats_.rhs_evals += 1;
  if (!rhs_.evaluate(t_s_ + tb.c[2] * h, stage, k_[2])) return -1.0;
  x_new = x_ + (h * kA30) * k_[0] + (h * kA31) * k_[1] + (h * kA32) * k_[2];
  stats_.rhs_evals += 1;
  last_stage_t_s_ = t_s_ + tb.c[3] * h;
  if (!rhs_.evaluate(last_stage_t_s_, x_new, k_[3])) return -1.0;
  if (!all_finite(x_new)) return -1.0;
  const State err = (h * kW0) * k_[0] + (h * kW1) * k_[1] + (h * kW2) * k_[2] + (h * kW3) * k_[3];
  return error_norm(err, x_new);
}

AdvanceResult ExplicitRkIntegrator::advance_to(double t_end_s, State& x) {
  AdvanceResult result;
  const double span = t_end_s - t_s_;
  auto fail = [&](const char* what) {
    result.ok = false;
    result.code = -1;
    std::snprintf(result.message.data(), result.message.size(), "%s: %s near t = %.9g s",
                  tableau_.name, what, t_s_);
    x = x_;
    return result;
  };
  State x_new;
  if (!adaptive()) {
    // An integer number of equal steps lands exactly on t_end.
    const long n = std::max(1L, static_cast<long>(std::ceil(span / options_.rk4_step_s - 1e-9)));
    const double h = span / static_cast<double>(n);
    for (long i = 0; i < n; ++i) {
      if (attempt(h, x_new) < 0.0) return fail("non-finite state or derivative");
      t_s_ += h;
      x_ = x_new;
      first_stage_valid_ = false;
      ++stats_.steps;
    }
    t_s_ = t_end_s;
    x = x_;
    return result;
  }

  const double exponent = -1.0 / (tableau_.embedded_order + 1);
  // Steps below this are a failure, not progress (round-off dominates the error estimate).
  const double h_min = 1e-12 * std::max(std::abs(t_end_s), span);
  double h_try = h_next_s_ > 0.0 ? h_next_s_ : span;
  long steps = 0;
  while (t_s_ < t_end_s) {
    const double remaining = t_end_s - t_s_;
    // Land on t_end exactly: take the rest when it is within 1 % of the proposal.
    const bool last = h_try >= 0.99 * remaining;
    const double h = last ? remaining : h_try;
    if (++steps > options_.max_steps_per_sample) return fail("too many steps in one sample");
    const double err = attempt(h, x_new);
    if (err < 0.0 || err > 1.0) {
      // Rejected. A non-finite derivative counts as a large error: a smaller step may stay
      // inside the region where the model is defined. k_[0] = f(t_, x_) stays valid.
      ++stats_.error_test_failures;
      h_try = h * (err < 0.0 ? 0.25 : std::clamp(0.9 * std::pow(err, exponent), 0.2, 1.0));
      if (h_try < h_min)
        return fail(err < 0.0 ? "non-finite state or derivative" : "step size underflow");
      continue;
    }
    ++stats_.steps;
    t_s_ = last ? t_end_s : t_s_ + h;
    x_ = x_new;
    if (tableau_.fsal) {
      k_[0] = k_[tableau_.stages - 1];
      k0_t_s_ = last_stage_t_s_;
    } else {
      first_stage_valid_ = false;
    }
    // The next sample starts with at most its span (h_next_s_ below): when the last step's
    // growth is sure to reach the span, its exact factor does not matter and pow() is not
    // needed. Sure: h * min(0.9 err^(-1/(q+1)), 5) >= span, with a margin of 1e-6 in err
    // (pow's and this test's rounding are some 1e-16), so h_next_s_ is span either way.
    if (last && 5.0 * h * (1.0 - 1e-9) >= span) {
      double reach = 1.0;  // (0.9 h / span)^(q+1): the largest error whose growth reaches span
      for (int i = 0; i <= tableau_.embedded_order; ++i) reach *= 0.9 * h / span;
      if (err <= reach * (1.0 - 1e-6)) {
        h_next_s_ = span;
        break;  // the last step: t_s_ is t_end
      }
    }
    // Below err_for_max_growth the factor is capped at 5 anyway: no pow() on most steps.
    const double grow =
        err <= err_for_max_growth_ ? 5.0 : std::clamp(0.9 * std::pow(err, exponent), 0.2, 5.0);
    // A step shortened to land on t_end says little about the next one: when its error allows
    // growth, keep at least the proposal it was cut from.
    const double proposal = h_try;
    h_try = h * grow;
    if (last && grow >= 1.0) h_try = std::max(h_try, proposal);
    h_next_s_ = std::min(h_try, span);  // the next sample's span is the same
  }
  x = x_;
  return result;
}

}  // namespace suspftc
