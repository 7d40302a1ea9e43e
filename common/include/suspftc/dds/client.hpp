#pragma once
// A client's end of the service for one vehicle, in domain types: the state, status, event
// and ack readers, and the command writers. Every wait has a timeout; the caller declares the
// fallback (std::nullopt / false means "no server answered in time"). A message that cannot
// be read (an unknown enumeration value) is skipped, counted and its reason kept: malformed().
#include <chrono>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "suspftc/dds/security.hpp"
#include "suspftc/service/status.hpp"

namespace suspftc::dds {

struct ClientOptions {
  int domain = 0;
  std::string vehicle_id = "car1";
  std::string client_id = "client";
  bool subscribe_state = true;
  bool best_effort_state = false;  // dashboards: never slow the server's writer
  // Best effort: how many samples the reader keeps until taken. 1 for a dashboard that shows
  // the newest only; susp web keeps every sample between two of its frames for the envelopes.
  int best_effort_depth = 1;
  int state_depth = 100000;  // recorders: deep enough to lose nothing at the nominal rate
  // External control: the liveliness lease the actuator writer offers (how soon the server
  // sees this controller gone when its process dies; at most kMaxControllerLease).
  std::chrono::milliseconds controller_lease{250};
  // DDS Security; off when security.dir is empty. Secure, the client has the readers and
  // writers its identity's permissions allow: using one it lacks throws NotPermitted (naming
  // the identity and the topic), subscribing to the state stream included.
  SecurityOptions security;
};

// Messages this client received and could not read.
struct MalformedCount {
  std::uint64_t count = 0;
  std::string first_reason;
};

class ServiceClient {
 public:
  explicit ServiceClient(const ClientOptions& options);
  ~ServiceClient();
  ServiceClient(ServiceClient&&) noexcept;
  ServiceClient& operator=(ServiceClient&&) noexcept;

  // Waits for the vehicle's status (transient-local: immediate when a server is up).
  std::optional<ServerStatus> wait_for_status(std::chrono::milliseconds timeout);
  // Every vehicle's status on the domain, collected for up to `wait` (servers' transient-local
  // statuses arrive at once after matching).
  std::vector<ServerStatus> all_statuses(std::chrono::milliseconds wait);
  // Every vehicle's status so far, by id (non-blocking): the statuses that arrived since the
  // last call update `fleet`, and a vehicle whose server exited or died leaves it. It takes
  // the statuses poll_status() would see too, and keeps this client's own vehicle's for it
  // (and its server, which send() waits for).
  void poll_fleet(std::map<std::string, ServerStatus>& fleet);
  // The newest status received so far, if any (non-blocking). A server that exits disposes
  // its status, and one that dies loses its liveliness: then none.
  std::optional<ServerStatus> poll_status();

  // Sends a command (vehicle, client and a fresh command id are filled in) and waits for its
  // acknowledgement. It is written only once this vehicle's server (known by its status) has
  // matched the command writer and the ack reader: nullopt when that, or the answer, does not
  // come within the timeout.
  std::optional<CommandResult> send(const Command& command, std::chrono::milliseconds timeout);
  // Fire and forget (floods): returns the command id, for await_ack / poll_ack.
  std::uint64_t post(const Command& command);
  // Whether this client may send the command at all (secure: its permissions allow the topic).
  bool can_send(const Command& command) const;

  // External control: answer state `step`. The server refuses it (an ack with command_id =
  // step) when another controller drives the vehicle. wait_for_actuator_reader: this
  // vehicle's server's actuator reader matched.
  // The actuator writer offers automatic liveliness (lease options().controller_lease) and a
  // deadline
  // (kControllerDeadline), as the server's reader requests: the server's watchdog sees
  // this controller's process die within the lease.
  void send_actuator(std::uint64_t step, const ExternalCommand& command);
  bool wait_for_actuator_reader(std::chrono::milliseconds timeout);
  // Why the actuator writer matched no server reader although one exists: the policies a
  // reader requested and the writer does not offer ("" when the transport reported none).
  std::string actuator_qos_problem();
  // The acknowledgement of one of this client's commands (or actuator steps), if it comes in
  // time.
  std::optional<CommandResult> await_ack(std::uint64_t command_id,
                                         std::chrono::milliseconds timeout);
  // The next acknowledgement addressed to this client, if one is waiting (non-blocking).
  std::optional<CommandAck> poll_ack();

  // This client's state (event) reader matched the writer of this vehicle's server (the
  // participant its status came from, not any server on the domain): a volatile topic's
  // samples written before that never reach it. False at the timeout (no state reader: false
  // at once).
  bool wait_for_state_writer(std::chrono::milliseconds timeout);
  bool wait_for_event_writer(std::chrono::milliseconds timeout);

  // Calls `handler` with each state sample of this vehicle on Cyclone's receive thread, as it
  // arrives (instead of take_state/wait_state): a reactive controller answers one thread
  // hand-off sooner. The handler must be quick and may call send_actuator; nullptr removes it.
  // Not with take_state/wait_state at the same time.
  void on_state(std::function<void(const StateSample&)> handler);
  bool take_state(StateSample& out);  // false: none waiting
  bool wait_state(StateSample& out, std::chrono::milliseconds timeout);
  bool take_event(EventReport& out);

  const ClientOptions& options() const;
  const MalformedCount& malformed() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace suspftc::dds
