"""Python bindings of trackmpc's sets layer (Polyhedron, Polygon, LpSolver, invariant sets)."""
import math

import numpy as np
import pytest

import trackmpc


def box(lo, hi):
    return trackmpc.Polyhedron.box(np.asarray(lo, float), np.asarray(hi, float))


def test_lp_known_optimum_infeasible_unbounded():
    lp = trackmpc.LpSolver()
    A = np.array([[1.0, 2.0], [3.0, 1.0]])
    r = lp.solve(np.array([-1.0, -1.0]), A, np.array([4.0, 6.0]), lb=np.zeros(2))
    assert r.status == trackmpc.LpStatus.Optimal
    np.testing.assert_allclose(r.x, [1.6, 1.2], atol=1e-9)
    assert r.objective == pytest.approx(-2.8)
    np.testing.assert_allclose(np.array([-1.0, -1.0]) + A.T @ r.dual, 0, atol=1e-9)
    bad = lp.solve(np.ones(1), np.array([[1.0], [-1.0]]), np.array([-1.0, -1.0]))
    assert bad.status == trackmpc.LpStatus.Infeasible and bad.status.text == "infeasible"
    unb = lp.solve(-np.ones(1), -np.ones((1, 1)), np.zeros(1))
    assert unb.status == trackmpc.LpStatus.Unbounded and unb.objective == -math.inf
    lp.load(np.eye(2), np.ones(2))
    assert lp.maximize(np.ones(2)).objective == pytest.approx(2.0)
    lp.set_upper(0, math.inf)
    assert lp.maximize(np.ones(2)).status == trackmpc.LpStatus.Unbounded
    lp.add_rows(np.array([[1.0, 0.0]]), np.array([3.0]))
    assert lp.maximize(np.ones(2)).objective == pytest.approx(4.0)
    with pytest.raises(trackmpc.InvalidArgument, match="b"):
        lp.solve(np.ones(2), np.eye(2), np.ones(3))


def test_polyhedron_basics_and_projection():
    P = box([-1, -2, -3], [1, 2, 3])
    assert P.dim == 3 and P.num_constraints == 6
    assert P.H.shape == (6, 3) and P.h.shape == (6,)
    assert P.contains(np.array([1.0, 2.0, 3.0]))
    assert not P.contains(np.array([1.1, 0.0, 0.0]))
    assert not P.is_empty() and P.is_bounded()
    assert P.support(np.array([1.0, 1.0, 1.0])) == pytest.approx(6.0)
    ball = P.chebyshev_center()
    assert ball.radius == pytest.approx(1.0)
    poly = P.project_2d(1, 2)
    V = poly.vertices
    assert isinstance(V, np.ndarray) and V.shape == (2, 4)
    assert poly.area() == pytest.approx(24.0)
    sq = box([0, 0], [2, 1]).vertices_2d()
    np.testing.assert_allclose(sq[:, 0], [0, 0], atol=1e-9)
    assert sq.shape == (2, 4)
    # A hexagon: the plane x0 + x1 + x2 = 0 in the unit cube.
    cube = box([-1] * 3, [1] * 3)
    plane = trackmpc.Polyhedron(cube.H, cube.h, np.ones((1, 3)), np.zeros(1))
    hexagon = plane.project_2d(0, 1)
    assert hexagon.num_vertices == 6
    assert hexagon.area() == pytest.approx(3.0)
    fm = plane.project([0, 1])
    assert fm.equals(hexagon.to_polyhedron(), 1e-8)
    with pytest.raises(trackmpc.InvalidArgument, match="unbounded"):
        box([-1, -math.inf], [1, math.inf]).project_2d(0, 1)
    with pytest.raises(trackmpc.InvalidArgument):
        P.project_2d(0, 3)


