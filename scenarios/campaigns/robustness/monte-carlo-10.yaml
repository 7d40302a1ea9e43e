# The shipped monte-carlo campaign (../monte-carlo.yaml: random sensor faults on the paper's
# road, fault tolerance off and on) with a model off in every parameter group at once, each
# group's error drawn uniformly in +-10 % for each run, the detector told of 10 %: is any row
# with fault tolerance on worse than passive? 400 draws, each with its fault-free and passive
# runs.
#   suspsim campaign scenarios/campaigns/robustness/monte-carlo-10.yaml --out out/robustness/monte-carlo-10
name: robust-monte-carlo-10
description: >-
  400 random sensor faults (sensor, kind, magnitude, onset in [0.3, 2] s, permanent or 0.5 s or
  1 s long, seed 1-4) on the paper's road, each with fault tolerance off and on (the detector's
  isolation, the safe degraded mode), every parameter group of the model off by an error drawn
  in +-10 % for each run, the detector told of 10 %.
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
window_s: [0.3, end]
sampling:
  draws: 400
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
  parameters:
    model.error.masses: {uniform: [-0.1, 0.1]}
    model.error.springs: {uniform: [-0.1, 0.1]}
    model.error.dampers: {uniform: [-0.1, 0.1]}
    model.error.tyres: {uniform: [-0.1, 0.1]}
    model.error.hydraulics: {uniform: [-0.1, 0.1]}
