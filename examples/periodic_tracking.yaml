# MPC for tracking periodic references (Limon et al., IEEE TAC 61(4) 2016,
# mpc::PeriodicMpcForTracking) and the harmonic MPC (Krupa et al., mpc::HarmonicMpcForTracking) on
# the seed's double integrator (|x|inf <= 5, |u|inf <= 0.3, y = x1), period T = 20 samples, N = 5,
# from x0 = (2.91, -1.4) for ten periods: a square wave between the seed's r2 = 4.5 and r1 = -2
# and a sinusoid of amplitude 7 (beyond the state bound) by the periodic MPC, and the sinusoid by
# the HMPC. Neither reference is reachable: the loop converges to the admissible periodic
# trajectory minimising the offset cost V_p (V_h), whose output y_r is the trace's r_a. `run`
# prints the limit cycle's V_p (V_h), the largest |y - y_r| and |y - r| over the last period and
# |x(k+T) - x(k)|. Weights: the library's defaults (Q = R = I, S = 100 I, lambda = 0.99; the
# HMPC's cones with M = 20 facets).
name: periodic_tracking
description: "Periodic and harmonic MPC for tracking, seed double integrator, T = 20"
model:
  A: [[1, 1], [0, 1]]
  B: [[0, 0.5], [1, 0.5]]
  C: [[1, 0]]
constraints:
  x: {min: -5, max: 5}
  u: {min: -0.3, max: 0.3}
controller:
  kind: periodic_mpc_for_tracking
  N: 5                 # the period T: the periodic reference's, 20 samples
plant:
  x0: [2.91, -1.4]
reference:
  kind: periodic
  shape: square        # r(j) = 4.5 for j < T/2, -2 after
  period: 20
  high: 4.5
  low: -2
duration: 200
variants:
  - name: periodic_square
    description: "periodic MPC, square wave 4.5 / -2"
    expect:
      max_constraint_violation: {max: 1.0e-9}
  - name: periodic_sine
    description: "periodic MPC, sinusoid of amplitude 7"
    reference: {kind: periodic, shape: sine, period: 20, amplitude: 7}
    expect:
      max_constraint_violation: {max: 1.0e-9}
  - name: harmonic_sine
    description: "harmonic MPC, sinusoid of amplitude 7"
    controller: {kind: harmonic_mpc_for_tracking, N: 5}
    reference: {kind: periodic, shape: sine, period: 20, amplitude: 7}
    expect:
      max_constraint_violation: {max: 1.0e-9}
