"""Support polygon: hull, containment, projection, margin, degenerate sets; ZMP truncation."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from qpforce.control.zmp import truncate_to_support, zmp_of_wrench
from qpforce.errors import InvalidProblemError
from qpforce.solvers.support import SupportPolygon, convex_hull_indices

SQUARE = np.array([[0, 0], [1, 0], [1, 1], [0, 1], [0.5, 0.5]], dtype=float)


def test_hull_ccw_drops_interior():
    idx = convex_hull_indices(SQUARE)
    assert sorted(idx) == [0, 1, 2, 3]
    poly = SupportPolygon(SQUARE[idx])
    assert poly.is_convex_ccw()
    assert poly.contains([0.5, 0.5]) and not poly.contains([1.1, 0.5])
    assert poly.signed_distance([0.5, 0.5]) == pytest.approx(-0.5)
    np.testing.assert_allclose(poly.project([2.0, 0.5]), [1.0, 0.5])
    np.testing.assert_allclose(poly.project([2.0, 2.0]), [1.0, 1.0])


def test_shrunk_polygon_and_degenerate_sets():
    poly = SupportPolygon.from_points(SQUARE)
    inner = poly.shrunk(0.1)
    np.testing.assert_allclose(sorted(map(tuple, inner.vertices)),
                               [(0.1, 0.1), (0.1, 0.9), (0.9, 0.1), (0.9, 0.9)])
    seg = SupportPolygon.from_points(np.array([[0, 0], [1, 0], [0.5, 0]]))
    assert len(seg.vertices) == 2
    assert seg.contains([0.3, 0.0]) and not seg.contains([0.3, 0.01])
    np.testing.assert_allclose(seg.project([2, 1]), [1, 0])
    point = SupportPolygon.from_points(np.array([[0.2, 0.3], [0.2, 0.3]]))
    np.testing.assert_allclose(point.project([5, 5]), [0.2, 0.3])


def test_truncation_keeps_line_of_action_through_zmp():
    poly = SupportPolygon.from_points(SQUARE).shrunk(0.0)
    com = np.array([0.5, 0.5, 0.8])
    force = np.array([800.0, 0.0, 700.0])  # would put the ZMP far behind
    moment = np.array([0.0, 2.0, 0.0])
    zmp, out, truncated = truncate_to_support(com, force, moment, poly, 0.0)
    assert truncated and poly.contains(zmp, tol=1e-12)
    np.testing.assert_allclose(zmp_of_wrench(com, out, moment, 0.0), zmp, atol=1e-12)
    assert out[2] == force[2] and abs(out[0]) < abs(force[0])


@settings(max_examples=100, deadline=None)
@given(seed=st.integers(0, 100_000), n=st.integers(3, 12))
def test_projection_is_nearest_and_inside(seed, n):
    rng = np.random.default_rng(seed)
    pts = rng.uniform(-1, 1, (n, 2))
    poly = SupportPolygon.from_points(pts)
    p = rng.uniform(-2, 2, 2)
    proj = poly.project(p)
    assert poly.contains(proj, tol=1e-9)
    # nearest: no sampled point of the hull (convex combinations) is closer
    w = rng.dirichlet(np.ones(n), 200)
    samples = w @ pts
    assert np.linalg.norm(proj - p) <= np.min(np.linalg.norm(samples - p, axis=1)) + 1e-9


def test_signed_distances_of_many_points_are_those_of_one_at_a_time():
    """The log's vectorized margin against the per-point distance (inside, outside, on
    segments and single points)."""
    rng = np.random.default_rng(4)
    polygons = [SupportPolygon.from_points(rng.normal(size=(n, 2)) * 0.1) for n in (1, 2, 3, 8)]
    points = rng.normal(size=(400, 2)) * 0.15
    for polygon in polygons:
        many = polygon.signed_distances(points)
        one = np.array([polygon.signed_distance(p) for p in points])
        assert np.allclose(many, one, rtol=0, atol=1e-15)
    assert polygons[-1].signed_distances(np.zeros((0, 2))).shape == (0,)


@pytest.mark.parametrize("points", [np.zeros((0, 2)), np.zeros((0, 3)), np.array([0.1, 0.2]),
                                    np.zeros((3, 1))])
def test_hull_of_no_points_or_a_wrong_shape_is_a_typed_error(points):
    # an empty or 1-D array gave a bare IndexError (or TypeError)
    with pytest.raises(InvalidProblemError, match="points must be"):
        convex_hull_indices(points)
    with pytest.raises(InvalidProblemError, match="points must be"):
        SupportPolygon.from_points(points)


def test_bad_arguments_of_the_polygon_helpers_are_typed_errors():
    # a NaN margin shrank the polygon to half its size, a 1-vector point and a string ground
    # height gave a bare ValueError, an array for the polygon an AttributeError
    poly = SupportPolygon.from_points(SQUARE)
    with pytest.raises(InvalidProblemError, match="margin must be a length"):
        poly.shrunk(float("nan"))
    with pytest.raises(InvalidProblemError, match="the point must be"):
        poly.contains([0.5])
    with pytest.raises(InvalidProblemError, match="must be a SupportPolygon"):
        truncate_to_support([0, 0, 0.8], [0, 0, 700], [0, 0, 0], SQUARE, 0.0)
    with pytest.raises(InvalidProblemError, match="ground height must be a number"):
        zmp_of_wrench([0, 0, 0.8], [0, 0, 700], [0, 0, 0], "0")
    assert poly.shrunk(0.1).contains([0.5, 0.5]) and not poly.shrunk(0.1).contains([0.05, 0.5])
