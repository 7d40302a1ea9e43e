#pragma once
// Sim times as the sample instants they are. t_k = k * Ts is a double such as
// 0.49920000000000003 for k = 4992, Ts = 1e-4; printed, it is "0.4992": as many decimals as
// the sample period has (1e-4 s -> 4, 0.00025 s -> 5, 0.5 s -> 1).
#include <cstdint>
#include <string>

namespace suspftc {

// "0.4992" for (4992, 1e-4).
std::string sample_instant(std::uint64_t step, double sample_period_s);
// A time that may or may not be a sample instant (a user's "--at 0.49925"): the sample
// instant's text when it is one (within 1e-9 of a period), its shortest round-trip form
// otherwise.
std::string sim_time_text(double t_s, double sample_period_s);

}  // namespace suspftc
