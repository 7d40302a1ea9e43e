#pragma once
// The daemon's DDS face for one vehicle: it owns the World (simulation + world control), the
// participant, topics, readers and writers, and runs the paced loop. Thin: every decision
// about a command is the World's; every message conversion is common/dds's.
#include <atomic>
#include <chrono>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <unordered_set>

#include "state_publisher.hpp"
#include "suspftc/dds/endpoints.hpp"
#include "suspftc/dds/messages.hpp"
#include "suspftc/io/csv_recorder.hpp"
#include "suspftc/service/world.hpp"

namespace suspftc {

struct NodeOptions {
  int domain = 0;
  std::string vehicle_id = "car1";
  Pace pace = Pace::kRealtime;
  double rtf = 1.0;
  std::optional<double> publish_rate_hz;  // default: every sample
  std::optional<double> until_s;          // stop after the sample at this sim time
  std::string record_path;
  bool start_paused = false;          // wait for resume / step / run_until
  double controller_timeout_s = 1.0;  // external controller silent this long: fall back
  double status_period_s = 0.1;       // wall-clock period of the status topic
  // SCHED_FIFO for the paced loop (this priority) and the state writer (one below) while the
  // pacing is realtime; 0: the default scheduler. Cyclone's own threads keep the default: the
  // loop sleeps ~80 % of each sample and the writer only runs when there is a sample to send,
  // so neither starves the receive threads that the commands arrive on.
  int realtime_priority = 0;
};

struct NodeSummary {
  std::uint64_t steps = 0;
  double sim_time_s = 0.0;
  double wall_s = 0.0;         // from run() to its end, paused time included
  double paused_wall_s = 0.0;  // of which paused (or halted)
  std::uint64_t overruns = 0;
  std::uint64_t published = 0;         // state samples queued for the writer
  std::uint64_t publish_failures = 0;  // dds_write failed (a reliable reader stalled)
  std::uint64_t publish_waits = 0;     // the loop waited for the writer thread (ring full)
  bool solver_failed = false;
};

class VehicleNode {
 public:
  VehicleNode(const Scenario& scenario, const NodeOptions& options);
  ~VehicleNode();
  // Runs until stop becomes true, --until is reached, or the solver fails.
  NodeSummary run(const std::atomic<bool>& stop);
  // Wakes a waiting loop (from a signal handler's thread).
  void wake() { waitset_.trigger(); }
  const World& world() const { return world_; }

 private:
  // SCHED_FIFO (options_.realtime_priority) for the loop and the writer while realtime.
  void update_scheduling();
  bool fifo_active_ = false;
  bool fifo_refused_ = false;  // refused once (no privilege): not asked again
  void process_commands();
  void publish_status(bool force);
  void publish_events();
  std::size_t events_published_ = 0;  // of the current sample's events
  // Realtime pacing. deadline(k) is sample k's wall-clock instant; pace_to(k) sleeps until it
  // or, when already past it at an exchange point (a published sample), counts the lateness.
  std::chrono::steady_clock::time_point deadline(std::uint64_t step) const;
  std::chrono::steady_clock::duration publish_period() const;
  std::chrono::steady_clock::duration answer_budget() const;
  void pace_to(std::uint64_t step, bool exchange);
  void rebase_clock();
  // External control: wait until answer_by for the owner's command answering the current
  // (published) sample; fall back when the owner has been silent for controller_timeout_s.
  void await_external(std::chrono::steady_clock::time_point answer_by);
  void refuse_controller(const suspftc_msg_ActuatorCommand& c, const std::string& reason);
  void log_rejection(const char* what, std::uint64_t id, std::string_view client,
                     const std::string& reason);
  std::unordered_set<std::string> logged_reasons_;
  std::string owner_;  // the external controller driving this vehicle, if any
  std::chrono::steady_clock::time_point last_command_wall_;
  std::uint64_t controller_fallbacks_ = 0;
  std::uint64_t stale_commands_ = 0;

  NodeOptions options_;
  World world_;
  std::uint64_t publish_every_ = 1;
  // DDS entities: participant first, so it outlives (and deletes) its children.
  dds::Participant participant_;
  dds::Topic state_topic_, fault_topic_, control_topic_, ack_topic_, event_topic_, status_topic_;
  dds::Writer<suspftc_msg_VehicleState> state_writer_;
  std::optional<StatePublisher> state_publisher_;  // after the writer: it stops first
  dds::Writer<suspftc_msg_CommandAck> ack_writer_;
  dds::Writer<suspftc_msg_SimEventMsg> event_writer_;
  dds::Writer<suspftc_msg_ServerStatus> status_writer_;
  dds::Reader<suspftc_msg_FaultCommand> fault_reader_;
  dds::Reader<suspftc_msg_ControlCommand> control_reader_;
  dds::Topic actuator_topic_;
  dds::Reader<suspftc_msg_ActuatorCommand> actuator_reader_;
  dds::WaitSet waitset_;
  dds::WaitSet actuator_waitset_;
  std::optional<CsvRecorder> recorder_;

  // Pacing: realtime deadlines are absolute, measured from a base that moves only when the
  // pace, the rate or the pause state changes.
  std::chrono::steady_clock::time_point base_time_;
  std::uint64_t base_step_ = 0;
  Pace clock_pace_;
  double clock_rtf_;
  std::uint64_t overruns_ = 0;
  std::uint64_t late_samples_ = 0;
  bool publish_failure_logged_ = false;
  std::chrono::steady_clock::time_point last_status_;
  std::chrono::steady_clock::time_point rtf_wall_mark_;
  double rtf_sim_mark_ = 0.0;
  double rtf_measured_ = 0.0;
  suspftc_msg_VehicleState state_msg_{};
};

}  // namespace suspftc
