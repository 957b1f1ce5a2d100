# Offset-free control (seed eqs. (10)-(11), theory.md D) of the nonlinear CSTR of Pannocchia &
# Rawlings (AIChE J. 49(2), 2003, example 1). The plant is the nonlinear reactor (sim::CstrPlant,
# RK4, parameters sim::CstrParameters); the prediction model its linearisation at the steady state
# (c, T, h) = (0.878 kmol/m3, 324.5 K, 0.659 m), (Tc, F) = (300 K, 0.1 m3/min), sample time 1 min;
# the loop runs in deviation variables around that steady state. The controller is the exact
# steady-state target for the controlled outputs c and h with the LQR law around it; the
# unmeasured inlet flow F0 steps up by 10 % at t = 10 min. The variants compare the paper's
# disturbance model (n_d = p = 3: offset-free) with output disturbances on c and h only
# (n_d = 2 < p: an offset remains, the paper's point). 61 samples: the last row is the state at
# t = 60 min.
name: cstr_offset_free
description: "Nonlinear CSTR, inlet flow +10% at t = 10 min: disturbance model n_d = 3 vs n_d = 2"
model:
  kind: linearised_plant       # sim::cstr_linearise at the plant's steady state, C = I
  sample_time: 1
plant:
  kind: cstr                   # parameters: the library's defaults (sim::CstrParameters)
  disturbance: {inlet_flow: 0.1, start: 10}   # F0 -> 1.1 F0 from t = 10 min
# The physical range in deviation variables (c, T, h >= 0; Tc, F >= 0; at most ten times the
# steady state): inactive along the run, it gives the target problem its compact Z.
constraints:
  x:
    min: [-0.8778251902921006, -324.49660855594368, -0.65900000000000003]
    max: [7.9004267126289056, 2920.469477003493, 5.931]
  u:
    min: [-300, -0.10000000000000001]
    max: [2700, 0.90000000000000002]
controller:
  kind: target                 # exact target (Muske & Rawlings) + LQR, mpc::TargetLqr
  outputs: [1, 3]              # the controlled outputs c and h
  # The paper's weights scaled by the steady state: Q = diag(1/x_s^2), R = diag(1/u_s^2)
  # (printed to 17 digits, i.e. exactly).
  Q: [1.2977287357683984, 9.4968521243821796e-06, 2.3026565748904511]
  R: [1.1111111111111112e-05, 99.999999999999986]
estimator:
  kind: offset_free
  # d1 on c, d2 on h (output disturbances), d3 entering like the outlet flow F.
  disturbance: {outputs: [1, 3], inputs: [2]}
  Qx: 1.0e-5
  Qd: [1.0e-5, 1.0e-5, 1.0]    # the last disturbance driven hardest
  # Measurement noise 5e-4 of the steady-state values: Rv = diag((5e-4 x_s)^2).
  Rv: [1.9264426617784066e-07, 0.02632451224107734, 1.0857025000000003e-07]
reference:
  kind: piecewise_constant
  steps:
    - {time: 0, value: [0, 0]}   # stay at the steady state's c and h
duration: 61
variants:
  - name: paper_disturbance_model
    description: "n_d = 3: output disturbances on c and h, input disturbance like F: no offset"
    expect:
      final_tracking_error: {max: 1.0e-9}
  - name: output_disturbances_only
    description: "n_d = 2: output disturbances on c and h only: c and h keep an offset"
    estimator:
      kind: offset_free
      disturbance: {outputs: [1, 3]}
      Qx: 1.0e-5
      Qd: [1.0e-5, 1.0]
      Rv: [1.9264426617784066e-07, 0.02632451224107734, 1.0857025000000003e-07]
    expect:
      final_tracking_error: {min: 0.05, max: 0.2}
