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
