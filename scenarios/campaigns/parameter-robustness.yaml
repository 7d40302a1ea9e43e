# The car's mass, inertias, springs, dampers and tyres one at a time at -20 % and +20 % of the
# reference set (parameters.hpp), on the paper's road: fault-free (the baselines) and with
# the paper's two faults, a heave-sensor and a front-right load-cell breakdown, FTC off / on.
# 13 parameter points x (2 baselines + 2 faults x 2) = 78 runs.
# The controller and the observer are built from the same parameters as the plant: this is
# the sensitivity of the closed loop to the car, not its robustness to a wrong model.
#   suspsim campaign scenarios/campaigns/parameter-robustness.yaml --out out/parameter-robustness
name: parameter-robustness
description: >-
  Mass, pitch and roll inertia, suspension stiffness and damping and tyre stiffness at -20 % and
  +20 %, one at a time, with and without the paper's two sensor breakdowns (heave; front-right
  load cell) from 0.5 s, fault tolerance off and on.
base:
  scenario: ../paper/active.yaml
  set:
    duration_s: 4.0
window_s: [0.5, end]
grid:
  sensors: [heave, force_fr]
  kinds:
    breakdown: {}
  onsets_s: [0.5]
  ftc: [off, on]
  parameter_combination: one_at_a_time
  parameters:
    vehicle.sprung_mass_kg: [1200, 1800]
    vehicle.pitch_inertia_kg_m2: [1728, 2592]
    vehicle.roll_inertia_kg_m2: [368, 552]
    vehicle.suspension_stiffness_n_m: [[28000, 28000, 30400, 30400], [42000, 42000, 45600, 45600]]
    vehicle.suspension_damping_n_s_m: [[800, 800, 880, 880], [1200, 1200, 1320, 1320]]
    vehicle.tyre_stiffness_n_m: [152000, 228000]
