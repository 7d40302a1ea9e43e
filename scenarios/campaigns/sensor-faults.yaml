# Every sensor x every fault kind at one stated magnitude, fault tolerance off and on, on the
# paper's road (the active car of scenarios/paper/active.yaml, K1 = 7), onset 0.5 s, 4 s:
# 15 x 7 x 2 = 210 fault runs, plus the fault-free active run and the passive run.
#   suspsim campaign scenarios/campaigns/sensor-faults.yaml --out out/sensor-faults
name: sensor-faults
description: >-
  The paper's 15 sensors, each with each of the seven fault kinds from 0.5 s to the end of a
  4 s run on the paper's road, with fault tolerance off and on. Magnitudes are stated per
  sensor group in its own units: heave (z [m] and dz [m/s]), pitch and roll (angle [rad] and
  rate [rad/s]), wheel (z_u [m], dz_u [m/s]), spool (z_v [m], travel 0.01 m) and force (the
  load pressure P [Pa], supply 1.03e7 Pa).
base:
  scenario: ../paper/active.yaml
  set:
    duration_s: 4.0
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
  ftc: [off, on]
verdicts:
  negligible_ratio: 1.1
  compensated_ratio: 1.1
  critical_passive_fraction: 0.5
