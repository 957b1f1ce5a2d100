# A minimum-snap trajectory through five waypoints (MINCO banded solve, theory.md F.4), at rest
# at both ends; thrust, body rates, speed and the floor are checked on the samples.
name: plan_waypoints
description: "Minimum-snap trajectory through 5 waypoints, at rest at both ends"
kind: waypoints
vehicle:
  f_min: 5
  f_max: 30
  omega_max: 20
  v_max: 5
environment:
  floor: 0
sample_time: 0.02
waypoints:
  points:
    - [0, 0, 1]
    - [2, 0, 1.5]
    - [2, 2, 2]
    - [0, 2, 1.5]
    - [0, 0, 1]
  durations: [2, 2, 2, 2]
  order: 4
