# The detector's trade-off with a model 5 % off: every threshold scaled together
# (fdi.threshold_scale 0.25 to 4) on two corners of the +-5 % box (masses +, dampers -,
# tyres +, hydraulics -, and springs at each sign), realistic noise, the detector told of the
# 5 %. Fault-free runs give the false alarms per hour; offsets of 1x and 3x each sensor's
# fixed threshold from 1.0 s give the detection rate. ISO 8608 roads A-D at 20 m/s, 5 s.
#   suspsim campaign scenarios/campaigns/robustness/roc-05.yaml --out out/robustness/roc-05
name: robust-roc-05
description: >-
  Offsets of 1x and 3x each sensor's fixed threshold from 1.0 s, and fault-free driving, on
  ISO 8608 roads A-D at 20 m/s for 5 s, every threshold scaled by fdi.threshold_scale, the
  model on two corners of the +-5 % box, realistic noise, the detector told of 5 %.
base:
  scenario: ../../examples/iso-road.yaml
  set:
    duration_s: 5.0
    ftc.source: detector
    sensors.noise: realistic
    model.uncertainty.masses: 0.05
    model.uncertainty.springs: 0.05
    model.uncertainty.dampers: 0.05
    model.uncertainty.tyres: 0.05
    model.uncertainty.hydraulics: 0.05
    model.error.masses: 0.05
    model.error.dampers: -0.05
    model.error.tyres: 0.05
    model.error.hydraulics: -0.05
window_s: [1.0, end]
grid:
  sensors: all
  kinds:
    offset:
      value:
        heave: [1.0e-3, 3.0e-3]
        pitch: [1.0e-3, 3.0e-3]
        roll: [1.0e-3, 3.0e-3]
        wheel: [1.0e-3, 3.0e-3]
        spool: [1.0e-4, 3.0e-4]
        force: [2.0e5, 6.0e5]
  onsets_s: [1.0]
  durations_s: [permanent]
  ftc: [on]
  roads:
    - {name: iso-A, road: {kind: iso8608, class: A, seed: 31, left_right_correlation: 0.5}}
    - {name: iso-B, road: {kind: iso8608, class: B, seed: 32, left_right_correlation: 0.5}}
    - {name: iso-C, road: {kind: iso8608, class: C, seed: 33, left_right_correlation: 0.5}}
    - {name: iso-D, road: {kind: iso8608, class: D, seed: 34, left_right_correlation: 0.5}}
  speeds_m_s: [20]
  parameter_combination: product
  parameters:
    model.error.springs: [-0.05, 0.05]
    fdi.threshold_scale: [0.25, 0.5, 1.0, 2.0, 4.0]
