# The shipped sensor-fault matrix (../sensor-faults.yaml: every sensor x every kind from 0.5 s,
# the paper's road, 4 s) with fault tolerance on and a model 10 % off, one parameter group at
# a time and each sign, the detector told of the 10 %: is any row worse than passive?
# 15 x 7 x 11 model points = 1155 fault runs, plus each point's fault-free and passive runs.
#   suspsim campaign scenarios/campaigns/robustness/closed-loop-10.yaml --out out/robustness/closed-loop-10
name: robust-closed-loop-10
description: >-
  The paper's 15 sensors with each of the seven fault kinds from 0.5 s to the end of a 4 s run
  on the paper's road, fault tolerance on (the detector's isolation, the safe degraded mode),
  the model 10 % off in one parameter group at a time (each sign), the detector told of 10 %.
base:
  scenario: ../../paper/active.yaml
  set:
    duration_s: 4.0
    ftc.source: detector
    model.uncertainty.masses: 0.1
    model.uncertainty.springs: 0.1
    model.uncertainty.dampers: 0.1
    model.uncertainty.tyres: 0.1
    model.uncertainty.hydraulics: 0.1
window_s: [0.5, end]
grid:
  sensors: all
  kinds:
    breakdown: {}
    stuck:
      value: [last]
    offset:
      value: {heave: 0.01, pitch: 0.01, roll: 0.01, wheel: 0.01, spool: 0.001, force: 1.0e6}
    gain:
      value: [0.5]
    drift:
      value: {heave: 0.01, pitch: 0.01, roll: 0.01, wheel: 0.01, spool: 0.001, force: 1.0e6}
    noise:
      sigma: {heave: 0.005, pitch: 0.005, roll: 0.005, wheel: 0.005, spool: 5.0e-4, force: 5.0e5}
    outliers:
      amplitude: {heave: 0.05, pitch: 0.05, roll: 0.05, wheel: 0.05, spool: 0.005, force: 5.0e6}
      rate_hz: [100]
  onsets_s: [0.5]
  durations_s: [permanent]
  ftc: [on]
  parameter_combination: one_at_a_time
  parameters:
    model.error.masses: [-0.1, 0.1]
    model.error.springs: [-0.1, 0.1]
    model.error.dampers: [-0.1, 0.1]
    model.error.tyres: [-0.1, 0.1]
    model.error.hydraulics: [-0.1, 0.1]
verdicts:
  negligible_ratio: 1.1
  compensated_ratio: 1.1
  critical_passive_fraction: 0.5
