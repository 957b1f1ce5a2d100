"""Python bindings of the mpc layer on the seed's double integrator (theory.md B)."""
import numpy as np
import pytest

import trackmpc as t


def di():
    A = np.array([[1.0, 1.0], [0.0, 1.0]])
    B = np.array([[0.0, 0.5], [1.0, 0.5]])
    C = np.array([[1.0, 0.0]])
    return t.LinearModel(A, B, C)


def Z():
    return t.Constraints.symmetric_box(2, 5.0, 2, 0.3)


X0 = np.array([2.91, -1.83])


def test_target_values_and_unreachable():
    target = t.SteadyStateTarget(di(), Z())
    assert target.parametrisation.n_theta == 2
    assert target.parametrisation.steady_state_rank == 3
    res = target.solve(np.array([-2.0]))
    assert res.status == t.Status.Optimal and res.admissible
    np.testing.assert_allclose(res.x_s, [-2.0, 0.0], atol=1e-7)
    np.testing.assert_allclose(res.u_s, [0.0, 0.0], atol=1e-7)
    far = target.solve(np.array([6.0]))
    assert not far.admissible
    np.testing.assert_allclose(far.x_s, [4.95, 0.0], atol=1e-7)
    assert target.solve(np.array([1.0, 2.0])).status == t.Status.InvalidInput


def test_tracking_mpc_fig1_facts():
    s = t.TrackingMpcSettings()
    s.horizon = 3
    mpc = t.TrackingMpc(di(), Z(), s)
    assert mpc.is_feasible(X0, np.array([-2.0]))
    assert not mpc.is_feasible(X0, np.array([4.5]))
    assert mpc.terminal_set_facets(np.array([-2.0])) == 4
    assert mpc.terminal_set_facets(np.array([4.5])) == 5
    V = mpc.feasible_set(np.array([-2.0]))
    assert V.shape[0] == 2 and V.shape[1] >= 4
    res = mpc.control(X0, np.array([-2.0]))
    assert res.status == t.Status.Optimal
    assert res.x_pred.shape == (2, 4) and res.u_pred.shape == (2, 3)
    bad = mpc.control(X0, np.array([4.5]))
    assert bad.status == t.Status.PrimalInfeasible
    assert bad.fallback == t.Fallback.ShiftedPlan
    assert np.all(np.abs(bad.u) <= 0.3 + 1e-12)


def fig2_loop(steps=70, switch=31, x0=X0):
    """The seed's Fig. 2 closed loop: r = 4.5 for k < switch, -2 afterwards."""
    mft = t.MpcForTracking(di(), Z())
    plant = t.LtiPlant(di(), x0)
    ref = t.Reference.piecewise([0, switch], [np.array([4.5]), np.array([-2.0])])
    return mft, t.ClosedLoop(plant, mft, ref, t.ClosedLoopSettings(steps=steps))


def test_mpc_for_tracking_fig2_closed_loop():
    mft, loop = fig2_loop()
    assert mft.gamma_iterations >= 1 and mft.gamma_facets > 4
    trace = loop.run()
    assert len(trace) == 70 and loop.sample == 70
    assert trace.failed_steps() == 0
    assert all(s == t.Status.Optimal for s in trace.status)
    assert all(f == t.Fallback.NoFallback for f in trace.fallback)
    assert trace.x.shape == (70, 2) and trace.u.shape == (70, 2) and trace.x_s.shape == (70, 2)
    np.testing.assert_allclose(trace.x[0], X0)
    np.testing.assert_allclose(trace.time, np.arange(70.0))
    assert np.max(np.abs(trace.u)) <= 0.3 + 1e-9
    assert np.max(np.abs(trace.x)) <= 5.0 + 1e-9
    assert trace.r_a[0, 0] < 0.0  # theory.md B.5: the artificial reference starts negative
    np.testing.assert_allclose(trace.r[:31, 0], 4.5)
    np.testing.assert_allclose(trace.r[31:, 0], -2.0)
    np.testing.assert_allclose(trace.y[:, 0], trace.x[:, 0], atol=1e-15)  # y = x1, D = 0
    assert trace.iterations[0] >= 1 and min(trace.iterations) >= 0  # hot starts may need 0
    # x_end is the state after the last step: A x(69) + B u(69)
    np.testing.assert_allclose(trace.x_end, di().A @ trace.x[-1] + di().B @ trace.u[-1],
                               atol=1e-12)
    np.testing.assert_allclose(trace.x_end, [-2.0, 0.0], atol=1e-6)
    Xt = mft.feasible_set()
    Zs = mft.steady_state_projection()
    assert Zs.shape == (2, 4)
    np.testing.assert_allclose(np.max(Zs[1]), 0.1485, atol=1e-7)
    assert Xt.shape[0] == 2


def test_fig2_converges_to_each_setpoint():
    # Long enough holds for both setpoints: y -> 4.5 before the switch, then -> -2.
    _, loop = fig2_loop(steps=160, switch=80)
    statuses = []
    while True:
        st = loop.step()
        statuses.append(st)
        if st != t.Status.Working:
            break
    assert statuses[-1] == t.Status.Ok and statuses[:-1] == [t.Status.Working] * 159
    assert loop.step() == t.Status.Ok  # finished: does nothing
    tr = loop.trace
    assert len(tr) == 160
    assert all(s == t.Status.Optimal for s in tr.status)
    np.testing.assert_allclose(tr.x[79], [4.5, 0.0], atol=1e-6)
    np.testing.assert_allclose(tr.r_a[79], [4.5], atol=1e-6)
    np.testing.assert_allclose(tr.x_end, [-2.0, 0.0], atol=1e-6)
    np.testing.assert_allclose(tr.r_a[-1], [-2.0], atol=1e-6)


