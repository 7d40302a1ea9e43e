#pragma once
// Cyclone's own log (warnings and errors: a peer's failed security handshake, say), handed to
// the process's logger instead of written to stderr as it comes: the caller escapes and
// rate-limits it like any other text from outside (util/log_text.hpp).
#include <string_view>

namespace suspftc::dds {

// `write` gets each message without its line end, on whichever thread Cyclone logs from (it
// must be thread-safe). Null: Cyclone's default sink again.
using LogWrite = void (*)(std::string_view message);
void route_cyclone_log(LogWrite write);

}  // namespace suspftc::dds
