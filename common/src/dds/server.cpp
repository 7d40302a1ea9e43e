#include "suspftc/dds/server.hpp"

#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <condition_variable>
#include <cstdio>
#include <deque>
#include <exception>
#include <functional>
#include <map>
#include <mutex>
#include <thread>
#include <unordered_map>
#include <vector>

#include "suspftc/dds/messages.hpp"
#include "suspftc/util/sample_time.hpp"

namespace suspftc::dds {

namespace {

using Clock = std::chrono::steady_clock;

std::string host_name() {
  char name[256] = {};
  if (gethostname(name, sizeof name - 1) != 0) return "unknown";
  return name;
}

std::int64_t unix_now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

ServerIdentity identity_of(const suspftc_msg_ServerStatus& m) {
  return {std::string(get_string(m.server_host)), m.server_pid, m.server_claimed_unix_ns};
}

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

// The command topics' partitions of these vehicles (vehicle_partition): a command for another
// vehicle never reaches this server, and DDS Security checks an identity's right to command a
// vehicle as its right to publish in that partition.
Partitions command_partitions(const std::vector<std::string>& vehicle_ids) {
  Partitions p;
  for (const auto& id : vehicle_ids) p.push_back(vehicle_partition(id));
  return p;
}

}  // namespace

struct ServerDomain::Impl {
  explicit Impl(const DomainOptions& o)
      : options(o),
        topics(o.domain, o.security),
        state_writer(topics.participant, topics.state, TopicKind::kState, o.state_writer_depth),
        ack_writer(topics.participant, topics.ack, TopicKind::kAck),
        event_writer(topics.participant, topics.event, TopicKind::kEvent),
        status_writer(topics.participant, topics.status, TopicKind::kStatus),
        // One sample per vehicle instance for the answers (keep-last), over all vehicles.
        // The command readers in the partitions of the vehicles served (command_partitions).
        actuator_reader(topics.participant, topics.actuator, TopicKind::kActuator,
                        command_partitions(o.vehicle_ids), o.actuator_reader_depth),
        fault_reader(topics.participant, topics.fault, TopicKind::kCommand,
                     command_partitions(o.vehicle_ids)),
        control_reader(topics.participant, topics.control, TopicKind::kCommand,
                       command_partitions(o.vehicle_ids)),
        status_reader(if_permitted<Reader<suspftc_msg_ServerStatus>>(
            topics.participant, topics.status, TopicKind::kStatus, 1, &ignore_own_participant,
            std::chrono::milliseconds{})) {
    for (const auto& id : o.vehicle_ids) {
      if (id.empty()) throw std::invalid_argument("a vehicle id is empty: expected a name");
      auto [it, fresh] = mailboxes.try_emplace(id, std::make_unique<Mailbox>());
      if (!fresh) {
        throw std::invalid_argument(
            fmt::format("vehicle id '{}' is given twice: expected distinct ids", id));
      }
      it->second->answer_depth = static_cast<std::size_t>(std::max(1, o.actuator_reader_depth));
    }
    if (o.security.enabled()) identities.emplace(o.security);
    // The listeners last: the mailboxes they fill exist, and the readers' historical samples
    // (other servers' statuses) are routed as they arrive.
    listen(actuator_reader.get(), true);
    listen(fault_reader.get(), false);
    listen(control_reader.get(), false);
    if (status_reader) listen(status_reader->get(), false);
    claim();
  }
  ~Impl() {
    // The listeners point into this object: gone (and any callback finished) before it is.
    dds_set_listener(actuator_reader.get(), nullptr);
    dds_set_listener(fault_reader.get(), nullptr);
    dds_set_listener(control_reader.get(), nullptr);
    if (status_reader) dds_set_listener(status_reader->get(), nullptr);
  }

  void listen(dds_entity_t reader, bool liveliness) {
    dds_listener_t* l = dds_create_listener(this);
    dds_lset_data_available(l, &Impl::on_data);
    if (liveliness) dds_lset_liveliness_changed(l, &Impl::on_liveliness);
    const dds_return_t rc = dds_set_listener(reader, l);
    dds_delete_listener(l);
    check(rc, "dds_set_listener");
  }
  static void on_data(dds_entity_t reader, void* arg) {
    auto& d = *static_cast<Impl*>(arg);
    // Cyclone's C callback: nothing may leave it (an allocation that fails, say). What was
    // taken so far is routed; the rest stays in the reader for the next arrival.
    try {
      if (reader == d.actuator_reader.get()) {
        d.route_answers();
      } else if (d.status_reader && reader == d.status_reader->get()) {
        d.route_statuses();
      } else {
        d.route_commands();
      }
    } catch (const std::exception& e) {
      std::fprintf(stderr, "suspd: routing an arrival failed: %s\n", e.what());
    }
  }
  static void on_liveliness(dds_entity_t, const dds_liveliness_changed_status_t st, void* arg) {
    auto& d = *static_cast<Impl*>(arg);
    d.lost_writers_changed(st);
  }

