# Actuator fault (bypass): the rear-right actuator's bypass valve sticks open: it carries no force, as in passive.
# The paper's road and active car (scenarios/paper/active.yaml), the fault at 0.5 s, 4 s, with
# fault tolerance on: the supervisor knows the fault (ground truth, after
# ftc.detection_delay_s) and layer 1 reallocates the body demand over the actuators left.
# `--set ftc.enabled=false` is the same fault without reallocation (docs/concepts.md, "Actuator faults").
name: actuator-bypass
description: >-
  The rear-right actuator's bypass valve sticks open: it carries no force, as in passive; paper road, smc with K1 = 7, fault at 0.5 s, reallocation on.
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
    k1: [7, 7, 7]
initial_state:
  wheels_on_road: true
ftc:
  enabled: true
  detection_delay_s: 0.0
events:
  - {at_s: 0.5, fault: {actuator: rr, kind: bypass}}