def test_closed_loop_matches_a_hand_loop():
    # ClosedLoop with a fresh controller gives the same inputs as calling control() by hand.
    _, loop = fig2_loop(steps=40)
    tr = loop.run()
    mft = t.MpcForTracking(di(), Z())
    x = X0.copy()
    for k in range(40):
        r = np.array([4.5 if k < 31 else -2.0])
        res = mft.control(x, r)
        np.testing.assert_allclose(tr.u[k], res.u, atol=1e-12)
        np.testing.assert_allclose(tr.r_a[k], res.y_s, atol=1e-12)
        np.testing.assert_allclose(tr.x_s[k], res.x_s, atol=1e-12)
        assert tr.iterations[k] == res.qp.iterations
        x = di().A @ x + di().B @ res.u
    np.testing.assert_allclose(tr.x_end, x, atol=1e-12)


def test_controllers_share_the_interface():
    ctls = [t.TrackingMpc(di(), Z()), t.MpcForTracking(di(), Z()), t.TargetLqr(di(), Z()),
            t.RedesignedTrackingMpc(di(), Z(), [-2.0, 4.5], [3, 10])]
    names = ["tracking_mpc", "mpc_for_tracking", "target_lqr", "redesigned_tracking_mpc"]
    results = [t.TrackingMpcResult, t.MpcForTrackingResult, t.TargetLqrResult,
               t.TrackingMpcResult]
    for ctl, name, cls in zip(ctls, names, results):
        assert isinstance(ctl, t.Controller)
        assert ctl.name == name
        assert (ctl.nx, ctl.nu, ctl.ny, ctl.nd, ctl.preview) == (2, 2, 1, 0, 0)
        x = np.array([0.5, 0.0])
        a = ctl.control(x, np.array([1.0]))  # r as a p-vector
        b = ctl.control(x, np.array([[1.0, 3.0, -7.0]]))  # r as a p x 3 window: column 0 used
        assert type(a) is cls and isinstance(a, t.ControlResult)
        assert a.status == t.Status.Optimal and b.status == t.Status.Optimal
        np.testing.assert_allclose(a.u, b.u, atol=1e-12)
        if name != "mpc_for_tracking":  # the target of (5): r itself (admissible)
            np.testing.assert_allclose(a.y_s, [1.0], atol=1e-7)
        np.testing.assert_allclose(ctl.result().u, b.u)
        assert isinstance(a.qp, t.QpInfo) and a.qp.status == t.Status.Optimal
        assert a.qp.iterations >= 0 and a.solve_time_us >= 0.0
        bad = ctl.control(x, np.array([1.0, 2.0]))  # wrong size: never raises
        assert bad.status == t.Status.InvalidInput
        ctl.reset()
    with pytest.raises(TypeError):
        t.Controller()


def test_result_fields():
    mft = t.MpcForTracking(di(), Z())
    res = mft.control(X0, np.array([4.5]))
    assert res.status == t.Status.Optimal
    np.testing.assert_array_equal(res.r_a, res.y_s)  # the README's alias
    # y_s = C x_s for D = 0; (x_s, u_s) is a steady state of the model
    np.testing.assert_allclose(res.y_s, di().C @ res.x_s, atol=1e-9)
    np.testing.assert_allclose(di().A @ res.x_s + di().B @ res.u_s, res.x_s, atol=1e-9)
    assert res.theta.shape == (2,) and res.x_t.shape == (2,)
    assert res.cost >= res.offset_cost >= 0.0
    assert res.x_pred.shape == (2, 4) and res.u_pred.shape == (2, 3)
    np.testing.assert_allclose(res.x_pred[:, 0], X0)
    assert res.qp.iterations >= 1 and res.qp.primal_residual < 1e-6
    mpc = t.TrackingMpc(di(), Z())
    r = mpc.control(np.zeros(2), np.array([-2.0]))
    assert r.target_admissible
    np.testing.assert_allclose(r.x_s, [-2.0, 0.0], atol=1e-7)
    np.testing.assert_allclose(r.y_s, [-2.0], atol=1e-7)
    for old in ("x_r", "u_r", "qp_iterations"):
        assert not hasattr(r, old)
    assert "status=optimal" in repr(r)


