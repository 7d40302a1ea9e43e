#include "suspftc/dds/client.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <map>
#include <random>

#include "suspftc/dds/messages.hpp"

namespace suspftc::dds {
namespace {
using Clock = std::chrono::steady_clock;

std::chrono::milliseconds left_of(Clock::time_point start, std::chrono::milliseconds timeout) {
  const auto left =
      std::chrono::duration_cast<std::chrono::milliseconds>(timeout - (Clock::now() - start));
  return std::max(left, std::chrono::milliseconds(0));
}
}  // namespace

struct ServiceClient::Impl {
  explicit Impl(const ClientOptions& o)
      : options(o),
        topics(o.domain, o.security),
        // Secure, each only if the identity's permissions allow it (always without security).
        ack_reader(if_permitted<Reader<suspftc_msg_CommandAck>>(topics.participant, topics.ack,
                                                                TopicKind::kAck)),
        event_reader(if_permitted<Reader<suspftc_msg_SimEventMsg>>(topics.participant, topics.event,
                                                                   TopicKind::kEvent)),
        status_reader(if_permitted<Reader<suspftc_msg_ServerStatus>>(
            topics.participant, topics.status, TopicKind::kStatus)),
        // The commands in the vehicle's partition: the permissions may grant it for some
        // vehicles only, and the vehicle's server reads there.
        partition{vehicle_partition(o.vehicle_id)},
        fault_writer(if_permitted<Writer<suspftc_msg_FaultCommand>>(
            topics.participant, topics.fault, TopicKind::kCommand, partition)),
        control_writer(if_permitted<Writer<suspftc_msg_ControlCommand>>(
            topics.participant, topics.control, TopicKind::kCommand, partition)),
        state_ws(topics.participant),
        ack_ws(topics.participant),
        // Command ids start at a random point so two runs of a client never confuse acks.
        next_command_id(std::random_device{}() * 1000003ull + 1) {
    if (o.subscribe_state) {
      state_reader.emplace(topics.participant, topics.state,
                           o.best_effort_state ? TopicKind::kStateBestEffort : TopicKind::kState,
                           o.best_effort_state ? o.best_effort_depth : o.state_depth);
      state_ws.attach_reader(state_reader->get());
    }
    if (ack_reader) ack_ws.attach_reader(ack_reader->get());
  }

