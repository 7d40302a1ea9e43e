#include "dds_vehicle_port.hpp"

#include <spdlog/spdlog.h>

namespace suspftc {

void DdsVehiclePort::check_claim() {
  // The incumbent keeps its vehicle: a server that holds one never gives it up to a status
  // that claims it, whatever time that status says it claimed at. A status sample is no
  // proof (without security anyone may write one; a forged server_claimed_unix_ns = 1 used to
  // stop this server with exit 4), and a real rival that started at once is told apart by
  // nothing a sample can carry that a forger could not. A newcomer is refused at its start
  // (ServerDomain's claim); here the other server is only logged, rate-limited, and this one
  // serves on.
  const std::optional<ServerIdentity> other = port_.rival();
  if (!other) return;
  const auto d = claim_log_.admit("rival", std::chrono::steady_clock::now());
  if (const std::string more = LogLimiter::summary(d); !more.empty())
    spdlog::warn("another server's status for vehicle '{}': {}", vehicle_id_, more);
  if (!d.log) return;
  spdlog::warn(
      "vehicle '{}' is also claimed on domain {} by a status naming {}: this server ({}) holds "
      "it and serves on (a server that starts while this one serves is refused; a forged "
      "status changes nothing here)",
      vehicle_id_, domain_, log_safe(describe(*other)), describe(port_.identity()));
}

}  // namespace suspftc
