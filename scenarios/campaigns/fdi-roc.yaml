# The detector's ROC, detection side: offsets of 1/20 and 1/5 of the default threshold on
# every sensor, on ISO A-D at 20 m/s, three onsets each, as every threshold is scaled together
# (fdi.threshold_scale) from 0.01 to 4; fdi-roc-false-alarms.yaml gives the false alarms at
# the same scales. scripts/fdi_benchmark.sh draws the curves.
name: fdi-roc
description: >-
  Offsets of 1/20 and 1/5 of the default threshold on each of the 15 sensors (heave, pitch,
  roll, wheels 0.05 and 0.2 mm and mm/s or mrad; LVDTs 5 and 20 um; load cells 1e4 and 4e4 Pa)
  from 0.6, 1.0 or 1.4 s to the end of a 2 s run on ISO 8608 roads A-D at 20 m/s, with every
  detector threshold scaled by fdi.threshold_scale.
base:
  scenario: ../examples/iso-road.yaml
  set:
    duration_s: 2.0
    ftc.source: detector
window_s: [0.5, end]
grid:
  sensors: all
  kinds:
    offset:
      value:
        heave: [5.0e-5, 2.0e-4]
        pitch: [5.0e-5, 2.0e-4]
        roll: [5.0e-5, 2.0e-4]
        wheel: [5.0e-5, 2.0e-4]
        spool: [5.0e-6, 2.0e-5]
        force: [1.0e4, 4.0e4]
  onsets_s: [0.6, 1.0, 1.4]
  durations_s: [permanent]
  ftc: [on]
  roads:
    - {name: iso-A, road: {kind: iso8608, class: A, seed: 31, left_right_correlation: 0.5}}
    - {name: iso-B, road: {kind: iso8608, class: B, seed: 32, left_right_correlation: 0.5}}
    - {name: iso-C, road: {kind: iso8608, class: C, seed: 33, left_right_correlation: 0.5}}
    - {name: iso-D, road: {kind: iso8608, class: D, seed: 34, left_right_correlation: 0.5}}
  speeds_m_s: [20]
  parameters:
    fdi.threshold_scale: [0.01, 0.02, 0.05, 0.1, 0.2, 0.5, 1.0, 2.0, 4.0]
