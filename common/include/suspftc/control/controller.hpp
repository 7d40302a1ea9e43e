#pragma once
// The controller interface. A controller is a value with explicit state that the sampled
// loop calls once per sample instant; its output is held until the next one (zero-order
// hold). It never runs inside the integrator's right-hand side.
#include <array>
#include <cstdint>
#include <string_view>

#include "suspftc/control/mode.hpp"
#include "suspftc/model/plant.hpp"

namespace suspftc {

struct ControlOutput {
  PlantInput input;                               // held on [t_k, t_k+1)
  Vector4 desired_pressure_pa = Vector4::Zero();  // layer-1 demand P_d (0 when passive)
  bool pressure_demand_clipped = false;           // some |P_d| was clipped to the limit
  bool spool_demand_clipped = false;              // some |z_v,d| was clipped to the travel
  bool servo_input_clipped = false;               // some |u| was clipped to the valve's range
  bool external_command_clipped = false;  // an external command beyond the actuator, clipped
};

class Controller {
 public:
  virtual ~Controller() = default;
  // Called when the controller takes over the loop, with the current measurement, so that
  // its internal filters start from the present operating point (bump-free hand-over).
  // actuators_engaged says whether the previous controller had the actuators engaged (the
  // run's first controller counts as already in charge).
  virtual void activate(const State& y, bool actuators_engaged) = 0;
  // One sample: measurement y (22 outputs), sample period dt. Allocates nothing, never throws.
  virtual ControlOutput step(const State& y, double dt_s) = 0;
  virtual ControllerMode mode() const = 0;
};

// Passive suspension: the actuators are bypassed (S*P == 0), the spools held at zero.
class PassiveController final : public Controller {
 public:
  void activate(const State&, bool) override {}
  ControlOutput step(const State&, double) override {
    ControlOutput out;
    out.input.actuators_engaged = false;
    return out;
  }
  ControllerMode mode() const override { return ControllerMode::kPassive; }
};

// Boundary-layer saturation of the paper's eq. (4): sign(s) outside |s| <= 1, s inside.
// Callers pass s / sigma. A NaN (a surface that cannot be computed) switches nothing: 0.
inline double sat(double s) {
  return s > 1.0 ? 1.0 : (s < -1.0 ? -1.0 : (s == s ? s : 0.0));
}

// v clipped to [-limit, limit]; `clipped` is set when it was outside. A NaN (a demand that
// cannot be computed) demands nothing: 0, and counts as clipped. So every demand that leaves
// a controller is finite and within what the hardware takes, whatever its inputs were.
inline double clip_symmetric(double v, double limit, bool& clipped) {
  if (v > limit) {
    clipped = true;
    return limit;
  }
  if (v < -limit) {
    clipped = true;
    return -limit;
  }
  if (v != v) {
    clipped = true;
    return 0.0;
  }
  return v;
}

}  // namespace suspftc
