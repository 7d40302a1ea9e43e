#pragma once
// One vehicle served over DDS, as suspd runs it: its port (DdsVehiclePort, over
// dds::ServerPort, on a domain of its own or a fleet's shared one) and its node
// (vehicle_node.hpp, which knows no DDS). Everything DDS a vehicle needs is made here.
#include <atomic>
#include <chrono>
#include <memory>

#include "dds_vehicle_port.hpp"
#include "suspftc/dds/security.hpp"
#include "suspftc/dds/server.hpp"
#include "vehicle_node.hpp"

namespace suspftc {

// The node's options and its port's.
struct DdsNodeOptions : NodeOptions {
  int domain = 0;
  // DDS Security (an identity with the suspd role); off when security.dir is empty. Secure,
  // every command is checked against its sender's role too (Sender, refusal()).
  dds::SecurityOptions security;
  // Listen this long for another server of the vehicle id before claiming it (ServerPort).
  std::chrono::milliseconds claim_window{250};
  // Several vehicles in one process: the DDS side they share (it claimed their ids; domain,
  // security and claim_window above are then its own). Null: this vehicle joins on its own.
  std::shared_ptr<dds::ServerDomain> shared_domain;
  // The state writer's keep-last depth, in samples: 0.5 s at 10 kHz by default (a fleet takes
  // less per vehicle: suspd --vehicles).
  int state_writer_depth = 5000;
};

class DdsVehicleNode {
 public:
  // Joins the domain (or the shared one) and claims the vehicle id: dds::VehicleTaken,
  // dds::SecurityError as dds::ServerPort throws them; bad options as VehicleNode does.
  DdsVehicleNode(const Scenario& scenario, const DdsNodeOptions& options);
  NodeSummary run(const std::atomic<bool>& stop) { return node_.run(stop); }
  void wake() { node_.wake(); }  // from a signal handler's thread
  const World& world() const { return node_.world(); }

 private:
  DdsVehiclePort port_;
  VehicleNode node_;  // after the port: it stops (its state writer first) before the port goes
};

}  // namespace suspftc