  Mailbox* mailbox_of(std::string_view id) {
    auto it = mailboxes.find(std::string(id));
    return it == mailboxes.end() ? nullptr : it->second.get();
  }

  // Commands, from both command readers, into their vehicles' mailboxes. A command whose
  // mailbox is full is refused with an ack, never kept waiting: a command parked for one
  // wedged vehicle had held back every other vehicle's commands behind it in the readers.
  void route_commands() {
    std::lock_guard<std::mutex> lock(route_m);
    for (;;) {
      dds_instance_handle_t writer = 0;
      if (fault_reader.take(fault_msg, writer)) {
        deliver(fault_msg, fault_reader.get(), writer);
      } else if (control_reader.take(control_msg, writer)) {
        deliver(control_msg, control_reader.get(), writer);
      } else {
        return;
      }
    }
  }
  template <typename Msg>
  void deliver(const Msg& m, dds_entity_t reader, dds_instance_handle_t writer) {
    const std::string_view id = get_string(m.vehicle_id);
    Mailbox* box = mailbox_of(id);
    if (!box) return;  // another server's vehicle
    Mailbox::Command c{from_msg(m), sender_of(reader, writer)};
    {
      std::unique_lock<std::mutex> bl(box->m);
      if (box->commands.size() < Mailbox::kCommandRoom) {
        box->commands.push_back(std::move(c));
        bl.unlock();
        box->cv.notify_all();
        return;
      }
      ++box->refused_full;
    }
    CommandAck ack{c.command.header, {}};
    ack.result.reason = fmt::format(
        "vehicle '{}' has {} commands waiting, its most (the vehicle is busy: a wait for an "
        "external controller's answer, a slow pace); refused, send it again later",
        id, Mailbox::kCommandRoom);
    suspftc_msg_CommandAck out{};
    to_msg(ack, out);
    (void)ack_writer.try_write(out);  // a failure is the sender's timeout: it hears nothing
  }

  // Answers into their vehicles' mailboxes, a few at a time: a vehicle's answer handler runs
  // after the routing lock is released (it may take commands, which route under it).
  void route_answers() {
    for (bool more = true; more;) {
      std::array<Mailbox*, 8> handled{};
      std::size_t n_handled = 0;
      std::exception_ptr failed;  // rethrown once the handlers counted in are called
      try {
        std::lock_guard<std::mutex> lock(route_m);
        dds_instance_handle_t writer = 0;
        more = false;
        while (n_handled < handled.size() && (more = actuator_reader.take(actuator_msg, writer))) {
          Mailbox* box = mailbox_of(get_string(actuator_msg.vehicle_id));
          if (!box) continue;
          Mailbox::Answer a{from_msg(actuator_msg), sender_of(actuator_reader.get(), writer),
                            writer};
          bool call = false;
          {
            std::lock_guard<std::mutex> bl(box->m);
            if (box->answers.size() >= box->answer_depth) box->answers.pop_front();
            box->answers.push_back(std::move(a));
            call = box->answer_handler && box->hand_over &&
                   std::find(handled.begin(), handled.begin() + n_handled, box) ==
                       handled.begin() + n_handled;
            if (call) ++box->handler_calls;
          }
          if (call) {
            handled[n_handled++] = box;
          } else {
            box->cv.notify_all();
          }
        }
      } catch (...) {
        failed = std::current_exception();
        more = false;
      }
      for (std::size_t i = 0; i < n_handled; ++i) {
        Mailbox* box = handled[i];
        bool done = false;
        try {
          done = box->answer_handler();
        } catch (...) {
          // Nothing may leave the transport's callback; the vehicle's loop takes the answer.
        }
        bool wake = !done;  // not done: the vehicle's loop takes the answer
        {
          std::lock_guard<std::mutex> bl(box->m);
          --box->handler_calls;
          wake = wake || box->handler_change_waits > 0;
        }
        if (wake) box->cv.notify_all();
      }
      if (failed) std::rethrow_exception(failed);
    }
  }

