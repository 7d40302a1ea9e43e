# Fig. 7: the front-right load cell breaks down (measured P_fr = 0) at 0.5 s. No observer
# covers it: with FTC on, the supervisor declares it critical, as the paper does
# (ftc.critical: continue below; the default, safe, would put the front-right corner in bypass
# and reallocate its share: docs/safe-mode.md).
name: paper-force-fault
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
    # +-0.9 Ps in 90.5 % of this run's samples (36 208 of 40 001), as the end-of-run
    # summary of `suspd --scenario scenarios/paper/force-fault.yaml --pace fast` counts them.
    k1: [7, 7, 7]
initial_state:
  wheels_on_road: true
ftc:
  enabled: false
  source: truth  # when switched on: the paper's assumed FDI, as in heave-fault-ftc.yaml
  critical: continue  # the paper's "critical": labelled, the faulty reading kept
events:
  - {at_s: 0.5, fault: {sensor: force_fr, kind: breakdown}}
