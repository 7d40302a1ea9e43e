#include "suspftc/dds/server.hpp"

#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <mutex>
#include <unordered_map>
#include <vector>

#include "suspftc/dds/messages.hpp"
#include "suspftc/util/sample_time.hpp"

namespace suspftc::dds {

namespace {

// The actuator writers whose liveliness the transport saw lost, fed by Cyclone's listener
// thread (never blocks: one short lock) and read by the loop. Bounded: a long-dead writer's
// handle is forgotten first (the loop only asks about its current owner).
class LostWriters {
 public:
  explicit LostWriters(WaitSet& wake) : wake_(wake) {}
  void changed(const dds_liveliness_changed_status_t& st) {
    {
      std::lock_guard<std::mutex> lock(m_);
      auto it = std::find(lost_.begin(), lost_.end(), st.last_publication_handle);
      if (st.alive_count_change < 0 && it == lost_.end()) {
        if (lost_.size() >= 64) lost_.erase(lost_.begin());
        lost_.push_back(st.last_publication_handle);
      } else if (st.alive_count_change > 0 && it != lost_.end()) {
        lost_.erase(it);
      }
    }
    wake_.trigger();  // a loop waiting for the answer of a writer now gone need not wait on
  }
  bool lost(dds_instance_handle_t h) const {
    std::lock_guard<std::mutex> lock(m_);
    return std::find(lost_.begin(), lost_.end(), h) != lost_.end();
  }
  static void on_changed(dds_entity_t, const dds_liveliness_changed_status_t st, void* arg) {
    static_cast<LostWriters*>(arg)->changed(st);
  }

 private:
  WaitSet& wake_;
  mutable std::mutex m_;
  std::vector<dds_instance_handle_t> lost_;
};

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

}  // namespace

struct ServerPort::Impl {
  explicit Impl(const ServerOptions& o)
      : options(o),
        topics(o.domain, o.security),
        state_writer(topics.participant, topics.state, TopicKind::kState, o.state_writer_depth),
        ack_writer(topics.participant, topics.ack, TopicKind::kAck),
        event_writer(topics.participant, topics.event, TopicKind::kEvent),
        status_writer(topics.participant, topics.status, TopicKind::kStatus),
        fault_reader(topics.participant, topics.fault, TopicKind::kCommand),
        control_reader(topics.participant, topics.control, TopicKind::kCommand),
        actuator_reader(topics.participant, topics.actuator, TopicKind::kActuator,
                        o.actuator_reader_depth),
        waitset(topics.participant),
        actuator_waitset(topics.participant),
        lost_writers(actuator_waitset),
        status_reader(if_permitted<Reader<suspftc_msg_ServerStatus>>(
            topics.participant, topics.status, TopicKind::kStatus, 1, &ignore_own_participant,
            std::chrono::milliseconds{})) {
    dds_listener_t* l = dds_create_listener(&lost_writers);
    dds_lset_liveliness_changed(l, &LostWriters::on_changed);
    const dds_return_t rc = dds_set_listener(actuator_reader.get(), l);
    dds_delete_listener(l);
    check(rc, "dds_set_listener");
    if (o.security.enabled()) identities.emplace(o.security);
    fault_reader.watch_arrivals();
    control_reader.watch_arrivals();
    waitset.attach_reader(fault_reader.get());
    waitset.attach_reader(control_reader.get());
    actuator_waitset.attach_reader(actuator_reader.get());
    claim();
  }
  ~Impl() {
    // The listener points into this object: gone (and any callback finished) before it is.
    dds_set_listener(actuator_reader.get(), nullptr);
  }

  // The other server whose status for this vehicle is waiting, if any (taken; a sample of an
  // instance whose writer is gone or disposed clears it).
  void take_others(std::optional<ServerIdentity>& seen, int& samples,
                   suspftc_msg_ServerStatus& last) {
    suspftc_msg_ServerStatus m{};
    bool valid = false, alive = false;
    while (status_reader->take_any(m, valid, alive)) {
      if (get_string(m.vehicle_id) != options.vehicle_id) continue;
      if (!valid || !alive) {
        seen.reset();
        continue;
      }
      const ServerIdentity other = identity_of(m);
      samples = seen && *seen == other ? samples + 1 : 1;
      seen = other;
      last = m;
    }
  }

