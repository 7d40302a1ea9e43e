#pragma once
// The fault and control commands of one vehicle, from the port to the World and back: each
// command is checked against its sender's role (secure), decided by the World, answered with
// an ack, and logged (rejections once per reason, then counted). The external controller's
// answers are external_control.hpp's.
#include "rejection_log.hpp"
#include "suspftc/dds/server.hpp"
#include "suspftc/service/world.hpp"

namespace suspftc {

class CommandIntake {
 public:
  CommandIntake(dds::ServerPort& port, World& world, RejectionLog& rejections);
  // Answers every command waiting; returns how many were accepted (a client may wait on
  // their effect: the caller publishes the status).
  int process();

 private:
  dds::ServerPort& port_;
  World& world_;
  RejectionLog& rejections_;
};

}  // namespace suspftc
