# The seed's Fig. 2: the MPC for tracking (8) with N = 3 on the same double integrator.
# r = 4.5 for k <= 30, then -2; feasible at every step although x0 is outside X_3(4.5).
name: fig2_mpc_for_tracking
description: "MPC for tracking (8), N = 3: r = 4.5 then -2 from x0 = (2.91, -1.83) (seed Fig. 2)"
model:
  A: [[1, 1], [0, 1]]
  B: [[0, 0.5], [1, 0.5]]
  C: [[1, 0]]
constraints:
  x: {min: -5, max: 5}
  u: {min: -0.3, max: 0.3}
controller:
  kind: mpc_for_tracking
  N: 3
  Q: 1
  R: 1
  terminal: invariant_set
  lambda: 0.99
  offset_cost: {kind: state_quadratic, T_scale: 100}   # T = 100 P (Limon 2008)
  target: {Qs: 100, Rs: 1}     # target (5) weights (the library default is Qs = I)
  solver: {tolerance: 1.0e-8}  # QP tolerance (the library default is 1e-9)
plant:
  x0: [2.91, -1.83]
reference:
  kind: piecewise_constant
  steps:
    - {time: 0, value: 4.5}
    - {time: 31, value: -2}
duration: 60
sets:
  references: [-2, 4.5]
  horizons: [3]
