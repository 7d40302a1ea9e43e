# Passive until 2 s, then the sliding-mode cascade engages (bump-free sequence), on the
# paper's road. Shows how long the bounded layer-1 law takes to calm a car already moving.
name: passive-to-active
duration_s: 8.0
road:
  kind: sine
  amplitude_m: {fr: 0.1, fl: 0.05, rr: 0.1, rl: 0.05}
  frequency_rad_s: 9.0
  speed_m_s: 20.0
controller:
  mode: passive
initial_state:
  wheels_on_road: true
events:
  - {at_s: 2.0, mode: smc}
