#pragma once
// External mode for one vehicle: the arbiter's decisions (arbiter.hpp) wired to the server's
// DDS port and the World. At an exchange point it waits for the owner's answer, applies it,
// refuses the others on the ack topic and, on a trip or the timeout, hands the vehicle back to
// the internal cascade. Outside external mode it refuses every answer, so that a controller
// that comes back late learns it lost the vehicle instead of talking to no one.
#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>

#include "arbiter.hpp"
#include "rejection_log.hpp"
#include "suspftc/service/world.hpp"
#include "vehicle_port.hpp"

namespace suspftc {

class ExternalControl {
 public:
  using Now = std::function<std::chrono::steady_clock::time_point()>;
  // `clock`: the clock of every time below (empty: the daemon's, now()).
  ExternalControl(const ControllerArbiter::Settings& settings, VehiclePort& port, World& world,
                  RejectionLog& rejections, Now clock = {});
  // The current sample is an exchange point and awaits an external answer: waits for it until
  // `answer_by`. True when the vehicle fell back to the internal smc (the caller publishes the
  // status); otherwise the answer was applied or, not within the budget, the last command
  // holds.
  bool await(std::chrono::steady_clock::time_point answer_by);
  // The clock of every time above and of the arbiter's silence: the steady clock less the
  // daemon's own stalls (stall_watch.hpp), so that a SIGSTOP of the server is not counted as
  // the controller's silence. Given a clock of its own (a test's), that one, and the daemon's
  // stalls are not asked about: a loaded test machine's stall would hide the silence counted.
  std::chrono::steady_clock::time_point now() const;
  // The same wait in parts, for a loop that does not block in it (lockstep: whichever thread
  // holds the vehicle when an answer arrives completes the sample; ControllerArbiter's
  // begin_wait). begin_await at the exchange point returns when the wait gives up;
  // try_complete, at every arrival and before every wait, returns await's result once the
  // answer was applied or the owner's writer is gone, nothing while still waiting; expire
  // returns it when the wait gave up (the give-up time passed, or the daemon stops).
  std::chrono::steady_clock::time_point begin_await(
      std::chrono::steady_clock::time_point answer_by);
  std::optional<bool> try_complete();
  bool expire();
  // Not in external mode: refuse the answers that arrived.
  void refuse_answers();
  // A wait for an answer ends when `stop` becomes true (the daemon's signal flag).
  void stop_waiting_when(const std::atomic<bool>& stop) { stop_ = &stop; }
  bool stopping() const { return stop_ && stop_->load(); }
  const ControllerArbiter& arbiter() const { return arbiter_; }

 private:
  void refuse(const AnswerHeader& answer, const std::string& reason);
  // The next answer whose sender may drive (secure: the controller role, whatever the DDS
  // permissions let through; the arbiter never hears of the others); the others are refused
  // with an ack on the way.
  std::optional<IncomingAnswer> next_answer();
  // An outcome of the arbiter's wait as await returns it: on a fallback, logged and handed to
  // the internal controller.
  bool conclude(ControllerArbiter::Outcome outcome);

  Now now_;
  ControllerArbiter arbiter_;
  ControllerArbiter::Loop loop_;  // the port and the World, as the arbiter sees them
  VehiclePort& port_;
  World& world_;
  RejectionLog& rejections_;
  std::uint64_t owner_writer_ = 0;  // the transport's id of the owner's writer (0: none)
  const std::atomic<bool>* stop_ = nullptr;
};

}  // namespace suspftc
