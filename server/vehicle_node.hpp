#pragma once
// The daemon's face for one vehicle: the wiring of the World (simulation and world control),
// the vehicle's port (vehicle_port.hpp: DDS in the daemon, dds_vehicle_node.hpp; in memory in
// the tests), the state writer thread, the pacing and external control, and the paced loop
// that ties them together. Every decision about a command is the World's (the intake in
// command_intake.hpp wires it to the port), every message conversion the port's, every
// deadline the Pacer's and every question of who drives the arbiter's (external_control.hpp
// wires it to the port). No DDS here.
#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "command_intake.hpp"
#include "external_control.hpp"
#include "pacing.hpp"
#include "realtime_priority.hpp"
#include "rejection_log.hpp"
#include "state_publisher.hpp"
#include "suspftc/io/recorder_decorators.hpp"
#include "suspftc/service/world.hpp"
#include "suspftc/util/log_text.hpp"
#include "vehicle_port.hpp"

namespace suspftc {

struct NodeOptions {
  std::string vehicle_id = "car1";
  Pace pace = Pace::kRealtime;
  double rtf = 1.0;
  std::optional<double> publish_rate_hz;  // default: every sample
  std::optional<double> until_s;          // stop after the sample at this sim time
  std::string record_path;
  RecordFormat record_format = RecordFormat::kCsv;
  // --record-rate: one sample in k (io/recorder_decorators.hpp); default: the scenario's
  // record_every. --record-max-size, --record-split-size, --record-split-duration.
  std::optional<double> record_rate_hz;
  SplitOptions record_split;
  // What a MAT record's meta says of the run besides the scenario itself.
  std::string scenario_file;           // "" for the built-in scenario
  std::vector<std::string> overrides;  // --set key=value, in order
  bool start_paused = false;           // wait for resume / step / run_until
  // External controller silent this long in wall-clock time: fall back. The outer bound (a
  // controller that never answers; in lockstep one that hangs alive); the watchdog
  // (controller.watchdog_periods, simulation time) and a lost writer trip sooner.
  double controller_timeout_s = 1.0;
  double status_period_s = 0.1;  // wall-clock period of the status topic
  // SCHED_FIFO for the paced loop (this priority) and the state writer (one below) while the
  // pacing is realtime; 0: the default scheduler. Cyclone's own threads keep the default: the
  // loop sleeps ~80 % of each sample and the writer only runs when there is a sample to send,
  // so neither starves the receive threads that the commands arrive on.
  int realtime_priority = 0;
  // The loop's hand-off ring to the state writer thread, in samples. 0: no writer thread, the
  // loop writes each sample itself (StatePublisher's inline mode).
  std::size_t state_queue_depth = 4096;
  // Realtime pacing: sleep until every sample's deadline (the subscriber's period is
  // steadiest: p99 1.5 ms against 2.4 ms at 1 kHz publishing), or only until the exchange
  // points', the samples between two of them back to back. A fleet sleeps at exchange points
  // only: a sleep per sample is 10 000 wake-ups a second per vehicle.
  bool sleep_every_sample = true;
};

struct NodeSummary {
  std::uint64_t steps = 0;
  double sim_time_s = 0.0;
  double wall_s = 0.0;         // from run() to its end, paused time included
  double paused_wall_s = 0.0;  // of which paused (or halted)
  std::uint64_t overruns = 0;
  std::uint64_t published = 0;         // state samples queued for the writer
  std::uint64_t publish_failures = 0;  // state writes failed (a reliable reader stalled)
  std::uint64_t publish_waits = 0;     // the loop waited for the writer thread (ring full)
  std::uint64_t write_failures = 0;    // ack, event and status writes failed
  // Realtime: lateness of the published samples against their deadlines (the instant the loop
  // handed them to the writer).
  LatenessSummary lateness;
  // External control: the most publish periods in a row the owner left unanswered and then
  // answered (the watchdog trips at controller.watchdog_periods).
  int longest_silence_periods = 0;
  double longest_silence_wall_s = 0.0;  // the same silence in wall-clock time
  std::uint64_t external_answers = 0;   // applied
  bool solver_failed = false;           // --until: the integrator failed; the run ended there
  bool runtime_failed = false;          // --until: an unexpected error halted the vehicle
  // --record stopped early (a full disk): logged; a batch run (--until) exits 3.
  bool recording_failed = false;
  std::string halt_reason;
};

class VehicleNode {
 public:
  using Clock = std::chrono::steady_clock;
  // The time the node runs on: its pacing, its status period and an external controller's
  // timeouts. Empty: the daemon's (the steady clock; for a controller's silence the same less
  // the daemon's own stalls, stall_watch.hpp). A test's port moves a fake one on as it waits,
  // so that every deadline and timeout passes in no wall-clock time.
  using Now = std::function<Clock::time_point()>;
  // `port` outlives the node.
  VehicleNode(const Scenario& scenario, const NodeOptions& options, VehiclePort& port,
              Now clock = {});
  // No receive thread runs the vehicle once its members start to go (run() normally removed
  // the handler already; not when it ended by an exception).
  ~VehicleNode() { port_.on_answers(nullptr); }
  VehicleNode(const VehicleNode&) = delete;
  VehicleNode& operator=(const VehicleNode&) = delete;
  // Runs until stop becomes true, --until is reached, or (with --until) the vehicle halts.
  NodeSummary run(const std::atomic<bool>& stop);
  // Wakes a waiting loop (from a signal handler's thread).
  void wake() { port_.wake(); }
  const World& world() const { return world_; }

