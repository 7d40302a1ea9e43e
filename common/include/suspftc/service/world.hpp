#pragma once
// One simulated vehicle as a service sees it: the simulation plus world control (pause,
// resume, step N, run until t, reset), pacing, controller mode, fault tolerance and live
// faults. Every command is checked here and answered with a CommandResult; a bad command
// changes nothing. Transport-free (no DDS) and integrator-agnostic (through Simulation).
#include <memory>
#include <optional>

#include "suspftc/service/commands.hpp"
#include "suspftc/service/status.hpp"
#include "suspftc/sim/simulation.hpp"

namespace suspftc {

struct WorldCounters {
  std::uint64_t commands_accepted = 0;
  std::uint64_t commands_rejected = 0;
  std::uint64_t solver_failures = 0;
};

class World {
 public:
  World(const Scenario& scenario, Pace pace, double rtf);

  // Applies a command at the current sample boundary (before the next begin_step).
  CommandResult apply(const Command& command);
  // Answers a command that could not even be parsed: counted as rejected, changes nothing.
  CommandResult refuse(std::string reason) { return reject(std::move(reason)); }

  // Whether the loop may advance one sample now (not paused, or a step budget remains, or
  // a run-until target lies ahead). When the end of a budget is reached the world pauses.
  bool may_advance() const;
  // After a solver failure (finish_step) or an unexpected error (halt) the vehicle is halted:
  // it serves status and commands, refuses to advance, and a reset brings it back to the
  // scenario's initial state.
  bool halted() const { return !halt_reason_.empty(); }
  const std::string& halt_reason() const { return halt_reason_; }
  void halt(std::string reason);
  void start_paused() { paused_ = true; }  // before any command: wait for resume / step
  const Sample& begin_step();
  AdvanceResult finish_step();  // counts the step against any budget

  // How many resets were accepted: a new run started at each (the daemon's statistics too).
  std::uint64_t resets() const { return resets_; }
  Simulation& sim() { return *sim_; }
  const Simulation& sim() const { return *sim_; }
  Pace pace() const { return pace_; }
  double rtf() const { return rtf_; }
  bool paused() const { return paused_; }
  // The supervisor's settings: one source of truth, whether a command or the scenario's
  // timeline changed them last.
  bool ftc_enabled() const { return sim_->ftc_enabled(); }
  double detection_delay_s() const { return sim_->detection_delay_s(); }
  const WorldCounters& counters() const { return counters_; }
  const Scenario& scenario() const { return scenario_; }
  // The status as far as the world knows it: pacing, clock, mode, supervisor, faults, solver
  // and command counters. The server adds what its transport and pacing know (vehicle id,
  // measured RTF, overruns, readers, the external controller).
  ServerStatus status() const;

 private:
  // apply's arms, one per command.
  CommandResult apply_one(const InjectFault& c);
  CommandResult apply_one(const InjectActuatorFault& c);
  CommandResult apply_one(const ClearFault& c);
  CommandResult apply_one(const Pause& c);
  CommandResult apply_one(const Resume& c);
  CommandResult apply_one(const StepN& c);
  CommandResult apply_one(const RunUntil& c);
  CommandResult apply_one(const Reset& c);
  CommandResult apply_one(const SetMode& c);
  CommandResult apply_one(const SetFtc& c);
  CommandResult apply_one(const SetPace& c);
  // A fault's start (start_now: the current sim time) checked: a refusal, or none.
  std::optional<CommandResult> refuse_start(double& start_s, bool start_now);
  // r with the sample a fault starting at start_s first acts in.
  CommandResult taking_effect_at(double start_s, CommandResult r) const;
  CommandResult reject(std::string reason);
  CommandResult accept(std::string what);

  Scenario scenario_;
  std::unique_ptr<Simulation> sim_;
  Pace pace_;
  double rtf_;
  bool paused_ = false;
  std::optional<std::uint64_t> step_budget_;
  std::optional<std::uint64_t> run_until_step_;
  WorldCounters counters_;
  std::uint64_t resets_ = 0;
  std::string halt_reason_;
};

}  // namespace suspftc
