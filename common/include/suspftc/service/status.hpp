#pragma once
// What a server says about a vehicle, as plain domain values: its status, its answers to
// commands, its events and its state samples. Transport-free: dds/messages.hpp converts each
// to its topic's wire type and back; the server builds them and the clients read them.
#include <array>
#include <cstdint>
#include <string>

#include "suspftc/estimation/status.hpp"
#include "suspftc/service/commands.hpp"
#include "suspftc/sim/sample.hpp"

namespace suspftc {

// Topic suspftc/ack: the answer to a fault or control command (or the refusal of an actuator
// command: then header.command_id is the step it answered, client_id the controller).
struct CommandAck {
  CommandHeader header;
  CommandResult result;
  bool operator==(const CommandAck&) const = default;
};

// Topic suspftc/event: what changed at a sample instant, as text (describe(SimEvent), or
// "halted: REASON" when the vehicle halted).
struct EventReport {
  std::string vehicle_id;
  std::uint64_t step = 0;
  double t_s = 0.0;  // step * Ts
  std::string text;
  bool operator==(const EventReport&) const = default;
};

// Topic suspftc/state: one published sample, keyed by its vehicle, with the sample period.
struct StateSample {
  std::string vehicle_id;
  double sample_period_s = 0.0;
  Sample sample;
};

// The server process that serves a vehicle. A vehicle id has one server on a domain: a
// server that starts while another live one serves its id refuses to start. A server that
// holds the vehicle keeps it, whatever another status says (a sample can be forged): two that
// find each other later (started at once, or a network partition healed) both log it.
struct ServerIdentity {
  std::string host;                  // gethostname()
  std::uint32_t pid = 0;             // the process id on that host
  std::int64_t claimed_unix_ns = 0;  // wall clock (system_clock) when it claimed the vehicle
  bool operator==(const ServerIdentity&) const = default;
};
// "suspd pid 1234 on host 'h1', serving since 2026-12-18 13:20:01 UTC"
std::string describe(const ServerIdentity& s);

// Topic suspftc/status: the server's view of one vehicle.
struct ServerStatus {
  std::string vehicle_id;
  Pace pace = Pace::kRealtime;
  double rtf_target = 0.0;    // realtime pacing: the target factor; 0 otherwise
  double rtf_measured = 0.0;  // sim seconds per wall second over the last status period
  bool paused = false;        // it may not advance now (paused, budget spent, or halted)
  bool halted = false;        // after a solver failure or an unexpected error, until a reset
  std::uint64_t step = 0;
  double sim_time_s = 0.0;
  double sample_period_s = 0.0;
  ControllerMode mode = ControllerMode::kPassive;
  bool ftc_enabled = false;  // the supervisor's own setting (commands and the timeline)
  double detection_delay_s = 0.0;
  // In force at `step` (the next sample): every inject and clear accepted so far included.
  FaultMask faults{};
  ActuatorFaultMask actuator_faults{};
  // Added and still to start: with the faults above, everything that holds a fault slot.
  FaultMask pending_faults{};
  ActuatorFaultMask pending_actuator_faults{};
  FtcAction ftc_action = FtcAction::kOff;
  FtcSource ftc_source = FtcSource::kDetector;  // where the supervisor learns of sensor faults
  FdiStatus fdi;  // the detector at the last sample: residuals / thresholds, alarms, isolations
  // Realtime pacing, counted at the published samples: more than one publish period after
  // their deadline (overruns), and after it at all (late samples).
  std::uint64_t overruns = 0;
  std::uint64_t late_samples = 0;
  std::uint64_t solver_steps = 0;
  std::uint64_t solver_failures = 0;
  std::uint64_t commands_accepted = 0;
  std::uint64_t commands_rejected = 0;
  std::uint64_t controller_fallbacks = 0;  // external controller silent: the internal smc took over
  // Of which the watchdog's: no valid answer for controller.watchdog_periods publish periods,
  // or the controller's writer gone (the rest: --controller-timeout).
  std::uint64_t watchdog_trips = 0;
  std::string external_controller;  // who drives in external mode ("" when nobody)
  std::uint32_t state_readers = 0;  // readers matched to the state writer now
  ServerIdentity server;            // stamped by the server's port
  // What it runs (for recordings): the scenario's name, its file ("" for the built-in
  // default), its seed.
  std::string scenario;
  std::string scenario_file;
  std::uint64_t scenario_seed = 0;
  // The tyres (docs/tyre.md): the contact model, and each wheel's fraction of the samples so
  // far in the air (fr, fl, rr, rl; 0 with the linear tyre).
  TyreContact tyre_contact = TyreContact::kLinear;
  std::array<double, kNumCorners> airborne_fraction{};
  // Road holding so far (docs/tyre.md), per corner: the tyre load's RMS deviation from its
  // static load over that static load (1 or more: the grip comes and goes), and the peak
  // suspension travel over the stroke (more than 1: the stops were reached).
  std::array<double, kNumCorners> tyre_load_rms_over_static{};
  std::array<double, kNumCorners> travel_peak_over_stroke{};
  bool operator==(const ServerStatus&) const = default;
};

}  // namespace suspftc
