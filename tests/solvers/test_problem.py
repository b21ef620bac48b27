"""The distributor API's ContactProblem: what it accepts and what it refuses."""

import numpy as np
import pytest

from qpforce import ContactProblem, InvalidProblemError, solvers
from qpforce.solvers.support import SupportPolygon

from ..helpers import double_support

COM = np.array([0.0, 0.0, 0.8])
F = np.array([0.0, 0.0, 736.0])


@pytest.mark.parametrize("value", [np.int64(1), np.int32(0), np.float32(0.5), 1, 0.5])
def test_numpy_numbers_are_numbers_for_mu_and_the_normal_bound(value):
    problem = ContactProblem(double_support(), COM, F, mu=value, min_normal_force_N=value)
    assert problem.mu == float(value) and type(problem.mu) is float
    assert problem.min_normal_force_N == float(value)
    assert solvers.make("qp-unilateral/daqp").distribute(problem).status.name == "OPTIMAL"


@pytest.mark.parametrize("kwargs, match", [
    ({"support": "abc"}, "support must be the points' SupportPolygon"),
    ({"support": double_support()}, "support must be the points' SupportPolygon"),
    ({"joint_torque_map": np.zeros((2, 24)), "joint_torque_offset_Nm": np.zeros(2),
      "joint_torque_limits_Nm": "abc"}, "joint_torque_limits_Nm must be 2 positive values"),
    ({"joint_torque_map": np.zeros((2, 24)), "joint_torque_offset_Nm": np.zeros(2),
      "joint_torque_limits_Nm": [100.0, None]}, "joint_torque_limits_Nm must be 2 positive"),
    ({"points_in_world": double_support() + 1e-3j}, "points_in_world must be real numbers"),
    ({"force_in_world": F + 0j}, "force_in_world must be real numbers"),
])
def test_inputs_of_the_wrong_kind_are_typed_errors(kwargs, match):
    args = {"points_in_world": double_support(), "com_in_world": COM, "force_in_world": F,
            **kwargs}
    with pytest.raises(InvalidProblemError, match=match):
        ContactProblem(**args)


def test_a_given_support_polygon_is_used():
    pts = double_support()
    problem = ContactProblem(pts, COM, F, support=SupportPolygon.from_points(pts))
    assert solvers.make("pinv").distribute(problem).status.name == "OPTIMAL"


@pytest.mark.parametrize("fz", [0.0, -1.0])
def test_a_wrench_without_a_positive_normal_force_has_no_zmp(fz):
    """``zmp_of_wrench`` and ``truncate_to_support`` raised a bare ZeroDivisionError at
    F_z = 0 and returned a ZMP for F_z < 0; both say what is missing now."""
    from qpforce.control.zmp import truncate_to_support
    from qpforce.solvers.problem import zmp_of_wrench

    with pytest.raises(InvalidProblemError, match="positive normal force"):
        zmp_of_wrench([0.0, 0.0, 0.8], [5.0, 0.0, fz], [0.0, 0.0, 0.0], 0.0)
    for points in (double_support(), np.array([[0.1, 0.0, 0.0], [-0.1, 0.0, 0.0]])):
        polygon = SupportPolygon.from_points(points)
        with pytest.raises(InvalidProblemError, match="positive normal force"):
            truncate_to_support([0.0, 0.0, 0.8], [5.0, 0.0, fz], [0.0, 0.0, 0.0], polygon, 0.0)
    nan = zmp_of_wrench([0.0, 0.0, 0.8], [5.0, 0.0, np.nan], [0.0, 0.0, 0.0], 0.0)
    assert np.isnan(nan).all()  # a NaN request stays the caller's to handle