def test_settings_bind_every_field():
    s = t.TrackingMpcSettings()
    assert s.max_set_iterations == 200 and s.tol_state == 1e-9 and s.lam == 0.99
    s.qp.max_iterations = 7
    s.target.qp.tol_primal = 1e-7
    s.max_set_iterations = 150
    s.tol_state = 1e-8
    s.terminal = t.TerminalKind.Equality
    assert s.qp.max_iterations == 7 and s.target.qp.tol_primal == 1e-7
    mpc = t.TrackingMpc(di(), Z(), s)
    assert mpc.settings.qp.max_iterations == 7 and mpc.settings.max_set_iterations == 150
    assert mpc.settings.terminal == t.TerminalKind.Equality
    copy = mpc.settings  # a copy: changing it leaves the controller alone
    copy.horizon = 9
    assert mpc.horizon == 3 and mpc.settings.horizon == 3
    m = t.MpcForTrackingSettings()
    assert m.epigraph_regularisation == 1e-6 and m.theta_regularisation == 1e-10
    m.epigraph_regularisation = 1e-5
    m.theta_regularisation = 1e-9
    m.qp.warm_start = False
    m.max_set_iterations = 100
    m.tol_state = 1e-7
    mft = t.MpcForTracking(di(), Z(), m)
    assert mft.settings.epigraph_regularisation == 1e-5 and not mft.settings.qp.warm_start
    ts = t.TargetSettings()
    ts.qp.max_iterations = 50
    assert ts.qp.max_iterations == 50 and ts.regularisation == 1e-8
    ls = t.TargetLqrSettings()
    assert ls.lam == 0.99 and ls.K.size == 0
    ls.Q = 10 * np.eye(2)
    ls.target.R_s = np.zeros((2, 2))
    lqr = t.TargetLqr(di(), Z(), ls)
    np.testing.assert_allclose(lqr.K, t.lqr(di().A, di().B, 10 * np.eye(2), np.eye(2)).K,
                               atol=1e-9)
    assert not hasattr(t, "TrackingTerminal")
    assert t.TerminalKind.NoTerminal.text == "none"


def test_target_lqr_law_by_hand():
    ctl = t.TargetLqr(di(), Z())
    target = t.SteadyStateTarget(di(), Z())  # the same lambda = 0.99 and weights
    K = ctl.K
    np.testing.assert_allclose(K, t.lqr(di().A, di().B, np.eye(2), np.eye(2)).K, atol=1e-9)
    for x, r in ((np.array([1.0, 0.05]), 1.2), (np.array([-0.3, 0.1]), -0.5),
                 (np.array([3.0, -1.0]), 4.5)):
        res = ctl.control(x, np.array([r]))
        tr = target.solve(np.array([r]))
        assert res.status == t.Status.Optimal and res.fallback == t.Fallback.NoFallback
        np.testing.assert_allclose(res.x_s, tr.x_s, atol=1e-10)
        np.testing.assert_allclose(res.u_s, tr.u_s, atol=1e-10)
        u = np.clip(tr.u_s + K @ (x - tr.x_s), -0.3, 0.3)
        np.testing.assert_allclose(res.u, u, atol=1e-10)
    # an inadmissible r: the target is the nearest admissible steady state
    far = ctl.control(np.zeros(2), np.array([6.0]))
    assert not far.target_admissible
    np.testing.assert_allclose(far.x_s, [4.95, 0.0], atol=1e-7)


def test_target_lqr_converges_on_the_double_integrator():
    ctl = t.TargetLqr(di(), Z())
    plant = t.LtiPlant(di(), np.array([0.5, 0.0]))
    loop = t.ClosedLoop(plant, ctl, t.Reference.constant(2.0), t.ClosedLoopSettings(steps=120))
    tr = loop.run()
    assert tr.failed_steps() == 0
    assert np.max(np.abs(tr.u)) <= 0.3 + 1e-12
    np.testing.assert_allclose(tr.x_end, [2.0, 0.0], atol=1e-6)
    np.testing.assert_allclose(tr.r_a[-1], [2.0], atol=1e-9)
    np.testing.assert_allclose(tr.y[-1], [2.0], atol=1e-6)


def test_redesign_reaches_r2_where_n3_fails():
    # seed Fig. 1: x0 is not in X_3(4.5) but in X_10(4.5); the N = 10 redesign steers it there.
    n3 = t.TrackingMpc(di(), Z())
    assert n3.control(X0, np.array([4.5])).status == t.Status.PrimalInfeasible
    red = t.RedesignedTrackingMpc(di(), Z(), [np.array([-2.0]), np.array([4.5])], [3, 10])
    assert red.select(np.array([4.0])) == 1 and red.select(np.array([-1.0])) == 0
    assert red.controller(1).horizon == 10 and red.controller(0).horizon == 3
    assert len(red.setpoints) == 2
    loop = t.ClosedLoop(t.LtiPlant(di(), X0), red, t.Reference.constant(np.array([4.5])),
                        t.ClosedLoopSettings(steps=60))
    tr = loop.run()
    assert tr.failed_steps() == 0
    np.testing.assert_allclose(tr.x_end, [4.5, 0.0], atol=1e-6)
    with pytest.raises(t.InvalidArgument, match="horizons"):
        t.RedesignedTrackingMpc(di(), Z(), [1.0, 2.0], [3, 4, 5])


