# The active car on a random road of ISO 8608 class C (an average road) at 20 m/s, the same
# road for every run with this seed. docs/scenarios.md: the road keys.
#   suspd --scenario scenarios/examples/iso-road.yaml --pace fast --until 10 --record iso.csv
name: iso-road
duration_s: 10.0
road:
  kind: iso8608
  class: C
  speed_m_s: 20.0
  seed: 1
  left_right_correlation: 0.5
controller:
  mode: smc
  smc:
    k1: [7, 7, 7]
initial_state:
  wheels_on_road: true
