# The paper's road (eq. 5) on the passive suspension: the baseline of Fig. 4.
name: paper-passive
description: >-
  Passive suspension (no actuator force) on the paper's sine road: w = 9 rad/s, 0.1 m under
  the right wheels, 0.05 m under the left, v = 20 m/s, rear input advanced by L/v as printed.
duration_s: 4.0
road:
  kind: sine
  amplitude_m: {fr: 0.1, fl: 0.05, rr: 0.1, rl: 0.05}
  frequency_rad_s: 9.0
  speed_m_s: 20.0
  rear_delay: advance
controller:
  mode: passive
initial_state:
  # The printed eq. (5) puts the rear road at 0.098 m / 0.049 m at t = 0; the wheels start
  # there, not 0.1 m below it, so the run does not open with a tyre step (reference §7.1).
  wheels_on_road: true