def test_reference_kinds():
    c = t.Reference.constant(np.array([1.0, -2.0]))
    assert c.kind == t.Reference.Kind.Constant and c.size == 2
    np.testing.assert_array_equal(c.value(123.0), [1.0, -2.0])
    pw = t.Reference.piecewise([0.0, 31.0], [4.5, -2.0])
    assert pw.kind == t.Reference.Kind.Piecewise
    assert pw.value(30.999)[0] == 4.5 and pw.value(31.0)[0] == -2.0 and pw.value(-5.0)[0] == 4.5
    assert pw.segment(40.0) == 1
    np.testing.assert_array_equal(pw.window(29.0, 1.0, 4), [[4.5, 4.5, -2.0, -2.0]])
    ramp = t.Reference.ramp(np.array([1.0]), np.array([0.5]), start=2.0)
    assert ramp.value(1.0)[0] == 1.0 and ramp.value(6.0)[0] == pytest.approx(3.0)
    sine = t.Reference.sine(np.array([1.0]), np.array([2.0]), period=4.0)
    assert sine.value(1.0)[0] == pytest.approx(3.0) and sine.value(3.0)[0] == pytest.approx(-1.0)
    with pytest.raises(t.InvalidArgument, match="times"):
        t.Reference.piecewise([0.0, 0.0], [1.0, 2.0])
    assert t.Reference().size == 0


def test_reference_sampled_interpolates_and_holds():
    samples = np.array([[0.0, 1.0, 3.0], [10.0, 20.0, 40.0]])
    ref = t.Reference.sampled(samples, dt=0.5, t0=1.0)
    assert ref.kind == t.Reference.Kind.Sampled and ref.size == 2
    np.testing.assert_allclose(ref.value(1.0), [0.0, 10.0])
    np.testing.assert_allclose(ref.value(1.25), [0.5, 15.0])  # halfway between samples 0, 1
    np.testing.assert_allclose(ref.value(1.875), [2.5, 35.0])  # 3/4 between samples 1, 2
    np.testing.assert_allclose(ref.value(2.0), [3.0, 40.0])
    np.testing.assert_allclose(ref.value(100.0), [3.0, 40.0])  # the last sample is held
    np.testing.assert_allclose(ref.value(0.0), [0.0, 10.0])  # before t0: the first
    w = ref.window(1.0, 0.25, 6)
    np.testing.assert_allclose(w[0], [0.0, 0.5, 1.0, 2.0, 3.0, 3.0])
    per = t.Reference.sampled(samples, dt=0.5, t0=1.0, periodic=True)
    np.testing.assert_allclose(per.value(1.0 + 1.5 + 0.25), ref.value(1.25))  # period K dt
    assert per.periodic and per.sample_time == 0.5
    np.testing.assert_array_equal(per.samples, samples)


def test_closed_loop_validates_and_keeps_alive():
    import gc

    with pytest.raises(t.InvalidArgument, match="steps"):
        t.ClosedLoop(t.LtiPlant(di()), t.TargetLqr(di(), Z()), t.Reference.constant(1.0),
                     t.ClosedLoopSettings(steps=0))
    with pytest.raises(t.Error, match="reference"):
        t.ClosedLoop(t.LtiPlant(di()), t.TargetLqr(di(), Z()),
                     t.Reference.constant(np.array([1.0, 2.0])), t.ClosedLoopSettings(steps=5))
    # plant and controller are temporaries: the loop must keep them alive
    loop = t.ClosedLoop(t.LtiPlant(di(), X0), t.MpcForTracking(di(), Z()),
                        t.Reference.constant(-2.0), t.ClosedLoopSettings(steps=30))
    gc.collect()
    seen = []
    tr = loop.run(lambda done, total: seen.append((done, total)))
    assert seen == [(k, 30) for k in range(1, 31)]
    assert tr.failed_steps() == 0
    taken = loop.take_trace()
    assert len(taken) == 30
    assert loop.step() == t.Status.Ok


def test_closed_loop_with_estimator_is_offset_free():
    # plant with 10 % less input gain and an unmeasured input disturbance (the demo
    # offset_free_mpc): with the disturbance model and the estimator, y -> r exactly.
    m = di()
    plant = t.LtiPlant(t.LinearModel(m.A, 0.9 * m.B, m.C))
    plant.add_disturbance(t.DisturbanceSignal.step(np.array([0.03]), 20), 0.9 * m.B[:, :1])
    dm = t.input_disturbance(m, [0])
    dm.d_max = np.array([0.1])
    est = t.OffsetFreeEstimator(m, dm)
    ctl = t.MpcForTracking(m, Z(), t.MpcForTrackingSettings(), dm)
    assert ctl.nd == 1
    loop = t.ClosedLoop(plant, ctl, t.Reference.constant(2.0), t.ClosedLoopSettings(steps=150),
                        est)
    tr = loop.run()
    assert tr.failed_steps() == 0
    assert tr.x_hat.shape == (150, 2) and tr.d_hat.shape == (150, 1)
    assert abs(tr.y[-1, 0] - 2.0) < 1e-6


def test_offset_costs_and_disturbance():
    for kind in (t.OffsetCost.OutputQuadratic, t.OffsetCost.StateOneNorm):
        s = t.MpcForTrackingSettings()
        s.offset = kind
        mft = t.MpcForTracking(di(), Z(), s)
        res = mft.control(np.zeros(2), np.array([1.0]))
        assert res.status == t.Status.Optimal
    dist = t.DisturbanceModel(di().B[:, :1], np.zeros((1, 1)), np.array([0.05]))
    mft = t.MpcForTracking(di(), Z(), t.MpcForTrackingSettings(), dist)
    x = np.zeros(2)
    d = np.array([0.04])
    for _ in range(150):
        res = mft.control(x, np.array([2.0]), d)
        assert res.status == t.Status.Optimal
        x = di().A @ x + di().B @ res.u + dist.Bd @ d
    assert abs(x[0] - 2.0) < 1e-5


