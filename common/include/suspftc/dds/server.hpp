#pragma once
// The server's end of the service, in domain types. A ServerDomain is one process's DDS side:
// one participant, and one set of writers (state, ack, event, status) and readers (fault,
// control, actuator commands; other servers' status) shared by every vehicle the process
// serves. A ServerPort is one vehicle's view of it: its commands, answers and rivals are
// routed to it by vehicle id; commands for vehicles this process does not serve are left to
// their own servers (several may share a domain).
//
// Why one set of endpoints and not one per vehicle: a client knows its vehicle's server by the
// participant that writes the vehicle's status, and waits for that participant's command
// reader before it writes. With a reader per vehicle, another vehicle's reader of the same
// participant would pass for its own.
//
// Writes never throw: a reliable reader that stalls makes a write time out, and the loop
// must go on. Each write returns whether it went out; failures are counted per topic, and the
// first one's reason kept, for the status log and the final summary.
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "suspftc/dds/security.hpp"
#include "suspftc/service/status.hpp"

namespace suspftc::dds {

struct ServerOptions {
  int domain = 0;
  std::string vehicle_id = "car1";
  double sample_period_s = 1e-4;  // travels in every state sample
  // The state writer's keep-last depth: a reader further behind loses the oldest samples
  // (susp record marks the gap). Keep-all would instead let a reader that died unseen stall
  // every write until its lease expired.
  int state_writer_depth = 5000;
  int actuator_reader_depth = 16;
  // DDS Security (its identity needs the suspd role); off when security.dir is empty.
  SecurityOptions security;
  // How long a starting server listens for another live server of its vehicle id before it
  // claims the id. Discovery on loopback takes ~30 ms here; a server found later (both
  // started at once, a partition healed) is found by rival().
  std::chrono::milliseconds claim_window{250};
};

// Thrown by ServerPort's constructor: another live server serves this vehicle id on the
// domain. what() names the id, the domain and the other server (host, process, since when).
class VehicleTaken : public std::runtime_error {
 public:
  VehicleTaken(const std::string& what, ServerIdentity other)
      : std::runtime_error(what), other_(std::move(other)) {}
  const ServerIdentity& other() const { return other_; }

 private:
  ServerIdentity other_;
};

struct DomainOptions {
  int domain = 0;
  std::vector<std::string> vehicle_ids = {"car1"};  // distinct
  // The state writer's keep-last depth per vehicle: a reader further behind loses the oldest
  // samples (susp record marks the gap). Keep-all would instead let a reader that died unseen
  // stall every write until its lease expired.
  int state_writer_depth = 5000;
  int actuator_reader_depth = 16;  // per vehicle
  SecurityOptions security;        // DDS Security (the suspd role); off when dir is empty
  // How long a starting server listens for another live server of its vehicle ids before it
  // claims them. Discovery on loopback takes ~30 ms here; a server found later (both started
  // at once, a partition healed) is found by ServerPort::rival().
  std::chrono::milliseconds claim_window{250};
};

class ServerPort;

class ServerDomain {
 public:
  // Joins the domain and claims every vehicle id: listens for options.claim_window for the
  // status of another server of any of them. One found is given one and a half status leases
  // (kServerLease) to be seen gone (its process died: the id may be claimed again); if it
  // publishes again or stays alive, throws VehicleTaken (naming the first id so served).
  // Nothing of these vehicles is written before the claim. Throws std::invalid_argument for
  // an empty or repeated id.
  explicit ServerDomain(const DomainOptions& options);
  ~ServerDomain();
  ServerDomain(const ServerDomain&) = delete;
  ServerDomain& operator=(const ServerDomain&) = delete;

  const ServerIdentity& identity() const;  // this process's claim (host, pid, since)
  // Whether the claim could look for other servers: false when the DDS permissions of a
  // secure identity do not let it read the status topic (a PKI made before the suspd role
  // could), and then it claimed without looking.
  bool claim_checked() const;
  bool secure() const;
  // Readers matched to the state writer now (domain-wide: each reads every vehicle).
  std::uint32_t state_readers() const;

