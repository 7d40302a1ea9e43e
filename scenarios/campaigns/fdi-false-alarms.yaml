# False alarms of the fault detector on random roads: one hour of fault-free driving, ISO 8608
# classes A-D at 15 and 25 m/s (4 x 2 x 450 s), the active car with the detector in the loop
# (ftc.source: detector). Each road and speed also runs the paper's heave breakdown at 0.5 s,
# so that the summary gives its detection and isolation delay on rough roads too.
#   suspsim campaign scenarios/campaigns/fdi-false-alarms.yaml --out out/fdi-false-alarms
name: fdi-false-alarms
description: >-
  One hour of fault-free driving on ISO 8608 roads of classes A-D at 15 and 25 m/s (450 s each)
  with the fault detector in the loop, counting its false alarms; plus the heave breakdown at
  0.5 s on each road and speed, with fault tolerance acting on the detector's isolation.
base:
  scenario: ../examples/iso-road.yaml
  set:
    duration_s: 450.0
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
    - {name: iso-A, road: {kind: iso8608, class: A, seed: 11, left_right_correlation: 0.5}}
    - {name: iso-B, road: {kind: iso8608, class: B, seed: 12, left_right_correlation: 0.5}}
    - {name: iso-C, road: {kind: iso8608, class: C, seed: 13, left_right_correlation: 0.5}}
    - {name: iso-D, road: {kind: iso8608, class: D, seed: 14, left_right_correlation: 0.5}}
  speeds_m_s: [15, 25]
