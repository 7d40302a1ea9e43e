#include "suspftc/integrate/integrator.hpp"

#include "suspftc/util/require.hpp"

namespace suspftc {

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

State absolute_tolerances(const SolverOptions& o) {
  const double rtol = o.relative_tolerance;
  State atol;
  for (int i = 0; i < kNumCorners; ++i) {
    atol[idx::unsprung_height(i)] = rtol * o.position_scale_m;
    atol[idx::unsprung_velocity(i)] = rtol * o.velocity_scale_m_s;
    atol[idx::load_pressure(i)] = rtol * o.pressure_scale_pa;
    atol[idx::spool_position(i)] = rtol * o.spool_scale_m;
  }
  atol[idx::kHeave] = rtol * o.position_scale_m;
  atol[idx::kHeaveVelocity] = rtol * o.velocity_scale_m_s;
  atol[idx::kPitch] = atol[idx::kRoll] = rtol * o.angle_scale_rad;
  atol[idx::kPitchRate] = atol[idx::kRollRate] = rtol * o.rate_scale_rad_s;
  return atol;
}

}  // namespace suspftc
