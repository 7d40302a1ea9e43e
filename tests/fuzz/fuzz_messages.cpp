// libFuzzer target: the message -> domain conversion of every incoming topic (fault, control
// and actuator commands) and of the state and status a client reads, on arbitrary bytes laid
// over the wire structs (unterminated strings, NaN, any flag, any enumeration octet). It must
// return a value or a reason, never throw or crash; what it reads must survive the way back
// (from_msg(to_msg(x)) == x for every command, answer, acknowledgement, event, state and status
// it accepts, value by value, NaN-aware).
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <optional>
#include <stdexcept>
#include <string>

#include "suspftc/dds/messages.hpp"

namespace {

template <typename Msg>
Msg overlay(const std::uint8_t* data, std::size_t size) {
  Msg m;
  std::memset(&m, 0, sizeof m);
  std::memcpy(&m, data, size < sizeof m ? size : sizeof m);
  return m;
}

// Value by value and NaN-aware: the command written to the wire (every byte zeroed first, so
// that padding and the tails of bounded strings compare too), read back, and written again
// must give the same bytes. A field that from_msg dropped or changed, NaN included (its bits
// are copied, not compared with ==), makes the two differ; the kind and header are compared
// as values on top.
template <typename Msg>
void round_trip(const suspftc::IncomingCommand& in) {
  if (!in.body) return;
  Msg once, twice;
  std::memset(&once, 0, sizeof once);
  std::memset(&twice, 0, sizeof twice);
  suspftc::dds::to_msg(in.header, *in.body, once);
  const suspftc::IncomingCommand back = suspftc::dds::from_msg(once);
  if (!back.body || back.body->index() != in.body->index() || !(back.header == in.header))
    throw std::logic_error("a command did not survive its way back to the wire");
  suspftc::dds::to_msg(back.header, *back.body, twice);
  if (std::memcmp(&once, &twice, sizeof once) != 0)
    throw std::logic_error("a command's values changed on their way back to the wire");
}

// The same for the other topics: the value read is written, read back and written again, and
// the two writes must be the same bytes (so every field the reader produced survives, NaN
// bits included). `read` returns the value or nothing (a reason: not a value to send back).
template <typename Msg, typename Read, typename Write>
void stable(const Msg& wire, Read read, Write write, const char* topic) {
  const auto first = read(wire);
  if (!first) return;
  Msg once, twice;
  std::memset(&once, 0, sizeof once);
  std::memset(&twice, 0, sizeof twice);
  write(*first, once);
  const auto back = read(once);
  if (!back) throw std::logic_error(std::string(topic) + ": a value read could not be read back");
  write(*back, twice);
  if (std::memcmp(&once, &twice, sizeof once) != 0)
    throw std::logic_error(std::string(topic) + ": values changed on their way back to the wire");
}

template <typename T>
std::optional<T> value_of(const suspftc::Decoded<T>& d) {
  return d ? std::optional<T>(*d) : std::nullopt;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace suspftc;
  const auto f = overlay<suspftc_msg_FaultCommand>(data, size);
  const IncomingCommand pf = dds::from_msg(f);
  if (pf.body && !is_fault_command(*pf.body))
    throw std::logic_error("fault topic, control command");
  // Header strings are read up to their bound: put them back only when they fit.
  if (pf.header.vehicle_id.size() < 64 && pf.header.client_id.size() < 64)
    round_trip<suspftc_msg_FaultCommand>(pf);
  const auto c = overlay<suspftc_msg_ControlCommand>(data, size);
  const IncomingCommand pc = dds::from_msg(c);
  if (pc.body && is_fault_command(*pc.body)) throw std::logic_error("control topic, fault command");
  if (pc.header.vehicle_id.size() < 64 && pc.header.client_id.size() < 64)
    round_trip<suspftc_msg_ControlCommand>(pc);
  stable(
      overlay<suspftc_msg_ActuatorCommand>(data, size),
      [](const suspftc_msg_ActuatorCommand& m) -> std::optional<IncomingAnswer> {
        IncomingAnswer a = dds::from_msg(m);
        return a.body ? std::optional<IncomingAnswer>(std::move(a)) : std::nullopt;
      },
      [](const IncomingAnswer& a, suspftc_msg_ActuatorCommand& m) {
        dds::to_msg(a.header, *a.body, m);
      },
      "actuator_command");
  stable(
      overlay<suspftc_msg_VehicleState>(data, size),
      [](const suspftc_msg_VehicleState& m) { return value_of(dds::from_msg(m)); },
      [](const StateSample& s, suspftc_msg_VehicleState& m) { dds::to_msg(s, m); }, "state");
  stable(
      overlay<suspftc_msg_ServerStatus>(data, size),
      [](const suspftc_msg_ServerStatus& m) { return value_of(dds::from_msg(m)); },
      [](const ServerStatus& s, suspftc_msg_ServerStatus& m) { dds::to_msg(s, m); }, "status");
  stable(
      overlay<suspftc_msg_CommandAck>(data, size),
      [](const suspftc_msg_CommandAck& m) { return std::optional<CommandAck>(dds::from_msg(m)); },
      [](const CommandAck& a, suspftc_msg_CommandAck& m) { dds::to_msg(a, m); }, "ack");
  stable(
      overlay<suspftc_msg_SimEventMsg>(data, size),
      [](const suspftc_msg_SimEventMsg& m) { return std::optional<EventReport>(dds::from_msg(m)); },
      [](const EventReport& e, suspftc_msg_SimEventMsg& m) { dds::to_msg(e, m); }, "event");
  return 0;
}
