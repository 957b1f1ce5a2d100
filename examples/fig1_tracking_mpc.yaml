# The seed's Fig. 1: the tracking MPC (6) on the double integrator of theory.md B.1, with the
# LQR terminal set X_f(r) and N = 3. From x0 = (2.91, -1.83) it reaches r1 = -2; the sets
# command draws X_f(r), X_3(r) for r1 = -2 and r2 = 4.5 and X_10(r2).
name: fig1_tracking_mpc
description: "Tracking MPC (6), N = 3, LQR terminal set: x0 -> r1 = -2 (seed Fig. 1)"
model:
  A: [[1, 1], [0, 1]]
  B: [[0, 0.5], [1, 0.5]]
  C: [[1, 0]]
constraints:
  x: {min: -5, max: 5}
  u: {min: -0.3, max: 0.3}
controller:
  kind: tracking_mpc
  N: 3
  Q: 1          # Q = I (theory.md B.2)
  R: 1
  terminal: invariant_set
  target: {Qs: 100, Rs: 1}
  solver: {tolerance: 1.0e-8}  # QP tolerance (the library default is 1e-9)
plant:
  x0: [2.91, -1.83]
reference:
  kind: piecewise_constant
  steps:
    - {time: 0, value: -2}
duration: 40
sets:
  references: [-2, 4.5]
  horizons: [3, 10]