def test_bad_inputs_raise():
    s = t.TrackingMpcSettings()
    s.horizon = 0
    with pytest.raises(t.InvalidArgument, match="settings.horizon"):
        t.TrackingMpc(di(), Z(), s)
    s = t.MpcForTrackingSettings()
    s.Q = -np.eye(2)
    with pytest.raises(t.InvalidArgument, match="settings.Q"):
        t.MpcForTracking(di(), Z(), s)
    empty = t.Constraints(np.array([-5.0, -5.0]), np.array([5.0, 5.0]), np.array([0.3, -0.3]),
                          np.array([0.2, 0.3]))
    with pytest.raises(t.InvalidArgument, match="empty"):
        t.MpcForTracking(di(), empty)
    mft = t.MpcForTracking(di(), Z())
    res = mft.control(np.array([np.nan, 0.0]), np.array([1.0]))
    assert res.status == t.Status.InvalidInput
    assert np.all(np.isfinite(res.u))


def test_qp_coordinates_setting_and_report():
    """settings.qp_coordinates: Auto keeps the seed's N = 3 QP in its inputs (too few variables
    for (x(N), θ)); forced, TerminalState solves the same QP; with pre-stabilised condensing it
    is refused, naming the setting."""
    s = t.MpcForTrackingSettings()
    assert s.qp_coordinates == t.QpCoordinates.Auto
    plain = t.MpcForTracking(di(), Z(), s)
    assert plain.qp_coordinates == t.QpCoordinates.Inputs
    s.qp_coordinates = t.QpCoordinates.TerminalState
    assert t.QpCoordinates.TerminalState.text == "terminal state"
    forced = t.MpcForTracking(di(), Z(), s)
    assert forced.qp_coordinates == t.QpCoordinates.TerminalState
    x, r = np.array(X0), np.array([4.5])
    np.testing.assert_allclose(forced.control(x, r).u, plain.control(x, r).u, rtol=0, atol=1e-8)
    s.condensing = t.QpCondensing.Prestabilised
    with pytest.raises(t.InvalidArgument, match="settings.qp_coordinates"):
        t.MpcForTracking(di(), Z(), s)


def test_condensing_setting_and_report():
    """settings.condensing: Auto keeps N = 3 plain, Prestabilised gives the same inputs and says so."""
    assert t.MpcForTrackingSettings().condensing == t.QpCondensing.Auto
    assert t.TrackingMpcSettings().condensing == t.QpCondensing.Auto
    assert t.QpCondensing.Prestabilised.key == "prestabilised"
    ref = t.Reference.piecewise([0, 31], [np.array([4.5]), np.array([-2.0])])
    traces = {}
    for c in (t.QpCondensing.Auto, t.QpCondensing.Prestabilised):
        s = t.MpcForTrackingSettings()
        s.condensing = c
        mft = t.MpcForTracking(di(), Z(), s)
        want = t.QpCondensing.Plain if c == t.QpCondensing.Auto else c
        assert mft.condensing == want
        traces[c] = t.ClosedLoop(t.LtiPlant(di(), X0), mft, ref,
                                 t.ClosedLoopSettings(steps=60)).run()
        assert traces[c].failed_steps() == 0
        assert mft.result().qp.condensing == want
    np.testing.assert_allclose(traces[t.QpCondensing.Prestabilised].u,
                               traces[t.QpCondensing.Auto].u, rtol=0, atol=1e-7)
    s = t.MpcForTrackingSettings()
    s.condensing = t.QpCondensing.Prestabilised
    s.backend = t.QpBackend.RiccatiIpm
    with pytest.raises(t.InvalidArgument, match="settings.condensing"):
        t.MpcForTracking(di(), Z(), s)


def test_auto_choice_condensed_or_sparse_is_reported():
    """Auto (the default) keeps the seed's QP condensed on the dense active set, and goes to the
    Riccati IPM on the OcpQp where even the pre-stabilised condensed Hessian is ill conditioned
    (tiny input and terminal weights: the last input moves only x(N)); .backend and
    result().qp.condensing say which ran, and the loop is that of the IPM chosen by hand."""
    seed = t.TrackingMpc(di(), Z(), t.TrackingMpcSettings())
    assert seed.backend == t.QpBackend.DenseActiveSet
    assert seed.condensing == t.QpCondensing.Plain
    A = np.array([[1.0, 1.0], [0.0, 1.0]])
    model = t.LinearModel(A, np.array([[0.5], [1.0]]), np.array([[1.0, 0.0]]))
    box = t.Constraints.symmetric_box(2, 5.0, 1, 0.3)
    ctls = []
    for backend in (t.QpBackend.DenseActiveSet, t.QpBackend.RiccatiIpm):
        s = t.TrackingMpcSettings()
        s.horizon = 12
        s.terminal = t.TerminalKind.NoTerminal
        s.R = 1e-10 * np.eye(1)
        s.P = 1e-10 * np.eye(2)
        s.backend = backend
        ctls.append(t.TrackingMpc(model, box, s))
    auto, ipm = ctls
    assert auto.backend == t.QpBackend.RiccatiIpm
    assert auto.condensing == getattr(t.QpCondensing, "None")
    x = np.array([-3.0, 0.5])
    for _ in range(10):
        ua = auto.control(x, np.array([2.0])).u.copy()
        assert auto.result().qp.condensing == ipm.condensing
        ui = ipm.control(x, np.array([2.0])).u
        np.testing.assert_array_equal(ua, ui)
        x = A @ x + np.array([0.5, 1.0]) * ua[0]


