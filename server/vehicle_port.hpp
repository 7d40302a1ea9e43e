#pragma once
// What one vehicle's loop uses of its transport, as an interface: the next command and its
// sender, the four writes (state, ack, event, status), the next answer and its writer, the
// waits, the answer hand-over, the wake and the claim check. The daemon's is DDS
// (dds_vehicle_port.hpp, over dds::ServerPort, which documents each call); a test's is in memory,
// so that the command handling is tested without a domain. Domain types only: no DDS here.
#include <chrono>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>

#include "suspftc/service/commands.hpp"
#include "suspftc/service/status.hpp"
#include "suspftc/sim/sample.hpp"

namespace suspftc {

class VehiclePort {
 public:
  virtual ~VehiclePort() = default;

  // 0 when written, else the transport's return code, which return_code_text says in words.
  virtual int write_state(const Sample& s) = 0;
  virtual std::string return_code_text(int rc) const = 0;
  virtual bool write_ack(const CommandAck& ack) = 0;
  virtual bool write_event(const EventReport& event) = 0;
  virtual bool write_status(const ServerStatus& status) = 0;
  // At each status period: another server that claims this vehicle too is the transport's to
  // find and to log (the incumbent keeps the vehicle: nothing for the loop to decide).
  virtual void check_claim() = 0;
  virtual std::uint64_t write_failures_total() const = 0;  // acks, events and statuses

  virtual std::optional<IncomingCommand> next_command() = 0;
  virtual const Sender& last_command_sender() const = 0;
  virtual std::optional<IncomingAnswer> next_answer() = 0;
  virtual const Sender& last_answer_sender() const = 0;
  virtual std::uint64_t last_answer_writer() const = 0;
  virtual bool writer_gone(std::uint64_t writer) const = 0;

  virtual void wait_for_commands(std::chrono::nanoseconds timeout) = 0;
  // True when the deadline came, false when a command arrived or wake() ended the wait first.
  virtual bool wait_for_commands_until(std::chrono::steady_clock::time_point deadline) = 0;
  virtual void wait_for_answers(std::chrono::nanoseconds timeout) = 0;
  virtual void wake() = 0;
  virtual void on_answers(std::function<bool()> handler) = 0;
  virtual void hand_answers_over(bool on) = 0;
  virtual std::uint32_t state_readers() const = 0;
};

}  // namespace suspftc
