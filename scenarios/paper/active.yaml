# The paper's road with the three-layer sliding-mode cascade: the active curves of Figs. 4-5.
name: paper-active
description: >-
  Sliding-mode cascade (paper-literal layer 1, Alleyne-Hedrick layers 2-3) on the paper's sine
  road: w = 9 rad/s, 0.1 m right, 0.05 m left, v = 20 m/s, rear input advanced by L/v.
duration_s: 4.0
road:
  kind: sine
  amplitude_m: {fr: 0.1, fl: 0.05, rr: 0.1, rl: 0.05}
  frequency_rad_s: 9.0
  speed_m_s: 20.0
  rear_delay: advance
controller:
  mode: smc
initial_state:
  # The printed eq. (5) puts the rear road at 0.098 m / 0.049 m at t = 0; the wheels start
  # there, not 0.1 m below it, so the run does not open with a tyre step (reference §7.1).
  wheels_on_road: true
