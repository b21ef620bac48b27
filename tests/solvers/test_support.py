"""The support polygon (qpforce/solvers/support.py): the hull's input, the constructor's
checks, the points it measures, and the margin's shrinking."""

import numpy as np
import pytest

import qpforce
from qpforce.errors import InvalidProblemError
from qpforce.solvers.support import SupportPolygon, convex_hull_indices


@pytest.mark.parametrize("points, row", [
    (np.array([[0.0, np.nan], [1.0, 0.0], [0.0, 1.0]]), 0),  # gave [0, 2, 1, 2]
    (np.array([[0.0, 0.0], [1.0, 0.0], [np.inf, 1.0]]), 2),
    (np.array([[0.0, 0.0, 0.0], [1.0, -np.inf, 0.0], [0.0, 1.0, 0.0]]), 1),
    (np.array([[np.nan, 0.0]]), 0),
])
def test_a_hull_of_points_with_a_nan_or_an_infinity_is_a_typed_error(points, row):
    for hull in (qpforce.convex_hull_indices, SupportPolygon.from_points):
        with pytest.raises(InvalidProblemError, match=rf"points must have finite x and y "
                           rf"\[m\], got NaN or inf in row\(s\) \[{row}\]"):
            hull(points)


def test_a_hull_ignores_z_and_refuses_ragged_or_text_points():
    assert convex_hull_indices(np.array([[0, 0, np.nan], [1, 0, 0], [0, 1, 0.0]])) == [0, 1, 2]
    with pytest.raises(InvalidProblemError, match="points must be real numbers of shape "
                       r"\(n >= 1, 2 or 3\), got a ragged sequence"):
        convex_hull_indices([[0.0, 0.0], [1.0]])
    with pytest.raises(InvalidProblemError, match="got text"):
        convex_hull_indices([["0", "0"], ["1", "0"]])


SQUARE = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])


@pytest.mark.parametrize("vertices, match", [
    (np.zeros((0, 2)), "an empty support polygon has no vertices; give at least one"),
    (np.zeros((4, 3)), r"must be a \(k >= 1, 2\) array of \(x, y\) \[m\] \(counter-clockwise\), "
     r"got shape \(4, 3\); contact points \(x, y, z\) take SupportPolygon.from_points"),
    (np.zeros(4), r"got shape \(4,\)"),
    ([[0.0, 0.0], [1.0]], "ragged"),
    (np.where([[0], [1], [0], [1]], np.inf, SQUARE), r"the vertices must have finite x and y "
     r"\[m\], got NaN or inf in row\(s\) \[1, 3\]"),
    (SQUARE[::-1], "the 4 vertices run clockwise; give them counter-clockwise "
     r"\(vertices\[::-1\]\), or SupportPolygon.from_points"),
    (SQUARE[[0, 2, 1, 3]], r"not a strictly convex counter-clockwise polygon: vertex \d"),
    (np.array([[0.0, 0.0], [1.0, 0.0], [0.2, 0.2], [1.0, 1.0], [0.0, 1.0]]),  # a notch
     r"vertex 2 \[0.2, 0.2\] turns the wrong way"),
    (np.array([[0.0, 0.0], [0.5, 0.0], [1.0, 0.0]]), "lies on the line"),  # no area
    (np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 0.0], [0.0, 1.0]]), "repeats its neighbour"),
    ([[0.2, 0.3], [0.2, 0.3]], "the 2 vertices coincide"),  # projected every point to itself
])
def test_the_constructor_refuses_vertices_that_are_no_convex_ccw_polygon(vertices, match):
    # all were accepted: the clockwise square did not contain its own centre
    with pytest.raises(InvalidProblemError, match=match):
        SupportPolygon(vertices)


def test_the_constructor_keeps_valid_polygons_segments_and_points():
    square = SupportPolygon(SQUARE)
    assert square.contains([0.5, 0.5]) and square.signed_distance([0.5, 0.5]) == -0.5
    assert SupportPolygon.from_points(SQUARE[::-1]).contains([0.5, 0.5])  # the hull: ordered
    segment = SupportPolygon([[0.0, 0.0], [1.0, 0.0]])
    assert segment.contains([0.5, 0.0]) and segment.signed_distance([0.5, 1.0]) == 1.0
    point = SupportPolygon([[0.2, 0.3]])
    assert point.project([5.0, 5.0]).tolist() == [0.2, 0.3]
    given = SQUARE.copy()
    square = SupportPolygon(given)
    given[0] = 9.0  # the polygon keeps its own copy
    assert square.vertices[0].tolist() == [0.0, 0.0]


def test_unchecked_builds_what_the_cache_tests_itself():
    reordered = SupportPolygon.unchecked(SQUARE[[0, 2, 1, 3]])
    assert not reordered.is_convex_ccw()


@pytest.mark.parametrize("point, match", [
    ([0.5, 0.5, 0.0], r"the point must be \(x, y\) \[m\], 2 numbers, got shape \(3,\) "
     r"\(\[0.5, 0.5, 0.0\]\); give x and y only"),
    (np.array([0.5, 0.5, 7.0]), r"got shape \(3,\)"),
    ([0.5], r"got shape \(1,\)"),
    (["0.5", "0.5"], "got text"),
    ([0.5, None], "None, which is not a number"),
])
@pytest.mark.parametrize("vertices", [SQUARE, SQUARE[:2], SQUARE[:1]])
def test_a_point_that_is_not_x_y_is_a_typed_error(vertices, point, match):
    # contains and project dropped a z unseen (signed_distance on a segment too, and on a
    # polygon raised numpy's unpacking ValueError), as a ContactProblem refuses a 3-value ZMP
    polygon = SupportPolygon(vertices)
    for method in ("contains", "signed_distance", "project"):
        with pytest.raises(InvalidProblemError, match=rf"SupportPolygon.{method}: {match}"
                           if "point must be" in match else match):
            getattr(polygon, method)(point)
    with pytest.raises(InvalidProblemError, match=r"got shape \(4, 3\); give x and y only"):
        polygon.signed_distances(np.zeros((4, 3)))  # was read as (6, 2)


def test_a_nan_point_stays_outside_and_projects_to_nan():
    polygon = SupportPolygon(SQUARE)
    assert not polygon.contains(np.array([np.nan, 0.5]))
    assert np.isnan(polygon.project(np.array([np.nan, 0.5]))).any()
