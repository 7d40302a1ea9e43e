#pragma once
// Commands to a simulated vehicle, as plain domain values: what a fault injector, a mode
// switch, a world-control client or an external controller asks for. Transport-free: the DDS
// layer converts its messages into these (dds/messages.hpp), and tests can build them
// directly. The World (service/world.hpp) checks every value; the conversion only reads names.
#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "suspftc/control/mode.hpp"
#include "suspftc/estimation/status.hpp"
#include "suspftc/faults/fault_spec.hpp"
#include "suspftc/util/decoded.hpp"

namespace suspftc {

enum class Pace : std::uint8_t { kRealtime = 0, kFast, kLockstep };
inline constexpr std::array<std::string_view, 3> kPaceNames = {"realtime", "fast", "lockstep"};
std::string_view to_string(Pace pace);
std::optional<Pace> pace_from_string(std::string_view name);
std::string not_a_pace(std::string_view name);  // the one wording of a bad pace name

std::optional<ControllerMode> mode_from_string(std::string_view name);
std::string not_a_mode(std::string_view name);  // the one wording of a bad mode name

struct InjectFault {
  FaultSpec spec;  // spec.start_s is ignored when start_now
  bool start_now = true;
  bool operator==(const InjectFault&) const = default;
};
// An actuator fault (faults/actuator_faults.hpp), on the fault topic like a sensor's.
struct InjectActuatorFault {
  ActuatorFaultSpec spec;  // spec.start_s is ignored when start_now
  bool start_now = true;
  bool operator==(const InjectActuatorFault&) const = default;
};
struct ClearFault {
  std::optional<SensorId> sensor;      // none (and no actuator): every fault, sensors and actuators
  std::optional<ActuatorId> actuator;  // the faults of one actuator
  bool operator==(const ClearFault&) const = default;
};
struct Pause {
  bool operator==(const Pause&) const = default;
};
struct Resume {
  bool operator==(const Resume&) const = default;
};
struct StepN {
  std::uint64_t steps = 1;  // advance this many samples, then pause
  bool operator==(const StepN&) const = default;
};
struct RunUntil {
  double t_s = 0.0;  // advance until this sim time, then pause
  bool operator==(const RunUntil&) const = default;
};
struct Reset {
  std::optional<std::uint64_t> seed;  // a new scenario seed (noise faults), else the scenario's
  bool operator==(const Reset&) const = default;
};
struct SetMode {
  ControllerMode mode = ControllerMode::kSmc;
  bool operator==(const SetMode&) const = default;
};
struct SetFtc {
  bool enabled = true;
  std::optional<double> detection_delay_s;  // none: keep the current delay
  std::optional<FtcSource> source;          // none: keep the current source
  bool operator==(const SetFtc&) const = default;
};
struct SetPace {
  Pace pace = Pace::kFast;
  std::optional<double> rtf;  // realtime only; none: keep the current factor
  bool operator==(const SetPace&) const = default;
};

using Command = std::variant<InjectFault, ClearFault, Pause, Resume, StepN, RunUntil, Reset,
                             SetMode, SetFtc, SetPace, InjectActuatorFault>;
// Inject and clear travel on the fault topic; every other command on the control topic.
inline bool is_fault_command(const Command& c) {
  return std::holds_alternative<InjectFault>(c) || std::holds_alternative<ClearFault>(c) ||
         std::holds_alternative<InjectActuatorFault>(c);
}

// Who sent a command and which one it is: its acknowledgement echoes them.
struct CommandHeader {
  std::string vehicle_id;
  std::uint64_t command_id = 0;
  std::string client_id;
  bool operator==(const CommandHeader&) const = default;
};

// Who sent a command, as DDS Security authenticated it (the server's port finds it from the
// writer's participant; the message's own client_id and controller_id are only what the sender
// says of itself). Not authenticated: security is off and nothing is known of the sender.
struct Sender {
  bool authenticated = false;
  std::string identity;  // the certificate's CN; empty: not one of the server's PKI identities
  std::string role;      // its OU: operator, controller, viewer or suspd
  // The vehicles it may command: its certificate subject's `description` (make-pki.sh
  // --vehicles: the ids, separated by spaces), signed by the identity CA; nullopt when the
  // subject names none: every vehicle (as before per-vehicle grants existed).
  std::optional<std::vector<std::string>> vehicles;
  bool operator==(const Sender&) const = default;
};

// The channels commands arrive on, and the role each asks for (defence in depth: the DDS
// permissions should already keep everyone else off them).
enum class CommandChannel { kFault, kControl, kActuator };
// Why `sender` may not command `vehicle` on `channel`, or nullopt when it may. Security off
// (not authenticated): every sender may, as before. An identity the server's PKI does not
// know, one without the role (operator: fault and control; controller: actuator), or one whose
// vehicles do not include `vehicle`, may not.
std::optional<std::string> refusal(const Sender& sender, CommandChannel channel,
                                   std::string_view vehicle);
// " (by operator)" for an authenticated identity, "" otherwise: what acks and events append.
std::string by_sender(const Sender& sender);

// An external controller's answer to the state sample `step`.
struct AnswerHeader {
  std::string vehicle_id;
  std::string controller_id;  // who drives; one controller at a time per vehicle
  std::uint64_t step = 0;
  bool operator==(const AnswerHeader&) const = default;
};

// A message as it arrived: who sent it (always readable), and what it asks or why it cannot
// be read. A malformed command is still answered, to its sender.
template <typename Header, typename Body>
struct Incoming {
  Header header;
  Decoded<Body> body;
};
using IncomingCommand = Incoming<CommandHeader, Command>;
using IncomingAnswer = Incoming<AnswerHeader, ExternalCommand>;

// The application's answer to a command.
struct CommandResult {
  bool accepted = false;
  std::string reason;             // why rejected, or what was done
  std::uint64_t effect_step = 0;  // sample instant at which it takes effect
  double effect_time_s = 0.0;
  bool operator==(const CommandResult&) const = default;
};

}  // namespace suspftc
