# Rapid replanning (Mueller et al. 2015, Sec. V): every 0.1 s the cheapest feasible primitive
# towards a goal moving at 0.5 m/s is recomputed from the state reached, inside an arena with
# a floor.
name: plan_replanning
description: "Replanning every 0.1 s to intercept a goal moving at 0.5 m/s"
kind: replanning
vehicle:
  f_min: 5
  f_max: 30
  omega_max: 10
  v_max: 5
environment:
  floor: 0
  arena: {lower: [-4, -3, 0], upper: [4, 3, 3]}
sample_time: 0.02
replanning:
  start: {position: [-2, -1, 1], velocity: [0, 0, 0], acceleration: [0, 0, 0]}
  goal: {kind: moving, position: [1, 1, 1.5], velocity: [0.5, 0, 0]}
  period: 0.1
  duration: 4
  min_duration: 0.5
  max_duration: 3.0
  num_durations: 11