  void count_malformed(const std::string& reason) {
    if (malformed.count++ == 0) malformed.first_reason = reason;
  }
  bool take_state(StateSample& out) {
    if (!state_reader) return false;
    while (state_reader->take(state_msg)) {
      if (!ours(get_string(state_msg.vehicle_id))) continue;
      Decoded<StateSample> s = from_msg(state_msg);
      if (!s) {
        count_malformed(fmt::format("state step {}: {}", state_msg.step, s.error()));
        continue;
      }
      out = std::move(s.value());
      return true;
    }
    return false;
  }
  bool ours(std::string_view vehicle) const { return vehicle == options.vehicle_id; }
  // Takes every waiting status. Each valid one goes to `each` (its vehicle id, the status);
  // this vehicle's also becomes the cached status, and its writer's participant the server.
  // A server that exits disposes its status (its last sample comes already disposed), and one
  // that died loses its writer: `gone` is told, and this vehicle's cache no longer stands.
  template <typename Each, typename Gone>
  void take_statuses(Each each, Gone gone) {
    suspftc_msg_ServerStatus m;
    bool valid = false, alive = true;
    dds_instance_handle_t writer = 0;
    if (!status_reader) return;  // not permitted: no server is ever seen
    while (status_reader->take_any(m, valid, alive, &writer)) {
      const std::string id(get_string(m.vehicle_id));
      if (valid) {
        Decoded<ServerStatus> st = from_msg(m);
        if (st) {
          if (ours(id)) {
            status = st.value();
            if (auto p = writer_participant(status_reader->get(), writer)) server = *p;
          }
          each(id, std::move(st.value()));
        } else {
          count_malformed("status: " + st.error());
        }
      }
      if (!alive) {
        if (ours(id)) {
          status.reset();
          server.reset();
        }
        gone(id);
      }
    }
  }
  std::optional<ServerStatus> poll_status() {
    take_statuses([](const std::string&, ServerStatus&&) {}, [](const std::string&) {});
    return status;
  }
  // Waits until every endpoint in `eps` ({entity, is_writer}) matches an endpoint of this
  // vehicle's server, which its status names; false at the deadline. Not a matched count: on a
  // domain with several servers, a command written when only another vehicle's server had
  // matched would never reach this vehicle's (a volatile topic: a reader that matches later
  // does not get it). Without a status reader (never, with the project's permissions), the
  // count is all there is. It sleeps on a waitset until a status arrives or a match of one of
  // `eps` changes, and looks again.
  bool wait_matched_to_server(std::initializer_list<std::pair<dds_entity_t, bool>> eps,
                              Clock::time_point deadline) {
    WaitSet ws(topics.participant);
    if (status_reader) ws.attach_reader(status_reader->get());
    for (const auto& [entity, is_writer] : eps) ws.attach_matches(entity, is_writer);
    for (;;) {
      poll_status();
      const bool all = std::all_of(eps.begin(), eps.end(), [&](const auto& e) {
        if (!status_reader) return matched_count(e.first, e.second) > 0;
        return server && matches_participant(e.first, e.second, *server);
      });
      if (all) return true;
      const auto now = Clock::now();
      if (now >= deadline) return false;
      ws.wait(deadline - now);
    }
  }
  // A waitset on the status topic alone (the status and fleet waits).
  WaitSet status_waitset() {
    WaitSet ws(topics.participant);
    if (status_reader) ws.attach_reader(status_reader->get());
    return ws;
  }
  CommandHeader header() { return {options.vehicle_id, next_command_id++, options.client_id}; }
  NotPermitted not_permitted(const Topic& t, bool publish) const {
    // A command topic is granted per vehicle (its partition): say which vehicle was refused.
    const bool command =
        publish && (t.kind() == TopicKind::kCommand || t.kind() == TopicKind::kActuator);
    return NotPermitted(fmt::format(
        "identity '{}' may not {} {}{}: its DDS permissions ({}) do not grant it",
        options.security.identity, publish ? "publish" : "subscribe to", t.name(),
        command ? fmt::format(" for vehicle '{}' (partition {})", options.vehicle_id, partition[0])
                : std::string(),
        options.security.dir));
  }
  // The writer a command travels on; throws NotPermitted when this identity has none.
  template <typename W>
  const W& need(const std::optional<W>& w, const Topic& t) const {
    if (!w) throw not_permitted(t, true);
    return *w;
  }
  const Reader<suspftc_msg_CommandAck>& acks() const {
    if (!ack_reader) throw not_permitted(topics.ack, false);
    return *ack_reader;
  }
  // A command on its topic (fault or control); returns its id.
  std::uint64_t write(const Command& c) {
    return is_fault_command(c) ? write_on(fault_writer, topics.fault, c)
                               : write_on(control_writer, topics.control, c);
  }
  template <typename Msg>
  std::uint64_t write_on(const std::optional<Writer<Msg>>& writer, const Topic& t,
                         const Command& c) {
    const auto& w = need(writer, t);
    const CommandHeader h = header();
    Msg m;
    to_msg(h, c, m);
    w.write(m);
    return h.command_id;
  }

