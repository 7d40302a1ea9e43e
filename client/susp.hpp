#pragma once
// Shared pieces of the susp subcommands.
#include <chrono>
#include <string>

#include "suspftc/dds/client.hpp"

namespace suspftc::cli {

// Exit codes, documented in the README.
inline constexpr int kOk = 0;
inline constexpr int kUsage = 2;
inline constexpr int kRejected = 3;
inline constexpr int kNoServer = 4;

struct CommonOptions {
  int domain = 0;
  std::string vehicle = "car1";
  double timeout_s = 5.0;  // how long to wait for a server
  bool json = false;
  std::chrono::milliseconds timeout() const {
    return std::chrono::milliseconds(static_cast<long>(timeout_s * 1000.0));
  }
};

dds::ServiceClient make_client(const CommonOptions& o, const std::string& role,
                               bool subscribe_state, bool best_effort_state = false);

int run_dash(const CommonOptions& o, double refresh_hz);
int run_control(const CommonOptions& o, const std::string& law, const std::string& level,
                const std::string& scenario, double skyhook_n_s_m);
int run_record(const CommonOptions& o, const std::string& out, double for_s);

}  // namespace suspftc::cli
