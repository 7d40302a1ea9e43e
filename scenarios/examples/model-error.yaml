# The active car on an ISO 8608 class C road at 20 m/s, its controller, observer and fault
# detector built on a model whose masses and inertias are all 10 % heavier than the car's, and
# every sensor with its realistic nominal noise. docs/model-error.md: the keys.
#   suspd --scenario scenarios/examples/model-error.yaml --pace fast --record model-error.csv
name: model-error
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
model:
  # The model starts as the car (vehicle:, hydraulics: above, none here: the defaults); the
  # error scales each parameter of a group by (1 + fraction).
  error: {masses: 0.1}
  # What the designer allows the model to be off by: the detector's thresholds are told it.
  uncertainty: {masses: 0.1}
sensors:
  noise: realistic
initial_state:
  wheels_on_road: true
