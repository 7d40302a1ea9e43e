# Fig. 7: the front-right load cell breaks down (measured P_fr = 0) at 0.5 s. No observer
# covers it: with FTC on, the supervisor declares it critical.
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
initial_state:
  wheels_on_road: true
ftc:
  enabled: false
events:
  - {at_s: 0.5, fault: {sensor: force_fr, kind: breakdown}}
