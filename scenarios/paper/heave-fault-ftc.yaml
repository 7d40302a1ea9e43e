# Fig. 9: the heave sensor breaks down at 0.5 s; the supervisor feeds the observer's estimate
# of z and dz to the controller (detection delay 0 s, the paper assumes an FDI).
name: paper-heave-fault-ftc
duration_s: 4.0
road:
  kind: sine
  amplitude_m: {fr: 0.1, fl: 0.05, rr: 0.1, rl: 0.05}
  frequency_rad_s: 9.0
  speed_m_s: 20.0
  rear_delay: advance
controller:
  mode: smc
  smc:
    # The reference suggests K1 = 4; with it the road's disturbance exceeds the switching
    # gain, the body never reaches the sliding regime, and neither sensor fault of Figs. 6-7
    # shows the paper's effect (heave improves under a heave fault; roll stays at 0.63x
    # passive under the load-cell fault). K1 = 7 reaches sliding and each
    # sensor fault does (docs/claims.md: all but Fig. 7 on RMS). The price: P_d is clipped to
    # +-0.9 Ps in 57.7 % of this run's samples (23 091 of 40 001), as the end-of-run
    # summary of `suspd --scenario scenarios/paper/heave-fault-ftc.yaml --pace fast` counts them.
    k1: [7, 7, 7]
initial_state:
  wheels_on_road: true
ftc:
  enabled: true
  # The paper assumes an FDI module: the supervisor is told by the fault model (ground truth).
  # Fig. 9's twin with the fault detector instead: source: detector (docs/paper/report.md).
  source: truth
  detection_delay_s: 0.0
events:
  - {at_s: 0.5, fault: {sensor: heave, kind: breakdown}}
