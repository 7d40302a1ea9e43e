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
  smc:
    # The reference suggests K1 = 4; with it the road's disturbance exceeds the switching
    # gain, the body never reaches the sliding regime, and neither sensor fault of Figs. 6-7
    # shows the paper's effect (heave improves under a heave fault; roll stays at 0.63x
    # passive under the load-cell fault). K1 = 7 reaches sliding and each
    # sensor fault does (docs/claims.md: all but Fig. 7 on RMS). This car applies no demand
    # (P_d clipped in 0 samples); the active car on this road has P_d clipped to +-0.9 Ps in
    # 57.8 % of its samples (23 129 of 40 001), as the end-of-run summary of
    # `suspd --scenario scenarios/paper/active.yaml --pace fast` counts them.
    k1: [7, 7, 7]
initial_state:
  # The printed eq. (5) puts the rear road at 0.098 m / 0.049 m at t = 0; the wheels start
  # there, not 0.1 m below it, so the run does not open with a tyre step (reference §7.1).
  wheels_on_road: true
