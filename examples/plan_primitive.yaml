# The published demo of Mueller, Hehn & D'Andrea's motion primitive (theory.md F.1): from rest
# at (0, 0, 2) to (1, 0, 1) in T = 1 s, arriving with v = (0, 0, 1) and a = (0, 9.81, 0);
# thrust in [5, 25] m/s^2, body rates <= 20 rad/s, the floor z = 0. Both tests find it feasible.
name: plan_primitive
description: "Motion primitive: the reference repository's demo (feasible)"
kind: primitive
vehicle:
  f_min: 5
  f_max: 25
  omega_max: 20
environment:
  floor: 0
min_section: 0.02
primitive:
  start: {position: [0, 0, 2], velocity: [0, 0, 0], acceleration: [0, 0, 0]}
  end: {position: [1, 0, 1], velocity: [0, 0, 1], acceleration: [0, 9.81, 0]}
  duration: 1.0