  void route_statuses() {
    std::lock_guard<std::mutex> lock(route_m);
    bool valid = false, alive = false;
    while (status_reader->take_any(status_msg, valid, alive)) {
      Mailbox* box = mailbox_of(get_string(status_msg.vehicle_id));
      if (!box) continue;
      Mailbox::Rival r;
      r.alive = valid && alive;
      if (r.alive) {
        r.identity = identity_of(status_msg);
        r.step = status_msg.step;
        r.sample_period_s = status_msg.sample_period_s;
      }
      std::lock_guard<std::mutex> bl(box->m);
      if (box->rivals.size() >= Mailbox::kStatusRoom) box->rivals.pop_front();
      box->rivals.push_back(std::move(r));
    }
  }

  // The actuator writers whose liveliness the transport saw lost (bounded: a long-dead
  // writer's handle is forgotten first; a loop only asks about its current owner). Every
  // vehicle waiting for an answer is woken: its owner may be the one gone.
  void lost_writers_changed(const dds_liveliness_changed_status_t& st) {
    {
      std::lock_guard<std::mutex> lock(lost_m);
      auto it = std::find(lost.begin(), lost.end(), st.last_publication_handle);
      if (st.alive_count_change < 0 && it == lost.end()) {
        if (lost.size() >= 64) lost.erase(lost.begin());
        lost.push_back(st.last_publication_handle);
      } else if (st.alive_count_change > 0 && it != lost.end()) {
        lost.erase(it);
      }
    }
    for (auto& [id, box] : mailboxes) {
      {
        std::lock_guard<std::mutex> bl(box->m);
        ++box->lost_writer_changes;
      }
      box->cv.notify_all();
    }
  }
  bool writer_lost(dds_instance_handle_t h) {
    std::lock_guard<std::mutex> lock(lost_m);
    return std::find(lost.begin(), lost.end(), h) != lost.end();
  }

  // The authenticated identity behind a writer of `reader` (security off: not authenticated).
  // Remembered per writer: a lockstep controller's answers come at the sample rate. Called
  // under route_m.
  Sender sender_of(dds_entity_t reader, dds_instance_handle_t writer) {
    if (!identities) return {};
    if (auto it = senders.find(writer); it != senders.end()) return it->second;
    Sender s{true, {}, {}, {}};
    if (dds_builtintopic_endpoint_t* ep = dds_get_matched_publication_data(reader, writer)) {
      s = identities->find(ep->participant_key.v);
      dds_builtintopic_free_endpoint(ep);
    }
    if (senders.size() >= 1024) senders.clear();  // bounded: writers come and go
    senders.emplace(writer, s);
    return s;
  }

  // Listens for other servers of our ids; see ServerDomain's constructor.
  void claim() {
    identity.host = host_name();
    identity.pid = static_cast<std::uint32_t>(getpid());
    if (status_reader) {
      struct Seen {
        std::optional<Mailbox::Rival> rival;
        Clock::time_point since;
        int samples = 0;
      };
      std::map<std::string, Seen> seen;
      const auto listen_until = Clock::now() + options.claim_window;
      for (;;) {
        route_statuses();  // what arrived before the listener was set
        const auto now = Clock::now();
        bool any = false;
        for (auto& [id, box] : mailboxes) {
          std::deque<Mailbox::Rival> got;
          {
            std::lock_guard<std::mutex> bl(box->m);
            got.swap(box->rivals);
          }
          Seen& s = seen[id];
          for (auto& r : got) {
            if (!r.alive) {
              s.rival.reset();
              continue;
            }
            const bool same = s.rival && s.rival->identity == r.identity;
            if (!same) s.since = now;
            s.samples = same ? s.samples + 1 : 1;
            s.rival = std::move(r);
          }
          if (!s.rival) continue;
          any = true;
          // Published again since it was found (its history gives one sample): alive. Or its
          // liveliness held for a lease and a half: alive (a server that waits in lockstep
          // publishes nothing, but Cyclone asserts its liveliness).
          if (s.samples >= 2 || now >= s.since + kServerLease * 3 / 2) {
            throw VehicleTaken(
                fmt::format("vehicle '{}' is already served on domain {} by {} (at t = {} s, "
                            "step {}); stop that server first, or serve another vehicle id",
                            id, options.domain, describe(s.rival->identity),
                            sample_instant(s.rival->step, s.rival->sample_period_s), s.rival->step),
                s.rival->identity);
          }
        }
        if (!any && now >= listen_until) break;
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
      }
    }
    identity.claimed_unix_ns = unix_now_ns();
  }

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

ServerDomain::ServerDomain(const DomainOptions& o) : impl_(std::make_unique<Impl>(o)) {}
ServerDomain::~ServerDomain() = default;

const ServerIdentity& ServerDomain::identity() const {
  return impl_->identity;
}
bool ServerDomain::claim_checked() const {
  return impl_->status_reader.has_value();
}
bool ServerDomain::secure() const {
  return impl_->identities.has_value();
}
std::uint32_t ServerDomain::state_readers() const {
  return impl_->state_writer.matched_readers();
}

struct ServerPort::Impl {
  Impl(std::shared_ptr<ServerDomain> shared, const ServerOptions& o)
      : domain_holder(std::move(shared)), d(*domain_holder->impl_), options(o) {
    Mailbox* b = d.mailbox_of(o.vehicle_id);
    if (!b) {
      throw std::invalid_argument(
          fmt::format("vehicle '{}' is not one of this server's vehicles", o.vehicle_id));
    }
    box = b;
  }

