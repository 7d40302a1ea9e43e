# The closed loop with the detector acting, against ground truth and against no fault
# tolerance: sensor-faults.yaml's grid (15 sensors x 7 kinds, paper road, onset 0.5 s, 4 s)
# with the supervisor's source as an axis. scripts/fdi_benchmark.sh tabulates RMS zdd,
# thetadd, phidd per sensor for off, truth and detector.
name: fdi-closed-loop
description: >-
  The paper's 15 sensors with each of the seven fault kinds from 0.5 s on the paper's road,
  fault tolerance off, and on with the supervisor told by ground truth or by the fault
  detector.
base:
  scenario: ../paper/active.yaml
  set:
    duration_s: 4.0
window_s: [1.0, end]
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
  parameters:
    ftc.source: [truth, detector]
