// libFuzzer target: the message -> domain conversion of fault and control commands, on
// arbitrary bytes laid over the wire structs (unterminated strings, NaN, any flag). It must
// return a command or a reason, never throw or crash; accepted fault commands must validate.
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <stdexcept>

#include "suspftc/dds/messages.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  suspftc_msg_FaultCommand f;
  suspftc_msg_ControlCommand c;
  std::memset(&f, 0, sizeof f);
  std::memset(&c, 0, sizeof c);
  std::memcpy(&f, data, size < sizeof f ? size : sizeof f);
  std::memcpy(&c, data, size < sizeof c ? size : sizeof c);
  const suspftc::dds::Parsed pf = suspftc::dds::from_msg(f);
  if (const auto* cmd = std::get_if<suspftc::Command>(&pf)) {
    if (const auto* inject = std::get_if<suspftc::InjectFault>(cmd)) {
      suspftc::FaultSpec spec = inject->spec;
      spec.start_s = 0.0;
      suspftc::validate(spec);  // throws (a finding) if the converter let a bad fault through
    }
  }
  (void)suspftc::dds::from_msg(c);
  return 0;
}
