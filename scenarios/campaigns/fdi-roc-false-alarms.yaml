# The detector's ROC, false-alarm side: fault-free driving on ISO A-D at 15 and 25 m/s, 60 s
# each (8 minutes per scale), the detector in the loop, at the threshold scales of
# fdi-roc.yaml. The fault-free rows are the ones counted; the grid's one fault (a late heave
# breakdown) is there because a campaign needs a fault axis.
name: fdi-roc-false-alarms
description: >-
  Fault-free driving on ISO 8608 roads A-D at 15 and 25 m/s, 60 s each, with every detector
  threshold scaled by fdi.threshold_scale: the false alarms per hour at each scale.
base:
  scenario: ../examples/iso-road.yaml
  set:
    duration_s: 60.0
    ftc.source: detector
window_s: [1.0, end]
grid:
  sensors: [heave]
  kinds:
    breakdown: {}
  onsets_s: [59.0]
  durations_s: [permanent]
  ftc: [on]
  roads:
    - {name: iso-A, road: {kind: iso8608, class: A, seed: 41, left_right_correlation: 0.5}}
    - {name: iso-B, road: {kind: iso8608, class: B, seed: 42, left_right_correlation: 0.5}}
    - {name: iso-C, road: {kind: iso8608, class: C, seed: 43, left_right_correlation: 0.5}}
    - {name: iso-D, road: {kind: iso8608, class: D, seed: 44, left_right_correlation: 0.5}}
  speeds_m_s: [15, 25]
  parameters:
    fdi.threshold_scale: [0.01, 0.02, 0.05, 0.1, 0.2, 0.5, 1.0, 2.0, 4.0]
