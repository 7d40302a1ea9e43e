# The fault detector's detection benchmark (docs/concepts.md, "Fault detection"): every sensor, four
# fault kinds at five magnitudes each (breakdown and stuck besides), on ISO 8608 roads of
# classes A-D at 20 m/s, five onsets each: 20 cases per sensor x kind x magnitude, the
# detector in the loop (ftc.source: detector, fault tolerance on).
#   scripts/fdi_benchmark.sh   (runs this and the other fdi-* campaigns, then the report)
name: fdi-benchmark
description: >-
  Detection and isolation of every single sensor fault: the 15 sensors with a breakdown, a
  stuck reading, offsets and gains at five magnitudes each, from one of five onsets to the
  end of a 2 s run on ISO 8608 roads of classes A-D at 20 m/s, with fault tolerance acting on
  the fault detector. Offsets are in each sensor group's units, applied to both states a
  sensor gives (heave: m and m/s; pitch, roll: rad and rad/s; wheel: m and m/s; spool: m;
  force: Pa).
base:
  scenario: ../examples/iso-road.yaml
  set:
    duration_s: 2.0
    ftc.source: detector
window_s: [0.5, end]
grid:
  sensors: all
  kinds:
    breakdown: {}
    stuck:
      value: [last]
    offset:
      value:
        heave: [0.0002, 0.0005, 0.001, 0.002, 0.005]
        pitch: [0.0002, 0.0005, 0.001, 0.002, 0.005]
        roll: [0.0002, 0.0005, 0.001, 0.002, 0.005]
        wheel: [0.0002, 0.0005, 0.001, 0.002, 0.005]
        spool: [1.0e-5, 2.0e-5, 5.0e-5, 1.0e-4, 2.0e-4]
        force: [2.0e4, 5.0e4, 1.0e5, 2.0e5, 5.0e5]
    gain:
      value: [0.99, 0.98, 0.95, 0.9, 0.8]
  onsets_s: [0.6, 0.8, 1.0, 1.2, 1.4]
  durations_s: [permanent]
  ftc: [on]
  roads:
    - {name: iso-A, road: {kind: iso8608, class: A, seed: 21, left_right_correlation: 0.5}}
    - {name: iso-B, road: {kind: iso8608, class: B, seed: 22, left_right_correlation: 0.5}}
    - {name: iso-C, road: {kind: iso8608, class: C, seed: 23, left_right_correlation: 0.5}}
    - {name: iso-D, road: {kind: iso8608, class: D, seed: 24, left_right_correlation: 0.5}}
  speeds_m_s: [20]
