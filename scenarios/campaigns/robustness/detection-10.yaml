# Detection and isolation of the shipped breakdowns with a model 10 % off, one parameter group
# at a time and each sign, realistic sensor noise, the detector told of the 10 %: every
# sensor's breakdown at 0.3, 0.6 and 1.0 s on ISO 8608 roads A-D at 20 m/s, 2 s runs.
# 15 sensors x 3 onsets x 11 model points x 4 roads = 1980 fault runs.
#   suspsim campaign scenarios/campaigns/robustness/detection-10.yaml --out out/robustness/detection-10
name: robust-detection-10
description: >-
  Every sensor's breakdown at 0.3, 0.6 or 1.0 s on ISO 8608 roads A-D at 20 m/s, the model
  10 % off in one parameter group at a time (each sign), realistic sensor noise, the
  detector told of 10 % per group, fault tolerance on the detector's isolation.
base:
  scenario: ../../examples/iso-road.yaml
  set:
    duration_s: 2.0
    ftc.source: detector
    sensors.noise: realistic
    model.uncertainty.masses: 0.1
    model.uncertainty.springs: 0.1
    model.uncertainty.dampers: 0.1
    model.uncertainty.tyres: 0.1
    model.uncertainty.hydraulics: 0.1
window_s: [0.3, end]
grid:
  sensors: all
  kinds:
    breakdown: {}
  onsets_s: [0.3, 0.6, 1.0]
  durations_s: [permanent]
  ftc: [on]
  roads:
    - {name: iso-A, road: {kind: iso8608, class: A, seed: 21, left_right_correlation: 0.5}}
    - {name: iso-B, road: {kind: iso8608, class: B, seed: 22, left_right_correlation: 0.5}}
    - {name: iso-C, road: {kind: iso8608, class: C, seed: 23, left_right_correlation: 0.5}}
    - {name: iso-D, road: {kind: iso8608, class: D, seed: 24, left_right_correlation: 0.5}}
  speeds_m_s: [20]
  parameter_combination: one_at_a_time
  parameters:
    model.error.masses: [-0.1, 0.1]
    model.error.springs: [-0.1, 0.1]
    model.error.dampers: [-0.1, 0.1]
    model.error.tyres: [-0.1, 0.1]
    model.error.hydraulics: [-0.1, 0.1]