 private:
  friend class ServerPort;
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

struct WriteFailures {
  std::uint64_t ack = 0, event = 0, status = 0;
  std::string first;  // "ack: Timeout", the first failure's topic and reason
  std::uint64_t total() const { return ack + event + status; }
};

class ServerPort {
 public:
  // One vehicle of a shared domain (options.vehicle_id must be one of its ids; options'
  // domain, depths, security and claim window are the domain's then).
  ServerPort(std::shared_ptr<ServerDomain> domain, const ServerOptions& options);
  // A process of one vehicle: its own domain, claimed as ServerDomain does (VehicleTaken).
  explicit ServerPort(const ServerOptions& options);
  // Disposes the state and status instances, so readers see the vehicle go, not just fall
  // silent (not after give_up(): another server serves the vehicle then).
  ~ServerPort();
  ServerPort(const ServerPort&) = delete;
  ServerPort& operator=(const ServerPort&) = delete;

  // One state sample (from one thread at a time: the state writer's, or the loop's in
  // lockstep). Returns 0 when written, else the DDS return code (return_code_text).
  int write_state(const Sample& s);
  static std::string return_code_text(int rc);

  bool write_ack(const CommandAck& ack);
  bool write_event(const EventReport& event);
  bool write_status(const ServerStatus& status);  // stamped with identity()
  const ServerIdentity& identity() const;         // this server's claim

  // The last status of this vehicle id written by another participant, if one arrived since
  // the last call and its instance is alive: another server that found the id served only
  // after its claim (both started at once), or a forged sample. Either way the holder keeps
  // the vehicle (the incumbent rule): the caller only logs it. Whatever its claim time says.
  std::optional<ServerIdentity> rival();
  void give_up();
  // Whether the claim could look for other servers: false when the DDS permissions of a
  // secure identity do not let it read the status topic (a PKI made before the suspd role
  // could), and then it claimed without looking.
  bool claim_checked() const;
  const WriteFailures& write_failures() const;

  // The next fault or control command for this vehicle, if one is waiting (each reader is
  // taken only after an arrival: the loop polls at the sample rate).
  std::optional<IncomingCommand> next_command();
  // Who sent the last command next_command returned (the last answer next_answer returned):
  // with security, the identity whose certificate authenticated the writer's participant
  // (from its GUID; Sender::identity empty when it is none of the PKI folder's identities);
  // without, not authenticated.
  const Sender& last_command_sender() const;
  const Sender& last_answer_sender() const;
  bool secure() const;
  // The next actuator command for this vehicle, if one is waiting.
  std::optional<IncomingAnswer> next_answer();
  // The writer of the last answer next_answer returned (an opaque id; 0: none yet), and
  // whether that writer is gone: its liveliness lost (its process died: no answer can come)
  // or the writer deleted, as the transport reported since. A writer whose liveliness comes
  // back (a stopped process continued) is alive again.
  std::uint64_t last_answer_writer() const;
  bool writer_gone(std::uint64_t writer) const;
  // Waits until a command (an answer) may have arrived, the timeout, or wake(). The wait for
  // answers also ends when a writer of answers is gone.
  void wait_for_commands(std::chrono::nanoseconds timeout);
  // The same until `deadline` (the paced loop's next sample): true when the deadline came,
  // false when a command arrived (or was waiting) or wake() ended the wait first.
  bool wait_for_commands_until(std::chrono::steady_clock::time_point deadline);
  void wait_for_answers(std::chrono::nanoseconds timeout);
  void wake();  // from any thread (a signal handler's watcher)
  // Called on the transport's receive thread once answers for this vehicle arrived, before
  // the wait for answers is woken: it may take them there (next_answer) and return true, and
  // then the wait is not woken; false: woken, as without a handler. Why: in lockstep, a
  // vehicle whose sample awaits its answer completes the sample on the thread the answer came
  // on, which saves a thread hand-off per round trip (as ddsperf's pong answers in its
  // listener). It runs with no lock of the port held. Empty: none. Setting returns once no
  // call of the previous handler runs (so never set it from the handler).
  void on_answers(std::function<bool()> handler);
  // Whether the handler is called at all: only while this is true (the vehicle's sample
  // awaits its answer in lockstep); otherwise an answer wakes the wait at once, as without a
  // handler, and never waits behind another vehicle's handler on the receive thread.
  void hand_answers_over(bool on);

  // Readers matched to the state writer now: the status carries it, so that a client can
  // wait until its recorders and controllers subscribed before it starts a run.
  std::uint32_t state_readers() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace suspftc::dds
