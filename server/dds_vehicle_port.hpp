#pragma once
// The vehicle port over DDS: each call is dds::ServerPort's (common/include/suspftc/dds/
// server.hpp says what each does).
#include <string>
#include <utility>

#include "suspftc/dds/server.hpp"
#include "suspftc/util/log_text.hpp"
#include "vehicle_port.hpp"

namespace suspftc {

class DdsVehiclePort final : public VehiclePort {
 public:
  // make() returns the dds::ServerPort (not movable: built in place) of `vehicle_id` on
  // `domain`.
  template <class Make>
  DdsVehiclePort(int domain, std::string vehicle_id, Make&& make)
      : domain_(domain), vehicle_id_(std::move(vehicle_id)), port_(std::forward<Make>(make)()) {}

  int write_state(const Sample& s) override { return port_.write_state(s); }
  std::string return_code_text(int rc) const override {
    return dds::ServerPort::return_code_text(rc);
  }
  bool write_ack(const CommandAck& ack) override { return port_.write_ack(ack); }
  bool write_event(const EventReport& event) override { return port_.write_event(event); }
  bool write_status(const ServerStatus& status) override { return port_.write_status(status); }
  // A status of the vehicle id by another server (ServerPort::rival), logged, rate-limited.
  void check_claim() override;
  bool claim_checked() const { return port_.claim_checked(); }
  std::uint64_t write_failures_total() const override { return port_.write_failures().total(); }

  std::optional<IncomingCommand> next_command() override { return port_.next_command(); }
  const Sender& last_command_sender() const override { return port_.last_command_sender(); }
  std::optional<IncomingAnswer> next_answer() override { return port_.next_answer(); }
  const Sender& last_answer_sender() const override { return port_.last_answer_sender(); }
  std::uint64_t last_answer_writer() const override { return port_.last_answer_writer(); }
  bool writer_gone(std::uint64_t writer) const override { return port_.writer_gone(writer); }

  void wait_for_commands(std::chrono::nanoseconds timeout) override {
    port_.wait_for_commands(timeout);
  }
  bool wait_for_commands_until(std::chrono::steady_clock::time_point deadline) override {
    return port_.wait_for_commands_until(deadline);
  }
  void wait_for_answers(std::chrono::nanoseconds timeout) override {
    port_.wait_for_answers(timeout);
  }
  void wake() override { port_.wake(); }
  void on_answers(std::function<bool()> handler) override { port_.on_answers(std::move(handler)); }
  void hand_answers_over(bool on) override { port_.hand_answers_over(on); }
  std::uint32_t state_readers() const override { return port_.state_readers(); }

 private:
  int domain_;
  std::string vehicle_id_;
  LogLimiter claim_log_{1, std::chrono::seconds(60)};
  dds::ServerPort port_;
};

}  // namespace suspftc