def test_qp_backends_agree():
    """Each QP backend through both controllers: the seed's loops give the dense inputs (1e-6)."""
    assert t.TrackingMpcSettings().backend == t.QpBackend.DenseActiveSet
    assert t.MpcForTrackingSettings().backend == t.QpBackend.DenseActiveSet
    assert [b.key for b in (t.QpBackend.DenseActiveSet, t.QpBackend.RiccatiIpm,
                            t.QpBackend.OcpSolver)] == ["dense_active_set", "riccati_ipm",
                                                        "ocp_solver"]
    assert t.QpBackend.from_key("riccati_ipm") == t.QpBackend.RiccatiIpm
    with pytest.raises(t.InvalidArgument):
        t.QpBackend.from_key("ipm")
    ref = t.Reference.piecewise([0, 31], [np.array([4.5]), np.array([-2.0])])
    traces = {}
    for b in (t.QpBackend.DenseActiveSet, t.QpBackend.RiccatiIpm, t.QpBackend.OcpSolver):
        s = t.MpcForTrackingSettings()
        s.backend = b
        mft = t.MpcForTracking(di(), Z(), s)
        loop = t.ClosedLoop(t.LtiPlant(di(), X0), mft, ref, t.ClosedLoopSettings(steps=60))
        traces[b] = loop.run()
        assert traces[b].failed_steps() == 0
        res = mft.control(traces[b].x_end, np.array([-2.0]))
        assert res.qp.status == t.Status.Optimal
        assert max(res.qp.primal_residual, res.qp.dual_residual) <= 1e-7
        ts = t.TrackingMpcSettings()
        ts.backend = b
        mpc = t.TrackingMpc(di(), Z(), ts)
        assert mpc.control(X0, np.array([-2.0])).status == t.Status.Optimal
        assert mpc.control(X0, np.array([4.5])).status == t.Status.PrimalInfeasible
    dense = traces[t.QpBackend.DenseActiveSet]
    for b in (t.QpBackend.RiccatiIpm, t.QpBackend.OcpSolver):
        np.testing.assert_allclose(traces[b].u, dense.u, rtol=0, atol=1e-6)
        np.testing.assert_allclose(traces[b].cost, dense.cost, rtol=1e-6, atol=1e-6)


def test_previewed_references():
    """settings.preview = N with Q_preview: the closed loop reads r(k..k+N) through the same
    ClosedLoop and tracks a sine with a much lower RMS error than without preview (0.0369 against
    0.731, tests/mpc/test_preview.cpp); a too-narrow window gives InvalidInput; the set-up
    errors name the field."""
    sine = t.Reference.sine(np.array([0.0]), np.array([3.0]), period=40.0)
    rms = {}
    for cls, settings_cls in ((t.MpcForTracking, t.MpcForTrackingSettings),
                              (t.TrackingMpc, t.TrackingMpcSettings)):
        for preview in (False, True):
            s = settings_cls()
            s.horizon = 10
            if preview:
                s.preview = 10
                s.Q_preview = np.array([[100.0]])
            ctl = cls(di(), Z(), s)
            assert ctl.preview == (10 if preview else 0)
            assert ctl.settings.preview == ctl.preview
            loop = t.ClosedLoop(t.LtiPlant(di(), np.zeros(2)), ctl, sine,
                                t.ClosedLoopSettings(steps=200))
            tr = loop.run()
            assert all(st == t.Status.Optimal for st in tr.status)
            rms[(cls.__name__, preview)] = float(np.sqrt(np.mean((tr.y[:, 0] - tr.r[:, 0]) ** 2)))
            if preview:
                window = np.linspace(0.0, 1.0, 11).reshape(1, 11)
                assert ctl.control(np.zeros(2), window).status == t.Status.Optimal
                narrow = ctl.control(np.zeros(2), window[:, :10])
                assert narrow.status == t.Status.InvalidInput
                assert np.all(np.isfinite(narrow.u))
    for name in ("MpcForTracking", "TrackingMpc"):
        assert rms[(name, True)] < rms[(name, False)] / 15.0
    np.testing.assert_allclose(rms[("MpcForTracking", True)], 0.0369, atol=1e-3)
    s = t.MpcForTrackingSettings()
    s.preview = 3
    with pytest.raises(t.InvalidArgument, match="settings.Q_preview"):
        t.MpcForTracking(di(), Z(), s)
    s.Q_preview = np.eye(1)
    s.preview = 2
    with pytest.raises(t.InvalidArgument, match="settings.preview"):
        t.MpcForTracking(di(), Z(), s)


