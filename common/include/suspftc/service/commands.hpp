#pragma once
// Commands to a simulated vehicle, as plain domain values: what a fault injector, a mode
// switch or a world-control client asks for. Transport-free: the DDS layer converts its
// messages into these (dds/messages.hpp), and tests can build them directly.
#include <cstdint>
#include <optional>
#include <string>
#include <variant>

#include "suspftc/control/controller.hpp"
#include "suspftc/faults/fault_model.hpp"

namespace suspftc {

enum class Pace : std::uint8_t { kRealtime = 0, kFast, kLockstep };
std::string_view to_string(Pace pace);
std::optional<Pace> pace_from_string(std::string_view name);

struct InjectFault {
  FaultSpec spec;  // spec.start_s is ignored when start_now
  bool start_now = true;
};
struct ClearFault {
  std::optional<SensorId> sensor;  // none: all sensors
};
struct Pause {};
struct Resume {};
struct StepN {
  std::uint64_t steps = 1;  // advance this many samples, then pause
};
struct RunUntil {
  double t_s = 0.0;  // advance until this sim time, then pause
};
struct Reset {
  std::optional<std::uint64_t> seed;  // a new scenario seed (noise faults), else the scenario's
};
struct SetMode {
  ControllerMode mode = ControllerMode::kSmc;
};
struct SetFtc {
  bool enabled = true;
  std::optional<double> detection_delay_s;
};
struct SetPace {
  Pace pace = Pace::kFast;
  std::optional<double> rtf;  // realtime only
};

using Command = std::variant<InjectFault, ClearFault, Pause, Resume, StepN, RunUntil, Reset,
                             SetMode, SetFtc, SetPace>;

// The application's answer to a command.
struct CommandResult {
  bool accepted = false;
  std::string reason;             // why rejected, or what was done
  std::uint64_t effect_step = 0;  // sample instant at which it takes effect
  double effect_time_s = 0.0;
};

}  // namespace suspftc
