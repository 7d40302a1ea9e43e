#pragma once
// The domain side of a suspftc server (server.cpp), shared with its vehicles' ports
// (server_port.cpp): each vehicle's mailbox, and the endpoints and the routing that fill them.
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "suspftc/dds/messages.hpp"
#include "suspftc/dds/server.hpp"

namespace suspftc::dds {

// One vehicle's share of the domain: what the domain's readers brought for it, taken on
// Cyclone's receive threads (listeners) and handed to the vehicle's loop. Bounded: a command
// beyond kCommandRoom is refused at once with an ack that says the vehicle's queue is full
// (its vehicle is slow to take them: it must not hold back the others, which share the
// readers), answers keep the newest `depth` (keep-last, as the reader does), rivals' statuses
// the newest kStatusRoom.
struct Mailbox {
  struct Command {
    IncomingCommand command;
    Sender sender;
  };
  struct Answer {
    IncomingAnswer answer;
    Sender sender;
    dds_instance_handle_t writer = 0;
  };
  struct Rival {
    bool alive = false;  // false: its server disposed the status or its writer is gone
    ServerIdentity identity;
    std::uint64_t step = 0;
    double sample_period_s = 0.0;
  };
  static constexpr std::size_t kCommandRoom = 1024;  // docs/limits.md
  static constexpr std::size_t kStatusRoom = 64;

  std::mutex m;
  std::condition_variable cv;
  std::deque<Command> commands;
  std::uint64_t refused_full = 0;  // commands refused because `commands` was full
  std::deque<Answer> answers;
  std::deque<Rival> rivals;
  std::size_t answer_depth = 16;
  std::uint64_t lost_writer_changes = 0;  // a wait for answers ends when it moves
  bool woken = false;                     // wake(): the next wait returns at once
  // ServerPort::on_answers: called after answers arrived, before (instead of) waking the
  // wait. Changed only while no call of it runs (`handler_calls`, under m).
  std::function<bool()> answer_handler;
  bool hand_over = false;  // ServerPort::hand_answers_over
  int handler_calls = 0;
  int handler_change_waits = 0;  // on_answers callers waiting for the calls to end
};

// One participant's endpoints for every vehicle it serves, and the routing of what its readers
// bring (on Cyclone's listener threads) into the vehicles' mailboxes.
struct ServerDomain::Impl {
  explicit Impl(const DomainOptions& o);
  ~Impl();

  void listen(dds_entity_t reader, bool liveliness);
  static void on_data(dds_entity_t reader, void* arg);
  static void on_liveliness(dds_entity_t, const dds_liveliness_changed_status_t st, void* arg);

  Mailbox* mailbox_of(std::string_view id);

  // Commands, from both command readers, into their vehicles' mailboxes. A command whose
  // mailbox is full is refused with an ack, never kept waiting: a command parked for one
  // wedged vehicle had held back every other vehicle's commands behind it in the readers.
  void route_commands();
  template <typename Msg>
  void deliver(const Msg& m, dds_entity_t reader, dds_instance_handle_t writer);

  // Answers into their vehicles' mailboxes, a few at a time: a vehicle's answer handler runs
  // after the routing lock is released (it may take commands, which route under it).
  void route_answers();

  void route_statuses();

  // The actuator writers whose liveliness the transport saw lost (bounded: a long-dead
  // writer's handle is forgotten first; a loop only asks about its current owner). Every
  // vehicle waiting for an answer is woken: its owner may be the one gone.
  void lost_writers_changed(const dds_liveliness_changed_status_t& st);
  bool writer_lost(dds_instance_handle_t h);

  // The authenticated identity behind a writer of `reader` (security off: not authenticated).
  // Remembered per writer: a lockstep controller's answers come at the sample rate. Called
  // under route_m.
  Sender sender_of(dds_entity_t reader, dds_instance_handle_t writer);

  // Listens for other servers of our ids; see ServerDomain's constructor.
  void claim();

  DomainOptions options;
  DomainTopics topics;  // first, so its participant outlives (and deletes) the endpoints
  Writer<suspftc_msg_VehicleState> state_writer;
  Writer<suspftc_msg_CommandAck> ack_writer;
  Writer<suspftc_msg_SimEventMsg> event_writer;
  Writer<suspftc_msg_ServerStatus> status_writer;
  Reader<suspftc_msg_ActuatorCommand> actuator_reader;
  Reader<suspftc_msg_FaultCommand> fault_reader;
  Reader<suspftc_msg_ControlCommand> control_reader;
  // Other servers' status, to claim the vehicle ids (absent: the permissions do not allow it).
  std::optional<Reader<suspftc_msg_ServerStatus>> status_reader;
  std::map<std::string, std::unique_ptr<Mailbox>> mailboxes;  // fixed after construction
  std::optional<IdentityDirectory> identities;                // with security only
  ServerIdentity identity;

  std::mutex route_m;  // the routing: the receive buffers and the senders
  suspftc_msg_FaultCommand fault_msg{};
  suspftc_msg_ControlCommand control_msg{};
  suspftc_msg_ActuatorCommand actuator_msg{};
  suspftc_msg_ServerStatus status_msg{};
  std::unordered_map<dds_instance_handle_t, Sender> senders;

  std::mutex lost_m;
  std::vector<dds_instance_handle_t> lost;
};

}  // namespace suspftc::dds
