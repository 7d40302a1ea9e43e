#pragma once
// Wire-level commands for the tests of the wire itself: fields that no domain Command can
// hold (unknown names, a level of 7, any flag byte). Built on the one topic table of
// dds/messages.hpp; the acknowledgements come back through a ServiceClient with the same
// client id (the client's acks are addressed by vehicle, client and command id).
#include <chrono>
#include <cstdint>
#include <optional>
#include <string>

#include "suspftc/dds/endpoints.hpp"
#include "suspftc/dds/messages.hpp"

namespace suspftc::testing {

class RawCommands {
 public:
  RawCommands(int domain, std::string vehicle_id, std::string client_id)
      : RawCommands(dds::Participant(domain), std::move(vehicle_id), std::move(client_id)) {}
  // On a participant of the caller's (an attacker's: any security properties). The writers
  // are in `partition`, by default the vehicle's (dds::vehicle_partition); another vehicle's
  // partition makes commands whose id and partition disagree.
  RawCommands(dds::Participant participant, std::string vehicle_id, std::string client_id,
              std::optional<std::string> partition = std::nullopt)
      : vehicle_id_(std::move(vehicle_id)),
        client_id_(std::move(client_id)),
        partitions_{partition ? *partition : dds::vehicle_partition(vehicle_id_)},
        participant_(std::move(participant)),
        fault_topic_(participant_, dds::kFaultTopic),
        control_topic_(participant_, dds::kControlTopic),
        actuator_topic_(participant_, dds::kActuatorTopic),
        fault_writer_(participant_, fault_topic_, dds::TopicKind::kCommand, partitions_),
        control_writer_(participant_, control_topic_, dds::TopicKind::kCommand, partitions_),
        actuator_writer_(participant_, actuator_topic_, dds::TopicKind::kActuator, partitions_) {}

  // The server's command readers matched these writers.
  bool wait_for_server(std::chrono::milliseconds timeout) const {
    return fault_writer_.wait_for_readers(timeout) && control_writer_.wait_for_readers(timeout) &&
           actuator_writer_.wait_for_readers(timeout);
  }
  // Server readers matched to the three writers now, in all.
  std::uint32_t matched() const {
    return fault_writer_.matched_readers() + control_writer_.matched_readers() +
           actuator_writer_.matched_readers();
  }
  // Fills vehicle, client and a fresh command id (returned) unless keep_address.
  std::uint64_t post(suspftc_msg_FaultCommand m, bool keep_address = false) {
    address(m, keep_address);
    fault_writer_.write(m);
    return m.command_id;
  }
  std::uint64_t post(suspftc_msg_ControlCommand m, bool keep_address = false) {
    address(m, keep_address);
    control_writer_.write(m);
    return m.command_id;
  }
  // Fills vehicle and controller id (the client id).
  void post(suspftc_msg_ActuatorCommand m) {
    dds::put_string(m.vehicle_id, vehicle_id_);
    dds::put_string(m.controller_id, client_id_);
    actuator_writer_.write(m);
  }

 private:
  template <typename Msg>
  void address(Msg& m, bool keep) {
    if (keep) return;
    dds::put_string(m.vehicle_id, vehicle_id_);
    dds::put_string(m.client_id, client_id_);
    m.command_id = next_id_++;
  }
  std::string vehicle_id_, client_id_;
  dds::Partitions partitions_;
  std::uint64_t next_id_ = 0x5157000000000001ull;
  dds::Participant participant_;
  dds::Topic fault_topic_, control_topic_, actuator_topic_;
  dds::Writer<suspftc_msg_FaultCommand> fault_writer_;
  dds::Writer<suspftc_msg_ControlCommand> control_writer_;
  dds::Writer<suspftc_msg_ActuatorCommand> actuator_writer_;
};

}  // namespace suspftc::testing