def test_redundancy_inclusion_affine():
    B = box([-1, -1], [1, 1])
    H = np.vstack([B.H, [[1.0, 1.0], [2.0, 0.0], [0.0, 0.0]]])
    h = np.concatenate([B.h, [2.0, 5.0, 1.0]])
    R = trackmpc.Polyhedron(H, h).remove_redundant()
    assert R.num_constraints == 4
    assert R.equals(B)
    assert B.scale(0.5).is_subset_of(B) and not B.is_subset_of(B.scale(0.5))
    M = np.array([[2.0, 1.0], [0.0, 1.0]])
    t = np.array([1.0, -1.0])
    image = B.affine_image(M, t)
    assert image.affine_preimage(M, t).equals(B)
    assert B.translate(t).contains(np.array([2.0, 0.0]))
    assert B.scale(0.5, np.array([1.0, 1.0])).support(np.array([-1.0, 0.0])) == pytest.approx(0.0)
    with pytest.raises(trackmpc.InvalidArgument, match="invertible"):
        B.affine_image(np.array([[1.0, 2.0], [2.0, 4.0]]), t)
    with pytest.raises(trackmpc.InvalidArgument):
        trackmpc.Polyhedron(np.eye(2), np.ones(3))


def test_seed_terminal_sets():
    A = np.array([[1.0, 1.0], [0.0, 1.0]])
    B = np.array([[0.0, 0.5], [1.0, 0.5]])
    # LQR gain for Q = R = I (theory.md B.2).
    K = trackmpc.lqr(A, B, np.eye(2), np.eye(2)).K
    assert K[1, 1] == pytest.approx(-0.8844200697, abs=1e-8)
    Z = box([-5, -5, -0.3, -0.3], [5, 5, 0.3, 0.3])
    M = np.vstack([np.eye(2), K])
    for r, facets in ((-2.0, 4), (4.5, 5)):
        x_r = np.array([r, 0.0])
        Xe = Z.affine_preimage(M, np.concatenate([x_r, np.zeros(2)]))
        res = trackmpc.maximal_invariant_set(A + B @ K, Xe)
        assert res.iterations == 0
        Xf = res.set.translate(x_r)
        assert Xf.num_constraints == facets
        assert trackmpc.is_invariant(A + B @ K, res.set)
    with pytest.raises(trackmpc.NumericalError, match="not finitely determined after 20"):
        c, s = math.cos(1.0), math.sin(1.0)
        trackmpc.maximal_invariant_set(np.array([[c, -s], [s, c]]), box([-1, -1], [1, 1]), 20)
    with pytest.raises(trackmpc.InfeasibleError):
        empty = box([-1, -1], [1, 1]).intersect(box([2, 2], [3, 3]))
        trackmpc.maximal_invariant_set(0.5 * np.eye(2), empty)
    with pytest.raises(trackmpc.InvalidArgument, match="A_cl"):
        trackmpc.maximal_invariant_set(np.eye(3), box([-1, -1], [1, 1]))


def test_convex_hull_collinear_and_duplicates():
    # The support-point ring of the seed's Proj_x Z_s: the point on the right edge lies one ulp
    # right of the corners, which once made the hull drop the corner (4.95, 0.1485).
    a, b = 4.95, 0.1485
    ring = np.array([[np.nextafter(a, 10.0), a, a, -a, -a, -a, -a, a],
                     [0.0, b, b, b, b, -b, -b, -b]])
    hull = trackmpc.Polygon.convex_hull(ring, 4.95e-8)
    assert hull.num_vertices == 4
    assert hull.area() == pytest.approx(2 * a * 2 * b, abs=1e-12)
    np.testing.assert_allclose(hull.vertices[:, 0], [-a, -b])  # the lowest, then leftmost
    # Edge midpoints, duplicates and a point 0.5 tol outside an edge: the unit square.
    pts = np.array([[0, 1, 1, 0, 0.5, 1, 0, 0.3], [0, 0, 1, 1, 0, 0.5, 0, -0.5e-9]])
    sq = trackmpc.Polygon.convex_hull(pts, 1e-9)
    assert sq.num_vertices == 4 and sq.area() == pytest.approx(1.0)
    with pytest.raises(trackmpc.InvalidArgument):
        trackmpc.Polygon.convex_hull(pts, -1.0)
