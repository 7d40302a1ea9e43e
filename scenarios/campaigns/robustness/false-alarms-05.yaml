# False alarms of the fault detector with a model 5 % off, one parameter group at a time
# and each sign, on ISO 8608 roads A-D at 15 and 25 m/s with the realistic sensor noise: the
# detector is told the 5 % it must cover (model.uncertainty). 11 model points (the exact
# model, then each of the five groups at -5 % and +5 %) x 4 roads x 2 speeds = 88
# fault-free runs of 45 s: 1.1 h of driving. Each point also runs the heave breakdown at 0.5 s
# (its detection and isolation on rough roads with the wrong model).
#   suspsim campaign scenarios/campaigns/robustness/false-alarms-05.yaml --out out/robustness/false-alarms-05
# scripts/fdi_robustness.sh runs every robustness campaign and writes docs/fdi/robustness.md.
name: robust-false-alarms-05
description: >-
  Fault-free driving (1.1 h) and the heave breakdown at 0.5 s on ISO 8608 roads A-D at 15 and
  25 m/s, the model 5 % off in one parameter group at a time (each sign), realistic sensor
  noise, the detector told of 5 % per group, fault tolerance on the detector's isolation.
base:
  scenario: ../../examples/iso-road.yaml
  set:
    duration_s: 45.0
    ftc.source: detector
    sensors.noise: realistic
    model.uncertainty.masses: 0.05
    model.uncertainty.springs: 0.05
    model.uncertainty.dampers: 0.05
    model.uncertainty.tyres: 0.05
    model.uncertainty.hydraulics: 0.05
window_s: [1.0, end]
grid:
  sensors: [heave]
  kinds:
    breakdown: {}
  onsets_s: [0.5]
  durations_s: [permanent]
  ftc: [on]
  roads:
    - {name: iso-A, road: {kind: iso8608, class: A, seed: 11, left_right_correlation: 0.5}}
    - {name: iso-B, road: {kind: iso8608, class: B, seed: 12, left_right_correlation: 0.5}}
    - {name: iso-C, road: {kind: iso8608, class: C, seed: 13, left_right_correlation: 0.5}}
    - {name: iso-D, road: {kind: iso8608, class: D, seed: 14, left_right_correlation: 0.5}}
  speeds_m_s: [15, 25]
  parameter_combination: one_at_a_time
  parameters:
    model.error.masses: [-0.05, 0.05]
    model.error.springs: [-0.05, 0.05]
    model.error.dampers: [-0.05, 0.05]
    model.error.tyres: [-0.05, 0.05]
    model.error.hydraulics: [-0.05, 0.05]
