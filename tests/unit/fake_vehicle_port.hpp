#pragma once
// An in-memory VehiclePort (server/vehicle_port.hpp) for the vehicle's units without DDS:
// the test queues commands and answers with their senders, and reads back what the vehicle
// wrote. Single-threaded: the waits return at once.
#include <deque>
#include <utility>
#include <vector>

#include "vehicle_port.hpp"

namespace suspftc {

class FakeVehiclePort final : public VehiclePort {
 public:
  void push_command(IncomingCommand c, Sender from = {}) {
    commands_.emplace_back(std::move(c), std::move(from));
  }
  void push_answer(IncomingAnswer a, Sender from = {}, std::uint64_t writer = 1) {
    answers_.push_back({std::move(a), std::move(from), writer});
  }

  std::vector<CommandAck> acks;
  std::vector<EventReport> events;
  std::vector<ServerStatus> statuses;
  std::vector<std::uint64_t> states;  // the steps of the samples written
  std::vector<std::uint64_t> gone_writers;
  int wakes = 0;

  int write_state(const Sample& s) override {
    states.push_back(s.step);
    return 0;
  }
  bool write_ack(const CommandAck& ack) override {
    acks.push_back(ack);
    return true;
  }
  bool write_event(const EventReport& event) override {
    events.push_back(event);
    return true;
  }
  bool write_status(const ServerStatus& status) override {
    statuses.push_back(status);
    return true;
  }
  const ServerIdentity& identity() const override { return identity_; }
  std::optional<ServerIdentity> rival() override { return std::nullopt; }
  bool claim_checked() const override { return true; }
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
    for (std::uint64_t w : gone_writers)
      if (w == writer) return true;
    return false;
  }

  void wait_for_commands(std::chrono::nanoseconds) override {}
  bool wait_for_commands_until(std::chrono::steady_clock::time_point) override {
    return commands_.empty();
  }
  void wait_for_answers(std::chrono::nanoseconds) override {}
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
  ServerIdentity identity_;
  std::function<bool()> handler_;
  bool hand_over_ = false;
};

}  // namespace suspftc
