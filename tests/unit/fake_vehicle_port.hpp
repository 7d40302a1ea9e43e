#pragma once
// An in-memory VehiclePort (server/vehicle_port.hpp) for the vehicle's units without DDS:
// the test queues commands and answers with their senders, and reads back what the vehicle
// wrote, in order. Single-threaded: the waits return at once, after `on_wait` (the world
// outside: a controller that answers, a signal) had its turn.
//
// Its time (now(), the node's clock in the tests) moves on only in a wait that nothing ends:
// by the wait's whole timeout, or to its deadline. So every deadline, budget and timeout of
// the node passes in no wall-clock time, and a test bounds a run by what happens in it.
#include <algorithm>
#include <chrono>
#include <deque>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "vehicle_port.hpp"

namespace suspftc {

class FakeVehiclePort final : public VehiclePort {
 public:
  using Clock = std::chrono::steady_clock;

  void push_command(IncomingCommand c, Sender from = {}) {
    commands_.emplace_back(std::move(c), std::move(from));
  }
  void push_answer(IncomingAnswer a, Sender from = {}, std::uint64_t writer = 1) {
    answers_.push_back({std::move(a), std::move(from), writer});
  }
  Clock::time_point now() const { return now_; }

  // What the vehicle wrote, each in order; `trace` interleaves them: 's'tate, 'a'ck, 'e'vent,
  // 'S'tatus.
  std::vector<Sample> states;
  std::vector<CommandAck> acks;
  std::vector<EventReport> events;
  std::vector<ServerStatus> statuses;
  std::string trace;
  std::vector<std::uint64_t> gone_writers;
  std::function<void()> on_wait;                // at every wait, first
  std::function<void(const Sample&)> on_state;  // at every state written, after it
  int answer_waits = 0;
  int wakes = 0;
  // An answer that arrives while the vehicle hands its answers over goes to the handler
  // (on_answers), as the transport's receive thread does; false: to the waiting loop.
  bool deliver_to_handler = true;
  int handled = 0;  // deliveries the handler took

  int write_state(const Sample& s) override {
    states.push_back(s);
    trace += 's';
    if (on_state) on_state(s);
    return 0;
  }
  std::string return_code_text(int rc) const override { return "code " + std::to_string(rc); }
  bool write_ack(const CommandAck& ack) override {
    acks.push_back(ack);
    trace += 'a';
    return true;
  }
  bool write_event(const EventReport& event) override {
    events.push_back(event);
    trace += 'e';
    return true;
  }
  bool write_status(const ServerStatus& status) override {
    statuses.push_back(status);
    trace += 'S';
    return true;
  }
  void check_claim() override {}  // nobody else serves the vehicle in memory
  std::uint64_t write_failures_total() const override { return 0; }

  std::optional<IncomingCommand> next_command() override {
    if (commands_.empty()) return std::nullopt;
    auto [c, from] = std::move(commands_.front());
    commands_.pop_front();
    command_sender_ = std::move(from);
    return std::move(c);
  }
  const Sender& last_command_sender() const override { return command_sender_; }
  std::optional<IncomingAnswer> next_answer() override {
    if (answers_.empty()) return std::nullopt;
    QueuedAnswer a = std::move(answers_.front());
    answers_.pop_front();
    answer_sender_ = std::move(a.from);
    answer_writer_ = a.writer;
    return std::move(a.answer);
  }
  const Sender& last_answer_sender() const override { return answer_sender_; }
  std::uint64_t last_answer_writer() const override { return answer_writer_; }
  bool writer_gone(std::uint64_t writer) const override {
    return std::find(gone_writers.begin(), gone_writers.end(), writer) != gone_writers.end();
  }

  void wait_for_commands(std::chrono::nanoseconds timeout) override {
    if (on_wait) on_wait();
    if (commands_.empty()) now_ += std::chrono::duration_cast<Clock::duration>(timeout);
  }
  bool wait_for_commands_until(Clock::time_point deadline) override {
    if (on_wait) on_wait();
    if (!commands_.empty()) return false;
    now_ = std::max(now_, deadline);
    return true;
  }
  void wait_for_answers(std::chrono::nanoseconds timeout) override {
    ++answer_waits;
    if (on_wait) on_wait();
    if (answers_.empty()) {
      now_ += std::chrono::duration_cast<Clock::duration>(timeout);
      return;
    }
    // The receive thread calls the handler before it wakes the wait; the loop's thread then
    // waits on (the handler took them) or takes them itself.
    if (deliver_to_handler && hand_over_ && handler_ && handler_()) ++handled;
  }
  void wake() override { ++wakes; }
  void on_answers(std::function<bool()> handler) override { handler_ = std::move(handler); }
  void hand_answers_over(bool on) override { hand_over_ = on; }
  std::uint32_t state_readers() const override { return 0; }

 private:
  struct QueuedAnswer {
    IncomingAnswer answer;
    Sender from;
    std::uint64_t writer;
  };
  std::deque<std::pair<IncomingCommand, Sender>> commands_;
  std::deque<QueuedAnswer> answers_;
  Sender command_sender_, answer_sender_;
  std::uint64_t answer_writer_ = 0;
  std::function<bool()> handler_;
  bool hand_over_ = false;
  // Not the clock's epoch: the arbiter takes that for "nobody answered yet".
  Clock::time_point now_ = Clock::time_point{} + std::chrono::hours(1);
};

}  // namespace suspftc
