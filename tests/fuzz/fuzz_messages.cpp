// libFuzzer target: the message -> domain conversion of every incoming topic (fault, control
// and actuator commands) and of the state and status a client reads, on arbitrary bytes laid
// over the wire structs (unterminated strings, NaN, any flag, any enumeration octet). It must
// return a value or a reason, never throw or crash; what it reads must survive the way back
// (from_msg(to_msg(x)) == x for every command it accepts, value by value, NaN-aware).
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <stdexcept>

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
  (void)dds::from_msg(overlay<suspftc_msg_ActuatorCommand>(data, size));
  (void)dds::from_msg(overlay<suspftc_msg_VehicleState>(data, size));
  (void)dds::from_msg(overlay<suspftc_msg_ServerStatus>(data, size));
  (void)dds::from_msg(overlay<suspftc_msg_CommandAck>(data, size));
  (void)dds::from_msg(overlay<suspftc_msg_SimEventMsg>(data, size));
  return 0;
}
