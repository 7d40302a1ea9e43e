# Random sensor faults: 200 draws of a sensor, a kind, its magnitude, an onset, a duration and
# a seed, each run with fault tolerance off and on (400 fault runs), on the paper's road.
# Ranges are about the magnitudes of sensor-faults.yaml (x0.1 to x2, both signs for offsets
# and drifts); sampled numbers keep four significant digits, so a row shows exactly what ran.
#   suspsim campaign scenarios/campaigns/monte-carlo.yaml --out out/monte-carlo
name: monte-carlo
description: >-
  200 random sensor faults (sensor, kind, magnitude, onset in [0.3, 2] s, permanent or 0.5 s or
  1 s long, seed 1-4) on the paper's road, each with fault tolerance off and on.
base:
  scenario: ../paper/active.yaml
  set:
    duration_s: 4.0
window_s: [0.3, end]
sampling:
  draws: 200
  seed: 7
grid:
  sensors: all
  kinds:
    breakdown: {}
    stuck:
      value: [last]
    offset:
      value:
        heave: {uniform: [-0.02, 0.02]}
        pitch: {uniform: [-0.02, 0.02]}
        roll: {uniform: [-0.02, 0.02]}
        wheel: {uniform: [-0.02, 0.02]}
        spool: {uniform: [-0.002, 0.002]}
        force: {uniform: [-2.0e6, 2.0e6]}
    gain:
      value: {uniform: [0.2, 1.8]}
    drift:
      value:
        heave: {uniform: [-0.02, 0.02]}
        pitch: {uniform: [-0.02, 0.02]}
        roll: {uniform: [-0.02, 0.02]}
        wheel: {uniform: [-0.02, 0.02]}
        spool: {uniform: [-0.002, 0.002]}
        force: {uniform: [-2.0e6, 2.0e6]}
    noise:
      sigma:
        heave: {log_uniform: [5.0e-4, 0.01]}
        pitch: {log_uniform: [5.0e-4, 0.01]}
        roll: {log_uniform: [5.0e-4, 0.01]}
        wheel: {log_uniform: [5.0e-4, 0.01]}
        spool: {log_uniform: [5.0e-5, 1.0e-3]}
        force: {log_uniform: [5.0e4, 1.0e6]}
    outliers:
      amplitude:
        heave: {log_uniform: [0.005, 0.1]}
        pitch: {log_uniform: [0.005, 0.1]}
        roll: {log_uniform: [0.005, 0.1]}
        wheel: {log_uniform: [0.005, 0.1]}
        spool: {log_uniform: [5.0e-4, 0.01]}
        force: {log_uniform: [5.0e5, 1.0e7]}
      rate_hz: {uniform: [10, 500]}
  onsets_s: {uniform: [0.3, 2.0]}
  durations_s: [permanent, 0.5, 1.0]
  seeds: {integers: [1, 4]}
  ftc: [off, on]
