# A fleet file: four active cars on ISO 8608 roads in one suspd, each with keys of its own
# merged over the scenario's (docs/suspd.md, "Several vehicles in one process").
#   suspd --scenario scenarios/fleets/iso-fleet.yaml --pace fast --until 10
#   suspd --scenario scenarios/fleets/iso-fleet.yaml --vehicles car3,car4   # two of them
# Every vehicle's keys are checked as the file's own: a bad one is refused before anything
# joins the domain, with the line of the key.
name: iso-fleet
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
ftc:
  enabled: true
vehicles:
  - id: car1                        # the scenario as it stands
  - id: car2
    road: {seed: 2}                 # another road of the same class
  - id: car3
    road: {class: D, speed_m_s: 15.0}
    events:                         # a heave sensor breakdown, rebuilt by the observer
      - {at_s: 2.0, fault: {sensor: heave, kind: breakdown}}
  - id: car4
    controller: {mode: passive}     # the baseline beside them