def square_wave(T=20, high=4.5, low=-2.0):
    return np.array([[high if j < T // 2 else low for j in range(T)]])


def test_periodic_mpc_for_tracking_closed_loop():
    """PeriodicMpcForTracking by hand on the seed's square wave (T = 20): every QP optimal, the
    artificial trajectory a T-periodic trajectory of the model whose offset cost is reported, the
    optimal cost non-increasing (the Lyapunov decrease of Limon et al. 2016) and V_p settling on
    the limit cycle, where y follows y_r; the same through ClosedLoop with a periodic Reference."""
    T, N = 20, 5
    s = t.PeriodicMpcSettings()
    s.horizon, s.period = N, T
    with pytest.raises(t.InvalidArgument, match="settings.period"):
        t.PeriodicMpcForTracking(di(), Z(), t.PeriodicMpcSettings())
    mpc = t.PeriodicMpcForTracking(di(), Z(), s)
    assert (mpc.horizon, mpc.period, mpc.preview) == (N, T, T - 1)
    # the periodicity and terminal equalities are substituted out (2n = 4 variables fewer)
    assert mpc.qp_variables == N * 2 + 2 + T * 2 - 4 and mpc.qp_equalities == 0
    np.testing.assert_allclose(mpc.settings.S, 100 * np.eye(1))
    m = di()
    ref = t.Reference.sampled(square_wave(T), dt=1.0, periodic=True)
    x, costs, vp, err = X0.copy(), [], [], []
    for k in range(8 * T):
        r = ref.window(float(k), 1.0, T)
        res = mpc.control(x, r)
        assert isinstance(res, t.PeriodicMpcResult) and res.status == t.Status.Optimal
        assert res.x_r.shape == (2, T) and res.u_r.shape == (2, T) and res.y_r.shape == (1, T)
        nxt = m.A @ res.x_r + m.B @ res.u_r  # x_r(j+1), with x_r(T) = x_r(0)
        np.testing.assert_allclose(nxt, np.roll(res.x_r, -1, axis=1), atol=1e-6)
        np.testing.assert_allclose(res.y_r, m.C @ res.x_r, atol=1e-9)
        assert res.offset_cost == pytest.approx(100 * np.sum((res.y_r - r) ** 2), rel=1e-6)
        np.testing.assert_allclose(res.y_s, res.y_r[:, 0])
        costs.append(res.cost)
        vp.append(res.offset_cost)
        err.append(abs(x[0] - res.y_s[0]))
        x = m.A @ x + m.B @ res.u
    assert max(np.diff(costs)) <= 1e-6 * max(costs)
    assert vp[-1] < vp[0] and vp[-1] > 1.0  # unreachable square wave: a positive offset
    assert np.ptp(vp[-T:]) <= 1e-6 * vp[-1]
    assert max(err[-T:]) < 1e-4

    loop = t.ClosedLoop(t.LtiPlant(di(), X0), t.PeriodicMpcForTracking(di(), Z(), s), ref,
                        t.ClosedLoopSettings(steps=8 * T))
    trace = loop.run()
    assert trace.failed_steps() == 0
    np.testing.assert_allclose(trace.x[-T:], trace.x[-2 * T:-T], atol=1e-5)
    np.testing.assert_allclose(trace.y[-T:, 0], trace.r_a[-T:, 0], atol=1e-4)


def test_harmonic_mpc_for_tracking_closed_loop():
    """HarmonicMpcForTracking on a sinusoid of amplitude 7 (beyond |x1| <= 5): a QP whose size
    does not depend on T, the harmonic's outputs as reported, and a limit-cycle V_h no lower
    than the periodic MPC's V_p (a harmonic is one periodic trajectory among all)."""
    T, N = 20, 5
    sine = np.array([[7.0 * np.sin(2 * np.pi * j / T) for j in range(T)]])
    ref = t.Reference.sampled(sine, dt=1.0, periodic=True)
    hs = t.HarmonicMpcSettings()
    hs.horizon, hs.period = N, T
    h = t.HarmonicMpcForTracking(di(), Z(), hs)
    assert h.facets == 20 and h.qp_variables == N * 2 + 3 * 4 - 8 and h.qp_equalities == 0
    hs40 = t.HarmonicMpcSettings()
    hs40.horizon, hs40.period = N, 40
    assert t.HarmonicMpcForTracking(di(), Z(), hs40).qp_variables == h.qp_variables
    ps = t.PeriodicMpcSettings()
    ps.horizon, ps.period = N, T
    p = t.PeriodicMpcForTracking(di(), Z(), ps)
    m, w = di(), 2 * np.pi / T
    results = {}
    for ctl in (h, p):
        trace = t.ClosedLoop(t.LtiPlant(di(), X0), ctl, ref,
                             t.ClosedLoopSettings(steps=10 * T)).run()
        assert trace.failed_steps() == 0
        assert np.max(np.abs(trace.x)) <= 5 + 1e-9 and np.max(np.abs(trace.u)) <= 0.3 + 1e-9
        results[ctl.name] = ctl.result()
    res = results["harmonic_mpc_for_tracking"]
    assert isinstance(res, t.HarmonicMpcResult)
    j = np.arange(T)
    x_h = (res.x_e[:, None] + np.outer(res.x_sin, np.sin(w * j))
           + np.outer(res.x_cos, np.cos(w * j)))
    np.testing.assert_allclose(res.y_h, m.C @ x_h, atol=1e-9)
    assert np.max(np.abs(x_h)) <= 0.99 * 5 + 1e-9  # inside lambda Z at every phase
    vp = results["periodic_mpc_for_tracking"].offset_cost
    assert res.offset_cost >= vp - 1e-6 and vp > 1.0


def test_harmonic_and_periodic_domains_of_attraction():
    """feasible_set() of the periodic and harmonic MPC at N = 3 (the domain of attraction): the
    harmonic one larger than the MPC for tracking's with the terminal equality (arXiv 2004.07810),
    and a vertex pulled 1 % inward is feasible for control(), pushed 1 % outward not (infeasible
    with a checked certificate, or a numerical failure where the certificate does not check)."""
    T = 20
    hs = t.HarmonicMpcSettings()
    hs.horizon, hs.period = 3, T
    h = t.HarmonicMpcForTracking(di(), Z(), hs)
    ms = t.MpcForTrackingSettings()
    ms.horizon, ms.terminal = 3, t.TerminalKind.Equality
    eq = t.MpcForTracking(di(), Z(), ms).feasible_set()

    def area(v):
        return 0.5 * abs(np.dot(v[0], np.roll(v[1], -1)) - np.dot(v[1], np.roll(v[0], -1)))

    vh = h.feasible_set()
    assert vh.shape[0] == 2 and vh.shape[1] >= 3
    assert area(vh) > 1.2 * area(eq)
    window = np.ones((1, T))
    for v in vh.T[::3]:
        h.reset()
        assert h.control(0.99 * v, window).status == t.Status.Optimal
        h.reset()
        assert h.control(1.01 * v, window).status in (t.Status.PrimalInfeasible,
                                                      t.Status.NumericalFailure)
    with pytest.raises(t.InvalidArgument, match=r"\(i, j\)"):
        h.feasible_set(0, 0)


def test_explicit_mpc_for_tracking_equals_the_online_controller():
    """ExplicitMpcForTracking on the seed's double integrator (N = 3, terminal equality, the
    seed's offset cost): regions explored over X x [-6, 6]; along a closed loop its u equals the
    online MpcForTracking's to 1e-9, every sample explicit; a state outside the explored box is
    answered by the QP."""
    s = t.MpcForTrackingSettings()
    s.horizon, s.terminal, s.offset = 3, t.TerminalKind.Equality, t.OffsetCost.OutputQuadratic
    es = t.ExplicitMpcSettings()
    es.r_min, es.r_max = np.array([-6.0]), np.array([6.0])
    ex = t.ExplicitMpcForTracking(di(), Z(), s, es)
    on = t.MpcForTracking(di(), Z(), s)
    assert ex.regions > 10 and ex.memory_bytes > 0
    m, x = di(), np.array([2.91, -1.4])
    for k in range(60):
        r = np.array([4.5 if k < 30 else -2.0])
        e, o = ex.control(x, r), on.control(x, r)
        assert e.status == t.Status.Optimal and not e.from_qp and e.region >= 0
        np.testing.assert_allclose(e.u, o.u, atol=1e-9)
        x = m.A @ x + m.B @ e.u
    assert abs(x[0] + 2.0) < 1e-6
    es.x_min, es.x_max = np.array([-1.0, -1.0]), np.array([1.0, 1.0])
    small = t.ExplicitMpcForTracking(di(), Z(), s, es)
    assert small.control(np.array([3.0, 0.0]), np.array([1.0])).from_qp
    es.r_min = np.array([])
    with pytest.raises(t.InvalidArgument, match="explicit.r_min"):
        t.ExplicitMpcForTracking(di(), Z(), s, es)


@pytest.mark.parametrize("kind", ["MpcForTracking", "TrackingMpc"])
def test_ctrl_c_ends_a_long_set_up(kind):
    """Issue 16: Ctrl-C was ignored for the whole set-up of a long horizon (seconds at N = 700):
    Python ran its signal handlers only once the constructor had returned. The set-up's progress
    reports (trackmpc/core/progress.hpp) now let Python handle signals while it runs, and a
    KeyboardInterrupt raised by a handler ends the set-up with that exception."""
    import signal
    import time
    settings = getattr(t, kind + "Settings")()
    settings.horizon = 200  # about 0.5 s of set-up here; the alarms come after 2 ms
    handled = []

    def note(signum, frame):
        handled.append(time.monotonic())

    def interrupt(signum, frame):
        raise KeyboardInterrupt

    old = signal.signal(signal.SIGALRM, note)
    built = None
    try:
        signal.setitimer(signal.ITIMER_REAL, 0.002)
        kept = getattr(t, kind)(di(), Z(), settings)  # (freeing it would take milliseconds)
        returned = time.monotonic()
        assert len(handled) == 1
        # Handled during the set-up, not at the first bytecode after it (microseconds before
        # `returned`, which is what happened before).
        assert returned - handled[0] > 0.005, returned - handled[0]
        del kept
        signal.signal(signal.SIGALRM, interrupt)
        with pytest.raises(KeyboardInterrupt):  # armed inside: a loaded machine may pause us
            signal.setitimer(signal.ITIMER_REAL, 0.002)
            built = getattr(t, kind)(di(), Z(), settings)
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)
    assert built is None
    settings.horizon = 5
    assert getattr(t, kind)(di(), Z(), settings).horizon == 5  # and the next one is built
