# Fig. 6: the heave accelerometer breaks down (reads 0 for z and dz) at 0.5 s; no compensation.
name: paper-heave-fault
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
  enabled: false
events:
  - {at_s: 0.5, fault: {sensor: heave, kind: breakdown}}
