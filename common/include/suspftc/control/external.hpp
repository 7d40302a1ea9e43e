#pragma once
// An external controller's commands, applied at the sample instant they answer.
//   level kValve: the four servo-valve inputs u [m] directly;
//   level kForce: four desired actuator forces [N] that the server's own inner hydraulic
//                 loops (layers 2-3 of the cascade) then track.
#include <cstdint>

#include "suspftc/control/smc_cascade.hpp"

namespace suspftc {

enum class CommandLevel : std::uint8_t { kValve = 0, kForce = 1 };

struct ExternalCommand {
  CommandLevel level = CommandLevel::kValve;
  Vector4 value = Vector4::Zero();  // u [m] or desired force [N], corners fr, fl, rr, rl
};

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
    if (command_.level == CommandLevel::kValve) {
      ControlOutput out;
      out.input.servo_input_m = command_.value;
      return out;
    }
    const HydraulicParams& h = plant_.params().hydraulic;
    Vector4 pd = command_.value / h.piston_area_m2;
    bool clipped = false;
    for (int i = 0; i < kNumCorners; ++i) {
      if (std::abs(pd[i]) > h.supply_pressure_pa) {
        pd[i] = std::copysign(h.supply_pressure_pa, pd[i]);
        clipped = true;
      }
    }
    ControlOutput out = inner_.track_pressures(y, pd, dt_s);
    out.pressure_demand_clipped = clipped;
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
