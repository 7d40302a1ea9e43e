#pragma once
// An external controller's commands, applied at the sample instant they answer.
//   level kValve: the four servo-valve inputs u [m] directly;
//   level kForce: four desired actuator forces [N] that the server's own inner hydraulic
//                 loops (layers 2-3 of the cascade) then track.
// A finite command beyond what the actuator takes is clipped to it, not refused: a valve
// input to +-HydraulicParams::servo_input_limit_m, a force to +-S Ps (the most the valve can
// hold against leakage). The output says so (external_command_clipped); the loop counts it.
// Non-finite commands never get here (Simulation::apply_external refuses them).
#include <cstdint>

#include "suspftc/control/mode.hpp"
#include "suspftc/control/smc_cascade.hpp"

namespace suspftc {

class ExternalController final : public Controller {
 public:
  ExternalController(const Plant& plant, const SmcGains& inner_gains)
      : plant_(plant), inner_(plant, inner_gains) {}

  void set_command(const ExternalCommand& c) {
    command_ = c;
    has_command_ = true;
  }
  // False from activation until the first command: until then the caller holds the input
  // the previous controller left.
  bool has_command() const { return has_command_; }
  void activate(const State& y, bool actuators_engaged) override {
    inner_.activate(y, actuators_engaged);
    has_command_ = false;
  }
  ControlOutput step(const State& y, double dt_s) override {
    const HydraulicParams& h = plant_.params().hydraulic;
    bool clipped = false;
    if (command_.level == CommandLevel::kValve) {
      ControlOutput out;
      for (int i = 0; i < kNumCorners; ++i) {
        out.input.servo_input_m[i] =
            clip_symmetric(command_.value[i], h.servo_input_limit_m, clipped);
      }
      out.servo_input_clipped = clipped;
      out.external_command_clipped = clipped;
      return out;
    }
    Vector4 pd;
    for (int i = 0; i < kNumCorners; ++i) {
      pd[i] = clip_symmetric(command_.value[i] / h.piston_area_m2, h.supply_pressure_pa, clipped);
    }
    ControlOutput out = inner_.track_pressures(y, pd, dt_s);
    out.pressure_demand_clipped = clipped;
    out.external_command_clipped = clipped;
    return out;
  }
  ControllerMode mode() const override { return ControllerMode::kExternal; }

 private:
  const Plant& plant_;
  SmcCascade inner_;
  ExternalCommand command_;
  bool has_command_ = false;
};

}  // namespace suspftc