  // Who runs the World. The loop thread, normally; in lockstep, while a sample awaits its
  // external answer, the loop thread lets go of the vehicle and the receive thread that
  // brings the answer completes that sample and opens the next (on_answers), until anything
  // other than the next answer is due (a pause, a change of pace, the end): then it hands the
  // vehicle back. Only one thread at a time: drive_m_, held by whoever runs it.
 private:
  using Drive = std::unique_lock<std::mutex>;
  // One pass of the loop (drive_m_ held; released only while it waits); false: the run is
  // over. A lockstep sample that awaits its answer ends the pass with awaiting_ set.
  bool advance(Drive& drive);
  bool step();                         // the sample itself, from begin_step (false: over)
  bool complete(bool fell_back);       // the rest of a sample whose wait for an answer ended
  bool await_answer(Drive& drive);     // the loop thread's turn at an awaiting sample
  bool on_answers();                   // the receive thread's (ServerPort::on_answers)
  bool fail(const std::string& what);  // the loop's error edge: the vehicle halts
  // awaiting_, and whether the port hands this vehicle's answers to on_answers.
  void set_awaiting(bool awaiting);
  bool halt();  // false: the run is over
  void publish_state(const Sample& s);
  void publish_events();              // the current sample's events not yet published
  std::size_t events_published_ = 0;  // of the current sample's events
  void publish_status(bool force);
  void take_commands();      // decides the waiting commands, publishes the status, acks
  void restart_run_stats();  // after a reset: the summary and the pacing count from there
  std::uint64_t resets_seen_ = 0;
  std::chrono::steady_clock::time_point run_start_;  // run() or the last reset
  void rebase_clock();
  std::string at(std::uint64_t step) const;  // "t = 0.4992 s"
  Clock::time_point now() const { return now_ ? now_() : Clock::now(); }
  // The pacing's sleep: a wait on the port for commands (which end it early), which also ends
  // at the next status instant, so that the status keeps its period.
  bool sleep_until(Clock::time_point t);
  // The pacing's clock: the node's time, and its sleep.
  class LoopClock final : public PaceClock {
   public:
    explicit LoopClock(VehicleNode& node)
        : node_(node), sleeper_([&node](time_point t) { return node.sleep_until(t); }) {}
    time_point now() const override { return node_.now(); }
    bool sleep_until(time_point t) override { return sleeper_.sleep_until(t); }

   private:
    VehicleNode& node_;
    SteadyPaceClock sleeper_;  // its sleep (with the thread's timer slack at 1 ns) is the wait
  };

  Now now_;
  NodeOptions options_;
  World world_;
  std::uint64_t publish_every_ = 1;
  std::optional<std::uint64_t> last_step_;  // --until
  VehiclePort& port_;
  std::optional<StatePublisher> state_publisher_;  // stops with the node, before the port
  std::unique_ptr<Recorder> recorder_;
  bool said_full_ = false;  // --record-max-size reached: said once
  LoopClock clock_;
  Pacer pacer_;
  Pace clock_pace_;    // the pace the pacer was last based for
  bool idle_ = false;  // the loop did not advance at its last pass (paused, halted)
  // Realtime: the deadline the next sample waits for (set when a sample completes, waited for
  // at the next pass after its commands; a wait woken early keeps it).
  struct NextDeadline {
    std::uint64_t step;
    bool exchange;
  };
  std::optional<NextDeadline> next_deadline_;
  RejectionLog rejections_;
  ExternalControl external_;  // after the port and the World it refers to
  CommandIntake commands_;    // likewise
  FifoScheduling fifo_;
  bool publish_failure_logged_ = false;
  std::chrono::steady_clock::time_point last_status_;
  RtfMeter rtf_;

  std::mutex drive_m_;
  NodeSummary summary_;
  bool awaiting_ = false;  // the current sample awaits its external answer (lockstep)
  std::chrono::steady_clock::time_point give_up_;  // ... until then (the arbiter's)
  bool over_ = false;                              // the run ended on a receive thread
  bool letting_go_ = true;  // run() is not looping: on_answers leaves the vehicle alone
};

}  // namespace suspftc
