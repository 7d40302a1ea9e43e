#pragma once
// A client's end of the service for one vehicle: the state, status, event and ack readers,
// and the command writers. Every wait has a timeout; the caller declares the fallback
// (std::nullopt / false means "no server answered in time").
#include <chrono>
#include <optional>
#include <string>
#include <vector>

#include "suspftc/dds/endpoints.hpp"
#include "suspftc/dds/messages.hpp"

namespace suspftc::dds {

struct ClientOptions {
  int domain = 0;
  std::string vehicle_id = "car1";
  std::string client_id = "client";
  bool subscribe_state = true;
  bool best_effort_state = false;  // dashboards: latest sample only
  int state_depth = 100000;        // recorders: deep enough to lose nothing at the nominal rate
};

class ServiceClient {
 public:
  explicit ServiceClient(const ClientOptions& options);

  // Waits for the vehicle's status (transient-local: immediate when a server is up).
  std::optional<suspftc_msg_ServerStatus> wait_for_status(std::chrono::milliseconds timeout);
  // Every vehicle's status on the domain, collected for up to `wait` (servers' transient-local
  // statuses arrive at once after matching).
  std::vector<suspftc_msg_ServerStatus> all_statuses(std::chrono::milliseconds wait);
  // The newest status received so far, if any (non-blocking).
  std::optional<suspftc_msg_ServerStatus> poll_status();

  // Sends a command (vehicle, client and a fresh command id are filled in) and waits for
  // its acknowledgement. nullopt: no server matched or answered within the timeout.
  std::optional<suspftc_msg_CommandAck> send(suspftc_msg_FaultCommand command,
                                             std::chrono::milliseconds timeout);
  std::optional<suspftc_msg_CommandAck> send(suspftc_msg_ControlCommand command,
                                             std::chrono::milliseconds timeout);
  // Fire and forget (floods, fuzzing): fills vehicle, client and a fresh id, returns the id.
  std::uint64_t post(suspftc_msg_FaultCommand command);
  std::uint64_t post(suspftc_msg_ControlCommand command);
  // Convenience for control verbs.
  std::optional<suspftc_msg_CommandAck> control(std::string_view verb, double number,
                                                std::string_view text,
                                                std::chrono::milliseconds timeout);

  // External control: answer state `step` with four servo inputs [m] (level 0) or desired
  // forces [N] (level 1). The server refuses it (an ack with command_id = step) when another
  // controller drives the vehicle. wait_for_server_reader: the server's actuator reader matched.
  void send_actuator(std::uint64_t step, std::uint8_t level, const double (&value)[4]);
  bool wait_for_actuator_reader(std::chrono::milliseconds timeout) {
    return actuator_writer_.wait_for_readers(timeout);
  }
  // The acknowledgement of one of this client's commands (or actuator step), if it comes in time.
  std::optional<suspftc_msg_CommandAck> await_ack(std::uint64_t command_id,
                                                  std::chrono::milliseconds timeout);

  // The next acknowledgement addressed to this client, if one is waiting (non-blocking).
  std::optional<suspftc_msg_CommandAck> poll_ack();

  // This client's state (event) reader matched the server's writer: a volatile topic's samples
  // written before that never reach it. False at the timeout (no state reader: false at once).
  bool wait_for_state_writer(std::chrono::milliseconds timeout) const {
    return state_reader_ && state_reader_->wait_for_writers(timeout);
  }
  bool wait_for_event_writer(std::chrono::milliseconds timeout) const {
    return event_reader_.wait_for_writers(timeout);
  }

  bool take_state(suspftc_msg_VehicleState& out);  // false: none waiting
  bool wait_state(suspftc_msg_VehicleState& out, std::chrono::milliseconds timeout);
  bool take_event(suspftc_msg_SimEventMsg& out);

  const ClientOptions& options() const { return options_; }

 private:
  ClientOptions options_;
  Participant participant_;
  Topic state_topic_, fault_topic_, control_topic_, ack_topic_, event_topic_, status_topic_,
      actuator_topic_;
  std::optional<Reader<suspftc_msg_VehicleState>> state_reader_;
  Reader<suspftc_msg_CommandAck> ack_reader_;
  Reader<suspftc_msg_SimEventMsg> event_reader_;
  Reader<suspftc_msg_ServerStatus> status_reader_;
  Writer<suspftc_msg_FaultCommand> fault_writer_;
  Writer<suspftc_msg_ControlCommand> control_writer_;
  Writer<suspftc_msg_ActuatorCommand> actuator_writer_;
  WaitSet state_ws_;
  std::uint64_t next_command_id_;
  std::optional<suspftc_msg_ServerStatus> status_;
};

}  // namespace suspftc::dds
