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


def _edge_by_edge(polygon: SupportPolygon, margin: float) -> np.ndarray:
    """The shrunk polygon's vertices as the margin's construction makes them: each edge
    moved inward, each vertex where two neighbours meet (what ``shrunk`` returned before,
    also where it was wrong)."""
    planes = [(nx, ny, off + margin) for nx, ny, off in polygon._halfplanes]
    out = []
    for (px, py, p_off), (nx, ny, off) in zip(planes[-1:] + planes[:-1], planes, strict=True):
        det = px * ny - py * nx
        out.append(((p_off * ny - py * off) / det, (px * off - p_off * nx) / det))
    return np.array(out)


def _area(polygon: SupportPolygon) -> float:
    x, y = polygon.vertices.T
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y)) if len(x) >= 3 else 0.0


UNIT = SupportPolygon(SQUARE)
SOLE = SupportPolygon.from_points(np.array([[0.10, 0.05], [0.10, -0.05], [-0.05, -0.05],
                                            [-0.05, 0.05]]))  # Model I's, 0.15 x 0.10 m
IRREGULAR = SupportPolygon(np.array([[0.0, 0.0], [0.2, 0.0], [0.23, 0.03], [0.22, 0.06],
                                     [0.05, 0.09]]))  # short edges that vanish first


@pytest.mark.parametrize("polygon, inradius", [(UNIT, 0.5), (SOLE, 0.05), (IRREGULAR, None)])
def test_a_growing_margin_never_grows_the_shrunk_polygon(polygon, inradius):
    """Past the inradius the moved edges' intersections were the polygon turned inside out,
    which grew back ([0.4, 0.6]^2 at 0.6, the whole unit square at 1.0); below it, where an
    edge vanished, the half-size fallback jumped up. Every result lies within the one of a
    smaller margin; beyond the inradius the deepest points are left."""
    radius = polygon.inradius()
    if inradius is not None:
        assert radius == pytest.approx(inradius, abs=1e-15)
    previous = polygon
    for margin in np.linspace(0.0, 2.5 * radius, 301)[1:]:
        shrunk = polygon.shrunk(margin)
        assert _area(shrunk) <= _area(previous) + 1e-15, margin
        assert all(previous.contains(v, tol=1e-9) for v in shrunk.vertices), margin
        for nx, ny, off in polygon._halfplanes:  # at least the margin inside every edge
            depth = min(margin, radius)
            assert np.all(shrunk.vertices @ [nx, ny] - off >= depth - 1e-9), margin
        previous = shrunk


def test_beyond_the_inradius_the_deepest_points_are_left():
    for margin in (0.5, 0.6, 0.9, 1.0, 10.0):
        assert UNIT.shrunk(margin).vertices.tolist() == [[0.5, 0.5]]
    for margin in (0.05, 0.06, 1.0):  # the sole's segment of centres, between its long edges
        ends = SOLE.shrunk(margin).vertices
        assert np.array(sorted(ends.tolist())) == pytest.approx(
            np.array([[0.0, 0.0], [0.05, 0.0]]), abs=1e-15)
    triangle = SupportPolygon([[0.0, 0.0], [4.0, 0.0], [0.0, 3.0]])  # a 3-4-5 triangle: r = 1
    assert triangle.inradius() == pytest.approx(1.0, abs=1e-15)
    assert triangle.shrunk(1.5).vertices == pytest.approx(np.array([[1.0, 1.0]]), abs=1e-15)
    segment = SupportPolygon(SQUARE[:2])
    assert segment.inradius() == 0.0 and segment.shrunk(0.5) is segment  # as before


@pytest.mark.parametrize("polygon", [UNIT, SOLE, IRREGULAR])
def test_below_the_inradius_the_shrunk_polygon_is_the_edge_by_edge_one_bit_for_bit(polygon):
    """Where each moved edge keeps a side (every edge of the square and the sole up to the
    inradius: the controller's 0.01 m on Model I's soles), the vertices are the
    construction's to the bit."""
    radius, kept = polygon.inradius(), 0
    for margin in [0.01, *np.linspace(0.0, radius, 97)[1:-1]]:
        expected = _edge_by_edge(polygon, margin)
        holds = all(nx * x + ny * y - off >= margin - 1e-9 for x, y in expected
                    for nx, ny, off in polygon._halfplanes)
        if holds:
            assert np.array_equal(polygon.shrunk(margin).vertices, expected), margin
            kept += 1
    assert kept >= 10 and (polygon is IRREGULAR or kept == 96)
