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

#include "server_domain.hpp"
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

// The command topics' partitions of these vehicles (vehicle_partition): a command for another
// vehicle never reaches this server, and DDS Security checks an identity's right to command a
// vehicle as its right to publish in that partition.
Partitions command_partitions(const std::vector<std::string>& vehicle_ids) {
  Partitions p;
  for (const auto& id : vehicle_ids) p.push_back(vehicle_partition(id));
  return p;
}

}  // namespace

ServerDomain::Impl::Impl(const DomainOptions& o)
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

ServerDomain::Impl::~Impl() {
  // The listeners point into this object: gone (and any callback finished) before it is.
  dds_set_listener(actuator_reader.get(), nullptr);
  dds_set_listener(fault_reader.get(), nullptr);
  dds_set_listener(control_reader.get(), nullptr);
  if (status_reader) dds_set_listener(status_reader->get(), nullptr);
}

void ServerDomain::Impl::listen(dds_entity_t reader, bool liveliness) {
  dds_listener_t* l = dds_create_listener(this);
  dds_lset_data_available(l, &Impl::on_data);
  if (liveliness) dds_lset_liveliness_changed(l, &Impl::on_liveliness);
  const dds_return_t rc = dds_set_listener(reader, l);
  dds_delete_listener(l);
  check(rc, "dds_set_listener");
}

void ServerDomain::Impl::on_data(dds_entity_t reader, void* arg) {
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

void ServerDomain::Impl::on_liveliness(dds_entity_t, const dds_liveliness_changed_status_t st,
                                       void* arg) {
  auto& d = *static_cast<Impl*>(arg);
  d.lost_writers_changed(st);
}

Mailbox* ServerDomain::Impl::mailbox_of(std::string_view id) {
  auto it = mailboxes.find(std::string(id));
  return it == mailboxes.end() ? nullptr : it->second.get();
}

template <typename Msg>
void ServerDomain::Impl::deliver(const Msg& m, dds_entity_t reader, dds_instance_handle_t writer) {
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

void ServerDomain::Impl::route_commands() {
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

void ServerDomain::Impl::route_answers() {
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
        Mailbox::Answer a{from_msg(actuator_msg), sender_of(actuator_reader.get(), writer), writer};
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

void ServerDomain::Impl::route_statuses() {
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

void ServerDomain::Impl::lost_writers_changed(const dds_liveliness_changed_status_t& st) {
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

bool ServerDomain::Impl::writer_lost(dds_instance_handle_t h) {
  std::lock_guard<std::mutex> lock(lost_m);
  return std::find(lost.begin(), lost.end(), h) != lost.end();
}

Sender ServerDomain::Impl::sender_of(dds_entity_t reader, dds_instance_handle_t writer) {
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

void ServerDomain::Impl::claim() {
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

}  // namespace suspftc::dds
