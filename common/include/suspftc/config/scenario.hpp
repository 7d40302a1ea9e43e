#pragma once
// A scenario: everything one run needs, as plain data with defaults, and its one check
// (validate). Loaded from a YAML file in one place (config/scenario_loader.hpp); the loop
// (sim/simulation.hpp) only reads it. Plain C++: no SUNDIALS, no DDS, no YAML.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "suspftc/control/controller.hpp"
#include "suspftc/control/smc_cascade.hpp"
#include "suspftc/estimation/fault_detector.hpp"
#include "suspftc/estimation/ftc_supervisor.hpp"
#include "suspftc/estimation/heave_observer.hpp"
#include "suspftc/faults/actuator_faults.hpp"
#include "suspftc/faults/fault_model.hpp"
#include "suspftc/faults/sensors.hpp"
#include "suspftc/integrate/integrator.hpp"
#include "suspftc/model/parameters.hpp"
#include "suspftc/model/road.hpp"

namespace suspftc {

// Ends faults: on one sensor, on one actuator, or every fault (sensors and actuators) when
// both are empty.
struct ClearFaults {
  std::optional<SensorId> sensor;
  std::optional<ActuatorId> actuator;
};

// One entry of the timeline. It takes effect at the first sample instant at or after at_s;
// an entry may carry several actions, applied in the order mode, clear, fault, ftc (an
// entry's fault is a sensor's or an actuator's).
struct TimelineEvent {
  double at_s = 0.0;
  std::optional<ControllerMode> mode;               // switch the controller
  std::optional<ClearFaults> clear;                 // end faults
  std::optional<FaultSpec> fault;                   // start a sensor fault (its start_s is at_s)
  std::optional<ActuatorFaultSpec> actuator_fault;  // start an actuator fault (start_s = at_s)
  std::optional<bool> ftc;                          // fault tolerance on / off

  static TimelineEvent switch_mode(double at_s, ControllerMode mode) {
    TimelineEvent e;
    e.at_s = at_s;
    e.mode = mode;
    return e;
  }
  static TimelineEvent start_fault(double at_s, const FaultSpec& fault) {
    TimelineEvent e;
    e.at_s = at_s;
    e.fault = fault;
    e.fault->start_s = at_s;
    return e;
  }
};

struct Scenario {
  std::string name = "unnamed";
  std::string description;
  PlantParams plant;  // the car: what the integrator moves and the sensors measure
  // The model: the parameters the controller (the cascade, an external controller's
  // conversions), the heave observer and the fault detector are built from. Unset, it is the
  // car's own, whatever the car is set to (in a file, by --set or in code), so that every
  // scenario without a model: section runs as before, bit for bit. Use model_params().
  std::optional<PlantParams> model;
  // A study's model error, per parameter group (signed fractions, each > -1): the model is
  // scaled(model or plant, model_error), e.g. masses 0.1: every mass and inertia 10 % heavy.
  GroupFractions model_error;
  // What the designer allows the model to be off by, per group (fractions >= 0): the fault
  // detector's thresholds are told it, and the supervisor weighs it against each rebuild's
  // tolerance (ftc.rebuild_tolerance: which rebuilds stand). Not applied to the model.
  ModelUncertainty model_uncertainty;
  // The sensors' nominal (data-sheet) noise, added to every reading before the faults; the
  // detector is told it too. Default none: the paper's noise-free sensors.
  SensorNoise sensor_noise = no_sensor_noise();
  RoadSpec road = SineRoad{};
  ControllerMode initial_mode = ControllerMode::kPassive;
  // External mode: the server's watchdog takes the vehicle back when no valid answer came for
  // this many publish periods, counted in simulation time at the exchange points (suspd).
  int watchdog_periods = 20;
  SmcGains smc;
  ObserverConfig observer;
  FtcConfig ftc;
  FdiConfig fdi;
  double sample_period_s = 1e-4;
  double duration_s = 4.0;
  // The file (or a --set) gave duration_s. A served run ends at duration_s only then; a
  // scenario without one (the built-in endless road) is served without end (docs/recording.md).
  bool duration_given = false;
  int record_every = 1;                 // output decimation: record one sample in this many
  State initial_state = State::Zero();  // static equilibrium unless set
  // Start each unsprung mass on its road height z_r,ij(0) instead of at zero, so that a
  // road that does not start at zero (the paper's advanced rear input is 0.098 m at t = 0)
  // does not launch the wheels with a tyre step (model-reference §7.1).
  bool wheels_on_road = false;
  SensorRanges sensor_ranges = default_sensor_ranges();  // what each sensor can report
  std::vector<TimelineEvent> events;                     // sorted by at_s
  SolverOptions solver;
  std::uint64_t seed = 1;
  // A fleet file's `vehicles:` list, the ids in order (suspd serves them in one process; each
  // vehicle's scenario is load_fleet_vehicle's). Empty: a scenario of one vehicle.
  std::vector<std::string> fleet_ids;
};

// The parameters the controller, the observer and the detector are built from:
// scaled(scenario.model or scenario.plant, scenario.model_error).
PlantParams model_params(const Scenario& scenario);
// The model is not the car (a model: section or a model error).
bool model_differs(const Scenario& scenario);
// One line for logs, "" when the model is the car and the sensors are noise-free:
// "model: vehicle.sprung_mass_kg 1650 (car 1500); error masses +0.1; sensor noise on".
std::string describe_model(const Scenario& scenario);

// Checks every value a scenario holds (timing, plant, model, gains, solver, road, events);
// throws std::invalid_argument whose message starts with the dotted key of the bad value.
void validate(const Scenario& scenario);

}  // namespace suspftc
