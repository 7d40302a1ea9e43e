# Rough roads that drive readings to their sensors' range limits: ISO 8608 class E at 40 m/s
# (the wheel velocity reaches its +-5 m/s range) and class F at 8 m/s, 60 s fault-free, the
# exact model and no noise; each also runs the heave breakdown at 0.5 s. A reading held at its
# range is "saturated, not valid", never a fault: the fault-free runs must raise no alarm.
#   suspsim campaign scenarios/campaigns/robustness/extreme-roads.yaml --out out/robustness/extreme-roads
name: robust-extreme-roads
description: >-
  Fault-free driving for 60 s and the heave breakdown at 0.5 s on ISO 8608 class E at 40 m/s
  and class F at 8 m/s, the exact model, no sensor noise, fault tolerance on the detector.
base:
  scenario: ../../examples/iso-road.yaml
  set:
    duration_s: 60.0
    ftc.source: detector
window_s: [1.0, end]
grid:
  sensors: [heave]
  kinds:
    breakdown: {}
  onsets_s: [0.5]
  durations_s: [permanent]
  ftc: [on]
  roads:
    - {name: iso-E-40, road: {kind: iso8608, class: E, seed: 41, left_right_correlation: 0.5, speed_m_s: 40.0}}
    - {name: iso-F-8, road: {kind: iso8608, class: F, seed: 42, left_right_correlation: 0.5, speed_m_s: 8.0}}
