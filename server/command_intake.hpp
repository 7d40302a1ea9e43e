#pragma once
// The fault and control commands of one vehicle, from the port to the World and back: each
// command is checked against its sender's role (secure), decided by the World, answered with
// an ack, and logged (rejections once per reason, then counted). The external controller's
// answers are external_control.hpp's.
#include <chrono>
#include <vector>

#include "rejection_log.hpp"
#include "suspftc/service/world.hpp"
#include "suspftc/util/log_text.hpp"
#include "vehicle_port.hpp"

namespace suspftc {

class CommandIntake {
 public:
  CommandIntake(VehiclePort& port, World& world, RejectionLog& rejections);
  // Decides the commands waiting (at most kBatch of them; the rest at the next call) and
  // returns how many were accepted. Their acks are held back until send_acks(): the caller
  // publishes the status in between, so that a status showing every command of the batch is
  // written before any ack of it. A client that got an ack and then reads the status (the
  // status topic is reliable and transient-local, keep-last 1) reads that status or a later
  // one, never one from before its command.
  int process();
  void send_acks();

 private:
  static constexpr std::size_t kBatch = 256;
  std::vector<CommandAck> acks_;  // decided, not yet sent (at most kBatch)
  LogLimiter accepted_log_{kAcceptedLogBurst, kAcceptedLogWindow};
  VehiclePort& port_;
  World& world_;
  RejectionLog& rejections_;
};

}  // namespace suspftc
