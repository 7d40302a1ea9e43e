#include "rejection_log.hpp"

#include <spdlog/spdlog.h>

#include "suspftc/util/log_text.hpp"

namespace suspftc {

void RejectionLog::log(std::string_view what, std::uint64_t id, std::string_view client,
                       const std::string& reason) {
  if (logged_.size() >= kMaxReasons || !logged_.insert(reason).second) return;
  spdlog::warn(
      "{} command {} from '{}' rejected: {} (further rejections for this reason are only "
      "counted)",
      what, id, log_safe(client), log_safe(reason, 2 * kLogTextMax));
}

}  // namespace suspftc
