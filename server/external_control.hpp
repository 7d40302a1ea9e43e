#pragma once
// External mode for one vehicle: the arbiter's decisions (arbiter.hpp) wired to the server's
// DDS port and the World. At an exchange point it waits for the owner's answer, applies it,
// refuses the others on the ack topic and, on a trip or the timeout, hands the vehicle back to
// the internal cascade. Outside external mode it refuses every answer, so that a controller
// that comes back late learns it lost the vehicle instead of talking to no one.
#include <atomic>
#include <chrono>
#include <cstdint>

#include "arbiter.hpp"
#include "rejection_log.hpp"
#include "suspftc/dds/server.hpp"
#include "suspftc/service/world.hpp"

namespace suspftc {

class ExternalControl {
 public:
  ExternalControl(const ControllerArbiter::Settings& settings, dds::ServerPort& port, World& world,
                  RejectionLog& rejections);
  // The current sample is an exchange point and awaits an external answer: waits for it until
  // `answer_by`. True when the vehicle fell back to the internal smc (the caller publishes the
  // status); otherwise the answer was applied or, not within the budget, the last command
  // holds.
  bool await(std::chrono::steady_clock::time_point answer_by);
  // Not in external mode: refuse the answers that arrived.
  void refuse_answers();
  // A wait for an answer ends when `stop` becomes true (the daemon's signal flag).
  void stop_waiting_when(const std::atomic<bool>& stop) { stop_ = &stop; }
  const ControllerArbiter& arbiter() const { return arbiter_; }

 private:
  void refuse(const AnswerHeader& answer, const std::string& reason);
  // The next answer whose sender may drive (secure: the controller role, whatever the DDS
  // permissions let through; the arbiter never hears of the others); the others are refused
  // with an ack on the way.
  std::optional<IncomingAnswer> next_answer();

  ControllerArbiter arbiter_;
  dds::ServerPort& port_;
  World& world_;
  RejectionLog& rejections_;
  std::uint64_t owner_writer_ = 0;  // the transport's id of the owner's writer (0: none)
  const std::atomic<bool>* stop_ = nullptr;
};

}  // namespace suspftc
