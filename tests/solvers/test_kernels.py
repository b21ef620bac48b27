"""The compiled per-tick kernels against independent dense numpy constructions."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from qpforce import ContactProblem, SupportPolygon
from qpforce.errors import InvalidProblemError
from qpforce.solvers.formulation import FormulationOptions, QPBuilder
from qpforce.solvers.kernels import max_violation, wrench_fit_into
from qpforce.solvers.pinv import closed_form_forces, wrench_matrix


@settings(max_examples=80, deadline=None)
@given(n=st.integers(1, 12), seed=st.integers(0, 100_000),
       weight=st.floats(1.0, 1e6), scale=st.floats(1.0, 3000.0))
def test_wrench_fit_equals_dense_normal_equations(n, seed, weight, scale):
    """H = w A^T W_r^2 A + I and g = -w A^T W_r^2 b - x_ref with A the dense G of
    ``wrench_matrix`` (moment rows about the CoM), W_r = diag(1, 1, 1, 1/l, 1/l, 1/l)."""
    rng = np.random.default_rng(seed)
    pts = rng.uniform(-0.5, 0.5, (n, 3))
    com = rng.uniform(-0.2, 0.2, 3) + [0.0, 0.0, 0.8]
    force, moment = rng.normal(0, 300, 3), rng.normal(0, 30, 3)
    ref = rng.normal(0, 100, (n, 3))
    length = 0.1
    h, g, x_ref = np.empty((3 * n, 3 * n)), np.empty(3 * n), np.empty(3 * n)
    wrench_fit_into(pts, com, force, moment, ref, weight, length, scale, h, g, x_ref)
    w_r = np.diag([1.0, 1.0, 1.0, 1 / length, 1 / length, 1 / length])
    a = w_r @ wrench_matrix(pts, com)
    b = w_r @ np.concatenate([force, moment]) / scale
    expected = weight * a.T @ a + np.eye(3 * n)
    # rounding level: entries that cancel to ~0 are compared against the matrix's scale
    np.testing.assert_allclose(h, expected, rtol=1e-12, atol=1e-13 * np.abs(expected).max())
    np.testing.assert_allclose(x_ref, ref.ravel() / scale, rtol=1e-14)
    np.testing.assert_allclose(g, -weight * a.T @ b - x_ref, rtol=1e-12,
                               atol=1e-9 * weight * (1 + np.abs(b).max()))


def test_builder_hard_wrench_uses_the_same_rows():
    """The hard-equality mode's A_eq, b_eq are the soft fit's rows (unweighted)."""
    pts = np.array([[0.1, 0.05, 0.0], [0.1, -0.05, 0.0], [-0.05, 0.05, 0.0], [-0.05, -0.05, 0.0]])
    problem = ContactProblem(pts, [0.02, 0.0, 0.8], [10.0, -5.0, 600.0], [1.0, 2.0, 3.0])
    soft = QPBuilder(FormulationOptions(kind="pyramid")).build(problem)
    hard = QPBuilder(FormulationOptions(kind="pyramid", hard_wrench=True)).build(problem)
    w = FormulationOptions().wrench_weight
    np.testing.assert_allclose(w * hard.A_eq.T @ hard.A_eq + np.eye(12), soft.H, rtol=1e-12)
    np.testing.assert_allclose(-w * hard.A_eq.T @ hard.b_eq - soft.x_ref, soft.g, rtol=1e-12)


@pytest.mark.parametrize("n", [1, 2, 5, 9])
def test_coincident_points_get_equal_shares(n):
    """All points at one spot (a rounding-sized spread): each carries F / n, no blow-up
    (the centroid's rounding once turned 9 coincident points into 1e16 N)."""
    pts = np.tile([[-0.22808578, 0.02609482, -0.10991191]], (n, 1))
    force = np.array([47.1, 76.7, 218.6])
    forces, _ = closed_form_forces(pts, np.zeros(3), force, pts[0, :2], 0.0)
    np.testing.assert_allclose(forces, np.tile(force / n, (n, 1)), rtol=1e-12)


@settings(max_examples=50, deadline=None)
@given(m=st.integers(1, 40), n=st.integers(1, 30), seed=st.integers(0, 100_000))
def test_max_violation_matches_numpy(m, n, seed):
    rng = np.random.default_rng(seed)
    c, x = rng.normal(size=(m, n)), rng.normal(size=n)
    lo, hi = rng.normal(size=m) - 1.0, rng.normal(size=m) + 1.0
    lo[::3] = -1e20
    cx = c @ x
    expected = max(0.0, float(np.maximum(cx - hi, lo - cx).max()))
    assert max_violation(c, lo, hi, x) == pytest.approx(expected, rel=1e-12, abs=1e-12)
    x[0] = np.nan
    assert max_violation(c, lo, hi, x) == np.inf


def _python_project(polygon: SupportPolygon, px: float, py: float) -> list[float]:
    """The nearest point of the polygon in plain Python floats: the compiled projection's
    reference (the half-plane test, then the edges' nearest points, the first of ties)."""
    verts, edges = polygon.vertices.tolist(), polygon._edges.tolist()
    k = len(verts)
    if k == 1:
        return verts[0]
    if k >= 3:
        planes = polygon.halfplanes
        if all(not nx * px + ny * py < off for (nx, ny), off in
               zip(planes[0].tolist(), planes[1].tolist(), strict=True)):
            return [px, py]
    best, best_d = [px, py], math.inf
    for i in range(k if k >= 3 else 1):
        (ax, ay), (ex, ey) = verts[i], edges[i]
        ee = ex * ex + ey * ey
        t = ((px - ax) * ex + (py - ay) * ey) / ee if ee else math.nan
        t = min(max(t, 0.0), 1.0)
        cx, cy = ax + t * ex, ay + t * ey
        d = (px - cx) * (px - cx) + (py - cy) * (py - cy)
        if d < best_d:
            best, best_d = [cx, cy], d
    return best


def test_projection_kernel_is_the_python_projection():
    """SupportPolygon.project (compiled) against the Python-float projection bit for bit:
    polygons, segments, points, repeated vertices; points inside, outside, on edges."""
    rng = np.random.default_rng(7)
    for trial in range(3000):
        n = int(rng.integers(1, 9))
        pts = rng.normal(size=(n, 2)) * 0.1
        if trial % 7 == 0 and n > 1:
            pts[1] = pts[0]  # a repeated vertex
        if trial % 11 == 0:
            pts[:, 1] = 0.5 * pts[:, 0]  # collinear: a segment
        polygon = SupportPolygon.from_points(pts)
        for p in (rng.normal(size=2) * 0.2, polygon.vertices[0] + 1e-17,
                  polygon.vertices.mean(axis=0), np.array([np.nan, 0.0])):
            got = polygon.project(p).tolist()
            want = _python_project(polygon, float(p[0]), float(p[1]))
            assert np.array_equal(got, want, equal_nan=True), (polygon.vertices, p)
    with pytest.raises(InvalidProblemError, match="empty support polygon"):
        SupportPolygon(np.zeros((0, 2))).project(np.zeros(2))