  template <typename Msg>
  bool write(const Writer<Msg>& w, const Msg& m, std::uint64_t& failures, const char* topic) {
    const dds_return_t rc = w.try_write(m);
    if (rc == DDS_RETCODE_OK) return true;
    if (write_failures.total() == 0)
      write_failures.first = fmt::format("{}: {}", topic, dds::return_code_text(rc));
    ++failures;
    return false;
  }

  std::shared_ptr<ServerDomain> domain_holder;
  ServerDomain::Impl& d;
  Mailbox* box = nullptr;
  ServerOptions options;
  Sender command_sender, answer_sender;
  dds_instance_handle_t last_answer_writer = 0;
  std::uint64_t seen_lost_writer_changes = 0;
  WriteFailures write_failures;
  bool given_up = false;
};

namespace {
DomainOptions domain_of(const ServerOptions& o) {
  DomainOptions d;
  d.domain = o.domain;
  d.vehicle_ids = {o.vehicle_id};
  d.state_writer_depth = o.state_writer_depth;
  d.actuator_reader_depth = o.actuator_reader_depth;
  d.security = o.security;
  d.claim_window = o.claim_window;
  return d;
}
}  // namespace

ServerPort::ServerPort(std::shared_ptr<ServerDomain> domain, const ServerOptions& o)
    : impl_(std::make_unique<Impl>(std::move(domain), o)) {}

ServerPort::ServerPort(const ServerOptions& o)
    : ServerPort(std::make_shared<ServerDomain>(domain_of(o)), o) {}

ServerPort::~ServerPort() {
  on_answers(nullptr);  // the handler refers to this vehicle's loop: no call of it runs now
  // Given up: leaving the instances alone (the writers are the domain's), the other server's
  // samples keep them alive for every reader.
  if (impl_->given_up) return;
  suspftc_msg_VehicleState state{};
  put_string(state.vehicle_id, impl_->options.vehicle_id);
  impl_->d.state_writer.dispose(state);
  suspftc_msg_ServerStatus status{};
  put_string(status.vehicle_id, impl_->options.vehicle_id);
  impl_->d.status_writer.dispose(status);
}

int ServerPort::write_state(const Sample& s) {
  suspftc_msg_VehicleState m;
  to_msg(s, impl_->options.vehicle_id, impl_->options.sample_period_s, m);
  return impl_->d.state_writer.try_write(m);
}

std::string ServerPort::return_code_text(int rc) {
  return dds::return_code_text(rc);
}

bool ServerPort::write_ack(const CommandAck& ack) {
  suspftc_msg_CommandAck m{};
  to_msg(ack, m);
  return impl_->write(impl_->d.ack_writer, m, impl_->write_failures.ack, "ack");
}

bool ServerPort::write_event(const EventReport& event) {
  suspftc_msg_SimEventMsg m{};
  to_msg(event, m);
  return impl_->write(impl_->d.event_writer, m, impl_->write_failures.event, "event");
}

bool ServerPort::write_status(const ServerStatus& status) {
  suspftc_msg_ServerStatus m{};
  to_msg(status, m);
  const ServerIdentity& id = impl_->d.identity;
  put_string(m.server_host, id.host);
  m.server_pid = id.pid;
  m.server_claimed_unix_ns = id.claimed_unix_ns;
  return impl_->write(impl_->d.status_writer, m, impl_->write_failures.status, "status");
}

const ServerIdentity& ServerPort::identity() const {
  return impl_->d.identity;
}

std::optional<ServerIdentity> ServerPort::rival() {
  Impl& im = *impl_;
  if (!im.d.status_reader || im.given_up) return std::nullopt;
  std::deque<Mailbox::Rival> got;
  {
    std::lock_guard<std::mutex> bl(im.box->m);
    got.swap(im.box->rivals);
  }
  std::optional<ServerIdentity> seen;
  for (auto& r : got) {
    if (r.alive) {
      seen = std::move(r.identity);
    } else {
      seen.reset();
    }
  }
  return seen;  // whatever claim time it names: the caller keeps the vehicle (a forged
                // sample can name any)
}

void ServerPort::give_up() {
  impl_->given_up = true;
}

bool ServerPort::claim_checked() const {
  return impl_->d.status_reader.has_value();
}

const WriteFailures& ServerPort::write_failures() const {
  return impl_->write_failures;
}

std::optional<IncomingCommand> ServerPort::next_command() {
  Impl& im = *impl_;
  std::optional<Mailbox::Command> c;
  {
    std::lock_guard<std::mutex> bl(im.box->m);
    if (im.box->commands.empty()) return std::nullopt;
    c.emplace(std::move(im.box->commands.front()));
    im.box->commands.pop_front();
  }
  im.command_sender = std::move(c->sender);
  return std::move(c->command);
}

const Sender& ServerPort::last_command_sender() const {
  return impl_->command_sender;
}

const Sender& ServerPort::last_answer_sender() const {
  return impl_->answer_sender;
}

bool ServerPort::secure() const {
  return impl_->d.identities.has_value();
}

std::optional<IncomingAnswer> ServerPort::next_answer() {
  Impl& im = *impl_;
  std::lock_guard<std::mutex> bl(im.box->m);
  if (im.box->answers.empty()) return std::nullopt;
  Mailbox::Answer a = std::move(im.box->answers.front());
  im.box->answers.pop_front();
  im.last_answer_writer = a.writer;
  im.answer_sender = std::move(a.sender);
  return std::move(a.answer);
}

std::uint64_t ServerPort::last_answer_writer() const {
  return impl_->last_answer_writer;
}

bool ServerPort::writer_gone(std::uint64_t writer) const {
  return writer != 0 && impl_->d.writer_lost(writer);
}

void ServerPort::wait_for_commands(std::chrono::nanoseconds timeout) {
  Mailbox& b = *impl_->box;
  std::unique_lock<std::mutex> bl(b.m);
  b.cv.wait_for(bl, timeout, [&] { return b.woken || !b.commands.empty(); });
  b.woken = false;
}

bool ServerPort::wait_for_commands_until(Clock::time_point deadline) {
  Mailbox& b = *impl_->box;
  std::unique_lock<std::mutex> bl(b.m);
  const bool woken = b.cv.wait_until(bl, deadline, [&] { return b.woken || !b.commands.empty(); });
  b.woken = false;
  return !woken;
}

void ServerPort::wait_for_answers(std::chrono::nanoseconds timeout) {
  Impl& im = *impl_;
  Mailbox& b = *im.box;
  std::unique_lock<std::mutex> bl(b.m);
  b.cv.wait_for(bl, timeout, [&] {
    return b.woken || !b.answers.empty() || b.lost_writer_changes != im.seen_lost_writer_changes;
  });
  im.seen_lost_writer_changes = b.lost_writer_changes;
  b.woken = false;
}

void ServerPort::on_answers(std::function<bool()> handler) {
  Mailbox& b = *impl_->box;
  std::unique_lock<std::mutex> bl(b.m);
  ++b.handler_change_waits;
  b.cv.wait(bl, [&] { return b.handler_calls == 0; });
  --b.handler_change_waits;
  b.answer_handler = std::move(handler);
}

void ServerPort::hand_answers_over(bool on) {
  Mailbox& b = *impl_->box;
  const std::lock_guard<std::mutex> bl(b.m);
  b.hand_over = on;
}

void ServerPort::wake() {
  Mailbox& b = *impl_->box;
  {
    std::lock_guard<std::mutex> bl(b.m);
    b.woken = true;
  }
  b.cv.notify_all();
}

std::uint32_t ServerPort::state_readers() const {
  return impl_->d.state_writer.matched_readers();
}

}  // namespace suspftc::dds