  void claim() {
    identity.host = host_name();
    identity.pid = static_cast<std::uint32_t>(getpid());
    if (status_reader) {
      using Clock = std::chrono::steady_clock;
      WaitSet arrivals(topics.participant);
      arrivals.attach_reader(status_reader->get());
      const auto listen_until = Clock::now() + options.claim_window;
      std::optional<ServerIdentity> seen;
      auto seen_since = Clock::now();
      int samples = 0;
      suspftc_msg_ServerStatus last{};
      for (;;) {
        const bool had = seen.has_value();
        take_others(seen, samples, last);
        const auto now = Clock::now();
        if (seen && !had) seen_since = now;
        // Published again since it was found (its history gives one sample): alive. Or its
        // liveliness held for a lease and a half: alive (a server that waits in lockstep
        // publishes nothing, but Cyclone asserts its liveliness).
        if (seen && (samples >= 2 || now >= seen_since + kServerLease * 3 / 2)) {
          throw VehicleTaken(
              fmt::format("vehicle '{}' is already served on domain {} by {} (at t = {} s, step "
                          "{}); stop that server first, or serve another vehicle id",
                          options.vehicle_id, options.domain, describe(*seen),
                          sample_instant(last.step, last.sample_period_s), last.step),
              *seen);
        }
        if (!seen && now >= listen_until) break;
        arrivals.wait(std::chrono::milliseconds(20));
      }
    }
    identity.claimed_unix_ns = unix_now_ns();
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

  // Takes the reader's next sample for this vehicle, if the reader is open (an arrival was
  // seen and it has not been found empty since); `writer`: the writer that sent it.
  template <typename Msg>
  bool take_ours(const Reader<Msg>& r, bool& open, Msg& m, dds_instance_handle_t& writer) {
    if (!open) open = r.may_have_data();
    while (open) {
      if (!r.take(m, writer)) {
        open = false;
        break;
      }
      if (get_string(m.vehicle_id) == options.vehicle_id) return true;
    }
    return false;
  }

  // The authenticated identity behind a writer of `reader` (security off: not authenticated).
  // Remembered per writer: a lockstep controller's answers come at the sample rate.
  Sender sender_of(dds_entity_t reader, dds_instance_handle_t writer) {
    if (!identities) return {};
    if (auto it = senders.find(writer); it != senders.end()) return it->second;
    Sender s{true, {}, {}};
    if (dds_builtintopic_endpoint_t* ep = dds_get_matched_publication_data(reader, writer)) {
      s = identities->find(ep->participant_key.v);
      dds_builtintopic_free_endpoint(ep);
    }
    if (senders.size() >= 1024) senders.clear();  // bounded: writers come and go
    senders.emplace(writer, s);
    return s;
  }

  ServerOptions options;
  DomainTopics topics;  // first, so its participant outlives (and deletes) the endpoints
  Writer<suspftc_msg_VehicleState> state_writer;
  Writer<suspftc_msg_CommandAck> ack_writer;
  Writer<suspftc_msg_SimEventMsg> event_writer;
  Writer<suspftc_msg_ServerStatus> status_writer;
  Reader<suspftc_msg_FaultCommand> fault_reader;
  Reader<suspftc_msg_ControlCommand> control_reader;
  Reader<suspftc_msg_ActuatorCommand> actuator_reader;
  WaitSet waitset;
  WaitSet actuator_waitset;
  LostWriters lost_writers;
  std::optional<IdentityDirectory> identities;  // with security only
  std::unordered_map<dds_instance_handle_t, Sender> senders;
  Sender command_sender, answer_sender;
  dds_instance_handle_t last_answer_writer = 0;
  bool faults_open = false, controls_open = false;
  WriteFailures write_failures;
  suspftc_msg_FaultCommand fault_msg{};
  suspftc_msg_ControlCommand control_msg{};
  suspftc_msg_ActuatorCommand actuator_msg{};
  // Other servers' status, to claim the vehicle id (absent: the permissions do not allow it).
  std::optional<Reader<suspftc_msg_ServerStatus>> status_reader;
  ServerIdentity identity;
  bool given_up = false;
};

ServerPort::ServerPort(const ServerOptions& o) : impl_(std::make_unique<Impl>(o)) {}

ServerPort::~ServerPort() {
  // Given up: deleting the writers only unregisters them; the other server's samples keep
  // the instances alive for every reader.
  if (impl_->given_up) return;
  suspftc_msg_VehicleState state{};
  put_string(state.vehicle_id, impl_->options.vehicle_id);
  impl_->state_writer.dispose(state);
  suspftc_msg_ServerStatus status{};
  put_string(status.vehicle_id, impl_->options.vehicle_id);
  impl_->status_writer.dispose(status);
}

int ServerPort::write_state(const Sample& s) {
  suspftc_msg_VehicleState m;
  to_msg(s, impl_->options.vehicle_id, impl_->options.sample_period_s, m);
  return impl_->state_writer.try_write(m);
}

std::string ServerPort::return_code_text(int rc) {
  return dds::return_code_text(rc);
}

bool ServerPort::write_ack(const CommandAck& ack) {
  suspftc_msg_CommandAck m{};
  to_msg(ack, m);
  return impl_->write(impl_->ack_writer, m, impl_->write_failures.ack, "ack");
}

bool ServerPort::write_event(const EventReport& event) {
  suspftc_msg_SimEventMsg m{};
  to_msg(event, m);
  return impl_->write(impl_->event_writer, m, impl_->write_failures.event, "event");
}

bool ServerPort::write_status(const ServerStatus& status) {
  suspftc_msg_ServerStatus m{};
  to_msg(status, m);
  put_string(m.server_host, impl_->identity.host);
  m.server_pid = impl_->identity.pid;
  m.server_claimed_unix_ns = impl_->identity.claimed_unix_ns;
  return impl_->write(impl_->status_writer, m, impl_->write_failures.status, "status");
}

const ServerIdentity& ServerPort::identity() const {
  return impl_->identity;
}

std::optional<ServerIdentity> ServerPort::rival() {
  Impl& im = *impl_;
  if (!im.status_reader || im.given_up) return std::nullopt;
  std::optional<ServerIdentity> seen;
  int samples = 0;
  suspftc_msg_ServerStatus last{};
  im.take_others(seen, samples, last);
  if (seen && claimed_before(*seen, im.identity)) return seen;
  return std::nullopt;
}

void ServerPort::give_up() {
  impl_->given_up = true;
}

bool ServerPort::claim_checked() const {
  return impl_->status_reader.has_value();
}

const WriteFailures& ServerPort::write_failures() const {
  return impl_->write_failures;
}

std::optional<IncomingCommand> ServerPort::next_command() {
  Impl& im = *impl_;
  dds_instance_handle_t writer = 0;
  if (im.take_ours(im.fault_reader, im.faults_open, im.fault_msg, writer)) {
    im.command_sender = im.sender_of(im.fault_reader.get(), writer);
    return from_msg(im.fault_msg);
  }
  if (im.take_ours(im.control_reader, im.controls_open, im.control_msg, writer)) {
    im.command_sender = im.sender_of(im.control_reader.get(), writer);
    return from_msg(im.control_msg);
  }
  return std::nullopt;
}

const Sender& ServerPort::last_command_sender() const {
  return impl_->command_sender;
}

const Sender& ServerPort::last_answer_sender() const {
  return impl_->answer_sender;
}

bool ServerPort::secure() const {
  return impl_->identities.has_value();
}

std::optional<IncomingAnswer> ServerPort::next_answer() {
  Impl& im = *impl_;
  while (im.actuator_reader.take(im.actuator_msg, im.last_answer_writer)) {
    if (get_string(im.actuator_msg.vehicle_id) == im.options.vehicle_id) {
      im.answer_sender = im.sender_of(im.actuator_reader.get(), im.last_answer_writer);
      return from_msg(im.actuator_msg);
    }
  }
  return std::nullopt;
}

std::uint64_t ServerPort::last_answer_writer() const {
  return impl_->last_answer_writer;
}

bool ServerPort::writer_gone(std::uint64_t writer) const {
  return writer != 0 && impl_->lost_writers.lost(writer);
}

void ServerPort::wait_for_commands(std::chrono::nanoseconds timeout) {
  impl_->waitset.wait(timeout);
}

void ServerPort::wait_for_answers(std::chrono::nanoseconds timeout) {
  impl_->actuator_waitset.wait(timeout);
}

void ServerPort::wake() {
  impl_->waitset.trigger();
}

std::uint32_t ServerPort::state_readers() const {
  return impl_->state_writer.matched_readers();
}

}  // namespace suspftc::dds
