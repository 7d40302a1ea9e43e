#pragma once
// The log of refused commands and answers: each distinct reason is logged once, then only
// counted (in the status), so that a flood of bad commands cannot flood the log. The set of
// reasons logged is bounded.
#include <cstdint>
#include <string>
#include <string_view>
#include <unordered_set>

namespace suspftc {

class RejectionLog {
 public:
  // what: "fault", "control" or "actuator"; id: the command id (the step, for an answer).
  void log(std::string_view what, std::uint64_t id, std::string_view client,
           const std::string& reason);

 private:
  static constexpr std::size_t kMaxReasons = 1000;
  std::unordered_set<std::string> logged_;
};

}  // namespace suspftc