  ClientOptions options;
  DomainTopics topics;  // first, so its participant outlives (and deletes) the endpoints
  // on_state's handler; declared before the reader, so that the reader (and its listener) is
  // deleted first.
  std::function<void(const StateSample&)> state_handler;
  std::optional<Reader<suspftc_msg_VehicleState>> state_reader;
  std::optional<Reader<suspftc_msg_CommandAck>> ack_reader;
  std::optional<Reader<suspftc_msg_SimEventMsg>> event_reader;
  std::optional<Reader<suspftc_msg_ServerStatus>> status_reader;
  Partitions partition;  // the vehicle's command partition (one name)
  std::optional<Writer<suspftc_msg_FaultCommand>> fault_writer;
  std::optional<Writer<suspftc_msg_ControlCommand>> control_writer;
  // Only a controller has one (made at its first use): its liveliness lease makes the
  // participant assert itself every 80 % of the lease, which a recorder or a dashboard need not do.
  std::optional<Writer<suspftc_msg_ActuatorCommand>> actuator_writer;
  const Writer<suspftc_msg_ActuatorCommand>& actuator() {
    if (!actuator_writer) {
      actuator_writer.emplace(topics.participant, topics.actuator, TopicKind::kActuator, partition,
                              1000, &set_controller_lease, options.controller_lease);
    }
    return *actuator_writer;
  }
  WaitSet state_ws;
  WaitSet ack_ws;  // on the ack reader, when there is one
  std::uint64_t next_command_id;
  std::optional<ServerStatus> status;
  std::optional<dds_guid_t> server;  // the participant whose status writer speaks for the vehicle
  MalformedCount malformed;
  suspftc_msg_VehicleState state_msg{};  // the receive buffer (large: not on the stack)
};

ServiceClient::ServiceClient(const ClientOptions& o) : impl_(std::make_unique<Impl>(o)) {}
ServiceClient::~ServiceClient() = default;
ServiceClient::ServiceClient(ServiceClient&&) noexcept = default;
ServiceClient& ServiceClient::operator=(ServiceClient&&) noexcept = default;

const ClientOptions& ServiceClient::options() const {
  return impl_->options;
}
const MalformedCount& ServiceClient::malformed() const {
  return impl_->malformed;
}

std::optional<ServerStatus> ServiceClient::poll_status() {
  return impl_->poll_status();
}

void ServiceClient::poll_fleet(std::map<std::string, ServerStatus>& fleet) {
  impl_->take_statuses([&](const std::string& id, ServerStatus&& st) { fleet[id] = std::move(st); },
                       [&](const std::string& id) { fleet.erase(id); });
}

std::vector<ServerStatus> ServiceClient::all_statuses(std::chrono::milliseconds wait) {
  std::map<std::string, ServerStatus> fleet;
  WaitSet ws = impl_->status_waitset();
  const auto deadline = Clock::now() + wait;
  for (;;) {
    poll_fleet(fleet);
    const auto now = Clock::now();
    if (now >= deadline) break;
    ws.wait(deadline - now);  // every status that arrives within the window
  }
  std::vector<ServerStatus> out;
  for (auto& [id, st] : fleet) out.push_back(std::move(st));
  return out;
}

std::optional<ServerStatus> ServiceClient::wait_for_status(std::chrono::milliseconds timeout) {
  WaitSet ws = impl_->status_waitset();
  const auto deadline = Clock::now() + timeout;
  impl_->status.reset();
  for (;;) {
    if (auto st = poll_status()) return st;
    const auto now = Clock::now();
    if (now >= deadline) return std::nullopt;
    ws.wait(deadline - now);
  }
}

std::optional<CommandResult> ServiceClient::await_ack(std::uint64_t id,
                                                      std::chrono::milliseconds timeout) {
  Impl& im = *impl_;
  const auto deadline = Clock::now() + timeout;
  suspftc_msg_CommandAck m;
  for (;;) {
    // Every waiting ack is taken (another command's, another client's: dropped), so the
    // waitset sleeps until the next one arrives.
    while (im.acks().take(m)) {
      if (m.command_id == id && get_string(m.client_id) == im.options.client_id &&
          im.ours(get_string(m.vehicle_id))) {
        return from_msg(m).result;
      }
    }
    const auto now = Clock::now();
    if (now >= deadline) return std::nullopt;
    im.ack_ws.wait(deadline - now);
  }
}

std::optional<CommandResult> ServiceClient::send(const Command& c,
                                                 std::chrono::milliseconds timeout) {
  Impl& im = *impl_;
  const auto start = Clock::now();
  // A volatile command written before the server's reader matches would be lost; and the
  // answer needs the server's ack writer matched to our reader.
  const dds_entity_t writer = is_fault_command(c)
                                  ? im.need(im.fault_writer, im.topics.fault).get()
                                  : im.need(im.control_writer, im.topics.control).get();
  if (!im.wait_matched_to_server({{writer, true}, {im.acks().get(), false}}, start + timeout))
    return std::nullopt;
  const std::uint64_t id = im.write(c);
  return await_ack(id, left_of(start, timeout));
}

std::uint64_t ServiceClient::post(const Command& c) {
  return impl_->write(c);
}

bool ServiceClient::can_send(const Command& c) const {
  return is_fault_command(c) ? impl_->fault_writer.has_value() : impl_->control_writer.has_value();
}

void ServiceClient::send_actuator(std::uint64_t step, const ExternalCommand& command) {
  Impl& im = *impl_;
  suspftc_msg_ActuatorCommand m{};
  to_msg(AnswerHeader{im.options.vehicle_id, im.options.client_id, step}, command, m);
  im.actuator().write(m);
}

bool ServiceClient::wait_for_actuator_reader(std::chrono::milliseconds timeout) {
  return impl_->wait_matched_to_server({{impl_->actuator().get(), true}}, Clock::now() + timeout);
}

std::string ServiceClient::actuator_qos_problem() {
  return incompatible_qos_text(impl_->actuator().get());
}

std::optional<CommandAck> ServiceClient::poll_ack() {
  Impl& im = *impl_;
  suspftc_msg_CommandAck m;
  if (!im.ack_reader) return std::nullopt;
  while (im.ack_reader->take(m)) {
    if (get_string(m.client_id) == im.options.client_id && im.ours(get_string(m.vehicle_id)))
      return from_msg(m);
  }
  return std::nullopt;
}

bool ServiceClient::wait_for_state_writer(std::chrono::milliseconds timeout) {
  return impl_->state_reader && impl_->wait_matched_to_server({{impl_->state_reader->get(), false}},
                                                              Clock::now() + timeout);
}

bool ServiceClient::wait_for_event_writer(std::chrono::milliseconds timeout) {
  return impl_->event_reader && impl_->wait_matched_to_server({{impl_->event_reader->get(), false}},
                                                              Clock::now() + timeout);
}

bool ServiceClient::take_state(StateSample& out) {
  return impl_->take_state(out);
}

void ServiceClient::on_state(std::function<void(const StateSample&)> handler) {
  Impl& im = *impl_;
  if (!im.state_reader) throw im.not_permitted(im.topics.state, false);
  dds_listener_t* l = nullptr;
  const bool install = static_cast<bool>(handler);
  if (install) {
    im.state_handler = std::move(handler);
    l = dds_create_listener(&im);  // the Impl stays put when the client moves
    dds_lset_data_available(l, [](dds_entity_t, void* arg) {
      auto& in = *static_cast<Impl*>(arg);
      StateSample s;
      while (in.take_state(s)) in.state_handler(s);
    });
  }
  const dds_return_t rc = dds_set_listener(im.state_reader->get(), l);
  if (l) dds_delete_listener(l);
  check(rc, "dds_set_listener");
  if (!install) im.state_handler = nullptr;
}

bool ServiceClient::wait_state(StateSample& out, std::chrono::milliseconds timeout) {
  const auto deadline = Clock::now() + timeout;
  for (;;) {
    if (take_state(out)) return true;
    const auto now = Clock::now();
    if (now >= deadline) return false;
    impl_->state_ws.wait(deadline - now);
  }
}

bool ServiceClient::take_event(EventReport& out) {
  Impl& im = *impl_;
  suspftc_msg_SimEventMsg m;
  if (!im.event_reader) return false;
  while (im.event_reader->take(m)) {
    if (im.ours(get_string(m.vehicle_id))) {
      out = from_msg(m);
      return true;
    }
  }
  return false;
}

}  // namespace suspftc::dds
