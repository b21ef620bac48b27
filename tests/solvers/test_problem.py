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


@pytest.mark.parametrize("field, value, match", [
    ("points_in_world", [[0, 0, 0], [1, 1]], r"points_in_world must be real numbers of shape "
     r"\(alpha, 3\), got a ragged sequence"),
    ("com_in_world", [0, [1, 2], 3], r"com_in_world must be real numbers of shape \(3,\), "
     r"got a ragged sequence"),
    ("force_in_world", [0, [1, 2], 3], r"force_in_world must be real numbers of shape "
     r"\(3,\), got a ragged sequence"),
    ("moment_about_com_in_world", [[0], 0, 0], r"moment_about_com_in_world .* ragged"),
    ("desired_zmp_in_world", [0, [0]], r"desired_zmp_in_world .* \(2,\), got a ragged"),
    ("normals_in_world", [[0, 0, 1]] * 7 + [[0, 1]], r"normals_in_world .* ragged"),
])
def test_ragged_fields_are_typed_errors_naming_the_field_and_its_shape(field, value, match):
    # numpy's bare "inhomogeneous shape" ValueError escaped (np.iscomplexobj ran first)
    args = {"points_in_world": double_support(), "com_in_world": COM, "force_in_world": F,
            field: value}
    with pytest.raises(InvalidProblemError, match=match):
        ContactProblem(**args)


@pytest.mark.parametrize("field, value, match", [
    ("force_in_world", ["0", "0", "736"], r"force_in_world must be real numbers of shape "
     r"\(3,\), got text \(give numbers, not strings\)"),
    ("com_in_world", np.array(["0", "0", "0.8"]), "com_in_world .* got text"),
    ("points_in_world", np.ones((8, 3), dtype=bool), r"points_in_world must be real numbers "
     r"of shape \(alpha, 3\), got booleans"),
    ("force_in_world", [0.0, True, 736.0], "force_in_world .* got booleans"),
    ("force_in_world", [0.0, None, 736.0], "force_in_world .* got None, which is not a "
     "number"),
    ("force_in_world", np.array([0.0, None, 736.0]), "got None, which is not a number"),
    ("desired_zmp_in_world", ["0.02", "0"], "desired_zmp_in_world .* got text"),
])
def test_text_booleans_and_none_are_refused_in_arrays_as_for_mu(field, value, match):
    # the strings were read as numbers and the bools as 0 and 1 (mu="0.5" and mu=True are
    # refused); a None gave "has NaN or inf entries"
    args = {"points_in_world": double_support(), "com_in_world": COM, "force_in_world": F,
            field: value}
    with pytest.raises(InvalidProblemError, match=match):
        ContactProblem(**args)
    for bad in ("0.5", True):
        with pytest.raises(InvalidProblemError, match="mu must be a finite number"):
            ContactProblem(double_support(), COM, F, mu=bad)


def test_numbers_in_lists_tuples_and_numpy_scalars_stay_accepted():
    listed = ContactProblem(double_support().tolist(), (0, 0, 0.8), [np.float32(0), 0, 736])
    arrays = ContactProblem(double_support(), COM, F)
    assert np.array_equal(listed.points_in_world, arrays.points_in_world)
    assert np.array_equal(listed.force_in_world, arrays.force_in_world)
    assert listed.force_in_world.dtype == np.float64


def test_the_problems_arrays_are_its_own_and_read_only():
    """A write into a problem's force left its cached moment (from the desired ZMP) at the
    old force while pinv used the new one; the arrays are the problem's copies, read-only,
    and the caller's stay writeable."""
    pts, com, force = double_support(), COM.copy(), F.copy()
    normals, zmp = np.tile([0.0, 0.0, 2.0], (len(pts), 1)), np.array([0.02, 0.0])
    torque = (np.zeros((2, 3 * len(pts))), np.zeros(2), np.full(2, 100.0))
    problem = ContactProblem(pts, com, force, np.zeros(3), zmp, normals_in_world=normals,
                             joint_torque_map=torque[0], joint_torque_offset_Nm=torque[1],
                             joint_torque_limits_Nm=torque[2])
    moment = problem.moment.copy()
    for name in ("points_in_world", "com_in_world", "force_in_world",
                 "moment_about_com_in_world", "desired_zmp_in_world", "normals_in_world",
                 "joint_torque_map", "joint_torque_offset_Nm", "joint_torque_limits_Nm"):
        array = getattr(problem, name)
        with pytest.raises(ValueError, match="read-only"):
            array[0] *= 2
    for given in (pts, com, force, normals, zmp, *torque):  # copied, not frozen in place
        assert given.flags.writeable
    force[2] *= 2  # the caller's array changes, the problem's does not
    assert problem.force_in_world[2] == F[2] and np.array_equal(problem.moment, moment)
    forces = solvers.make("pinv").distribute(problem).forces_in_world
    np.testing.assert_allclose(forces.sum(axis=0), F, atol=1e-9)
