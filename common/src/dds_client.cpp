#include <algorithm>
#include <random>
#include <thread>

#include "suspftc/dds/client.hpp"

namespace suspftc::dds {
namespace {
using Clock = std::chrono::steady_clock;
}

ServiceClient::ServiceClient(const ClientOptions& o)
    : options_(o),
      participant_(o.domain),
      state_topic_(participant_, &suspftc_msg_VehicleState_desc, "suspftc/state",
                   TopicKind::kState),
      fault_topic_(participant_, &suspftc_msg_FaultCommand_desc, "suspftc/fault_command",
                   TopicKind::kCommand),
      control_topic_(participant_, &suspftc_msg_ControlCommand_desc, "suspftc/control_command",
                     TopicKind::kCommand),
      ack_topic_(participant_, &suspftc_msg_CommandAck_desc, "suspftc/ack", TopicKind::kAck),
      event_topic_(participant_, &suspftc_msg_SimEventMsg_desc, "suspftc/event", TopicKind::kEvent),
      status_topic_(participant_, &suspftc_msg_ServerStatus_desc, "suspftc/status",
                    TopicKind::kStatus),
      actuator_topic_(participant_, &suspftc_msg_ActuatorCommand_desc, "suspftc/actuator_command",
                      TopicKind::kActuator),
      ack_reader_(participant_, ack_topic_, TopicKind::kAck),
      event_reader_(participant_, event_topic_, TopicKind::kEvent),
      status_reader_(participant_, status_topic_, TopicKind::kStatus),
      fault_writer_(participant_, fault_topic_, TopicKind::kCommand),
      control_writer_(participant_, control_topic_, TopicKind::kCommand),
      actuator_writer_(participant_, actuator_topic_, TopicKind::kActuator),
      state_ws_(participant_),
      // Command ids start at a random point so two runs of a client never confuse acks.
      next_command_id_(std::random_device{}() * 1000003ull + 1) {
  if (o.subscribe_state) {
    state_reader_.emplace(participant_, state_topic_,
                          o.best_effort_state ? TopicKind::kStateBestEffort : TopicKind::kState,
                          o.state_depth);
    state_ws_.attach_reader(state_reader_->get());
  }
}

std::optional<suspftc_msg_ServerStatus> ServiceClient::poll_status() {
  suspftc_msg_ServerStatus st;
  bool valid = false, alive = true;
  while (status_reader_.take_any(st, valid, alive)) {
    if (get_string(st.vehicle_id) != options_.vehicle_id) continue;  // another vehicle's
    if (valid) status_ = st;
    // A server that exits disposes its status (its last sample comes already disposed), and
    // one that died loses its writer: the cached status no longer stands.
    if (!alive) status_.reset();
  }
  return status_;
}

std::vector<suspftc_msg_ServerStatus> ServiceClient::all_statuses(std::chrono::milliseconds wait) {
  std::vector<suspftc_msg_ServerStatus> out;
  const auto deadline = Clock::now() + wait;
  suspftc_msg_ServerStatus st;
  while (Clock::now() < deadline) {
    while (status_reader_.take(st)) {
      const auto id = get_string(st.vehicle_id);
      auto it = std::find_if(out.begin(), out.end(),
                             [&](const auto& s) { return get_string(s.vehicle_id) == id; });
      if (it == out.end()) {
        out.push_back(st);
      } else {
        *it = st;
      }
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return out;
}

std::optional<suspftc_msg_ServerStatus> ServiceClient::wait_for_status(
    std::chrono::milliseconds timeout) {
  const auto deadline = Clock::now() + timeout;
  status_.reset();
  for (;;) {
    if (auto st = poll_status()) return st;
    if (Clock::now() >= deadline) return std::nullopt;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
}

std::optional<suspftc_msg_CommandAck> ServiceClient::await_ack(std::uint64_t id,
                                                               std::chrono::milliseconds timeout) {
  const auto deadline = Clock::now() + timeout;
  suspftc_msg_CommandAck ack;
  for (;;) {
    while (ack_reader_.take(ack)) {
      if (ack.command_id == id && get_string(ack.client_id) == options_.client_id &&
          get_string(ack.vehicle_id) == options_.vehicle_id) {
        return ack;
      }
    }
    if (Clock::now() >= deadline) return std::nullopt;
    std::this_thread::sleep_for(std::chrono::microseconds(200));
  }
}

std::optional<suspftc_msg_CommandAck> ServiceClient::send(suspftc_msg_FaultCommand c,
                                                          std::chrono::milliseconds timeout) {
  const auto start = Clock::now();
  // A volatile command written before the server's reader matches would be lost; and the
  // answer needs the server's ack writer matched to our reader.
  if (!fault_writer_.wait_for_readers(timeout) || !ack_reader_.wait_for_writers(timeout))
    return std::nullopt;
  put_string(c.vehicle_id, options_.vehicle_id);
  put_string(c.client_id, options_.client_id);
  c.command_id = next_command_id_++;
  fault_writer_.write(c);
  const auto left =
      std::chrono::duration_cast<std::chrono::milliseconds>(timeout - (Clock::now() - start));
  return await_ack(c.command_id, std::max(left, std::chrono::milliseconds(0)));
}

std::optional<suspftc_msg_CommandAck> ServiceClient::send(suspftc_msg_ControlCommand c,
                                                          std::chrono::milliseconds timeout) {
  const auto start = Clock::now();
  if (!control_writer_.wait_for_readers(timeout) || !ack_reader_.wait_for_writers(timeout))
    return std::nullopt;
  put_string(c.vehicle_id, options_.vehicle_id);
  put_string(c.client_id, options_.client_id);
  c.command_id = next_command_id_++;
  control_writer_.write(c);
  const auto left =
      std::chrono::duration_cast<std::chrono::milliseconds>(timeout - (Clock::now() - start));
  return await_ack(c.command_id, std::max(left, std::chrono::milliseconds(0)));
}

std::uint64_t ServiceClient::post(suspftc_msg_FaultCommand c) {
  put_string(c.vehicle_id, options_.vehicle_id);
  put_string(c.client_id, options_.client_id);
  c.command_id = next_command_id_++;
  fault_writer_.write(c);
  return c.command_id;
}

std::uint64_t ServiceClient::post(suspftc_msg_ControlCommand c) {
  put_string(c.vehicle_id, options_.vehicle_id);
  put_string(c.client_id, options_.client_id);
  c.command_id = next_command_id_++;
  control_writer_.write(c);
  return c.command_id;
}

std::optional<suspftc_msg_CommandAck> ServiceClient::control(std::string_view verb, double number,
                                                             std::string_view text,
                                                             std::chrono::milliseconds timeout) {
  suspftc_msg_ControlCommand c{};
  put_string(c.verb, verb);
  c.number = number;
  put_string(c.text, text);
  return send(c, timeout);
}

void ServiceClient::send_actuator(std::uint64_t step, std::uint8_t level,
                                  const double (&value)[4]) {
  suspftc_msg_ActuatorCommand c{};
  put_string(c.vehicle_id, options_.vehicle_id);
  put_string(c.controller_id, options_.client_id);
  c.step = step;
  c.level = level;
  for (int i = 0; i < 4; ++i) c.value[i] = value[i];
  actuator_writer_.write(c);
}

std::optional<suspftc_msg_CommandAck> ServiceClient::poll_ack() {
  suspftc_msg_CommandAck ack;
  while (ack_reader_.take(ack)) {
    if (get_string(ack.client_id) == options_.client_id &&
        get_string(ack.vehicle_id) == options_.vehicle_id)
      return ack;
  }
  return std::nullopt;
}

bool ServiceClient::take_state(suspftc_msg_VehicleState& out) {
  if (!state_reader_) return false;
  while (state_reader_->take(out)) {
    if (get_string(out.vehicle_id) == options_.vehicle_id) return true;
  }
  return false;
}

bool ServiceClient::wait_state(suspftc_msg_VehicleState& out, std::chrono::milliseconds timeout) {
  const auto deadline = Clock::now() + timeout;
  for (;;) {
    if (take_state(out)) return true;
    const auto now = Clock::now();
    if (now >= deadline) return false;
    state_ws_.wait(deadline - now);
  }
}

bool ServiceClient::take_event(suspftc_msg_SimEventMsg& out) {
  while (event_reader_.take(out)) {
    if (get_string(out.vehicle_id) == options_.vehicle_id) return true;
  }
  return false;
}

}  // namespace suspftc::dds
