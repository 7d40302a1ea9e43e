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
initial_state:
  wheels_on_road: true
ftc:
  enabled: true
  detection_delay_s: 0.0
events:
  - {at_s: 0.5, fault: {sensor: heave, kind: breakdown}}
