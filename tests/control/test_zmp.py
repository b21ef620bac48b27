"""The yaw moment bound (the torsional friction of the support about the ZMP) and the ZMP's
truncation to the support with the CoM on the contact plane."""

import math
import warnings

import numpy as np
import pytest

from qpforce.control.balance import ControllerConfig
from qpforce.control.zmp import bound_yaw_moment, torsional_friction_limit, truncate_to_support
from qpforce.errors import ConfigError, InvalidProblemError
from qpforce.solvers.problem import zmp_of_wrench
from qpforce.solvers.support import SupportPolygon

SOLE = np.array([[0.10, 0.05, 0.0], [0.10, -0.05, 0.0], [-0.05, -0.05, 0.0],
                 [-0.05, 0.05, 0.0]])


def _largest_yaw_moment_by_search(points, zmp, force_z, mu, directions=3600):
    """max of sum_i ((p_i - zmp) x f_t,i)_z over tangential forces |f_t,i| <= mu F_z / alpha,
    each point's direction searched on a grid (the points' terms are independent)."""
    angles = np.linspace(0.0, 2.0 * np.pi, directions, endpoint=False)
    unit = np.stack([np.cos(angles), np.sin(angles)], axis=1)
    f = mu * force_z / len(points)
    total = 0.0
    for p in points:
        r = p[:2] - zmp
        total += (f * (r[0] * unit[:, 1] - r[1] * unit[:, 0])).max()
    return total


@pytest.mark.parametrize("zmp", [(0.025, 0.0), (0.09, -0.04), (-0.05, 0.05), (0.3, 0.2)])
def test_torsional_friction_is_the_largest_yaw_moment_friction_gives(zmp):
    zmp = np.array(zmp)
    expected = _largest_yaw_moment_by_search(SOLE, zmp, 700.0, 0.8)
    assert torsional_friction_limit(SOLE, zmp, 700.0, 0.8) == pytest.approx(expected, rel=1e-5)


def test_torsional_friction_is_zero_without_load_or_friction():
    zmp = np.array([0.025, 0.0])
    assert torsional_friction_limit(SOLE, zmp, 0.0, 1.0) == 0.0
    assert torsional_friction_limit(SOLE, zmp, -50.0, 1.0) == 0.0
    assert torsional_friction_limit(SOLE, zmp, 700.0, 0.0) == 0.0


def test_yaw_moment_is_clipped_to_the_torsion_and_kept_below_it():
    zmp = np.array([0.025, 0.0])
    limit = torsional_friction_limit(SOLE, zmp, 700.0, 1.0)
    assert 40.0 < limit < 70.0  # a Model I sole under its weight: tens of N m, not hundreds
    assert bound_yaw_moment(300.0, SOLE, zmp, 700.0, 1.0, 1.0) == limit
    assert bound_yaw_moment(-300.0, SOLE, zmp, 700.0, 1.0, 1.0) == -limit
    assert bound_yaw_moment(-300.0, SOLE, zmp, 700.0, 1.0, 0.5) == -0.5 * limit
    assert bound_yaw_moment(12.5, SOLE, zmp, 700.0, 1.0, 1.0) == 12.5  # untouched below
    assert bound_yaw_moment(300.0, SOLE, zmp, 700.0, 1.0, math.inf) == 300.0


@pytest.mark.parametrize("bad", [-1.0, float("nan"), "1", True])
def test_yaw_torsion_fraction_is_checked(bad):
    with pytest.raises(ConfigError, match="yaw_torsion_fraction"):
        ControllerConfig(yaw_torsion_fraction=bad)
    ControllerConfig(yaw_torsion_fraction=math.inf)  # no bound: allowed


@pytest.mark.parametrize("bad", [-1.0, -math.inf, float("nan")])
def test_bound_yaw_moment_refuses_a_negative_or_nan_fraction(bad):
    # -1 returned -limit for a demand of +5 N m (the sign flipped), NaN and -inf the demand
    # unbounded
    with pytest.raises(ConfigError, match="fraction"):
        bound_yaw_moment(5.0, SOLE, np.array([0.025, 0.0]), 700.0, 1.0, bad)


def test_torsion_of_no_contact_points_is_an_error():
    empty = np.zeros((0, 3))
    with pytest.raises(InvalidProblemError, match="no contact points"):
        torsional_friction_limit(empty, np.zeros(2), 700.0, 1.0)
    with pytest.raises(InvalidProblemError, match="no contact points"):
        bound_yaw_moment(5.0, empty, np.zeros(2), 700.0, 1.0, 1.0)


SQUARE = SupportPolygon.from_points(np.array([[0, 0], [1, 0], [1, 1], [0, 1.0]]))


@pytest.mark.parametrize("polygon", [SQUARE, SupportPolygon.from_points(np.array([[0, 0],
                                                                                 [1, 0.0]])),
                                     SupportPolygon.from_points(np.array([[0, 0.0]]))])
@pytest.mark.parametrize("com_z", [0.0, -0.0, 1e-320])
def test_a_com_on_the_contact_plane_is_refused_or_keeps_the_force(polygon, com_z):
    """With the CoM on the contact plane (or within 1e-300 m of it) F_xy has no lever arm:
    the truncation returned inf or NaN horizontal forces (with numpy's warnings). It is an
    InvalidProblemError, or with keep_force_on_plane the ZMP projected and F kept."""
    com, force = np.array([2.0, 0.5, com_z]), np.array([3.0, 0.0, 10.0])
    with pytest.raises(InvalidProblemError, match="the CoM is on the contact plane"):
        truncate_to_support(com, force, np.zeros(3), polygon, 0.0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        zmp, out, truncated = truncate_to_support(com, force, np.zeros(3), polygon, 0.0,
                                                  keep_force_on_plane=True)
    assert truncated and np.array_equal(out, force) and np.array_equal(zmp, polygon.project(
        zmp_of_wrench(com, force, np.zeros(3), 0.0)))
    # off the plane, above or below it, F_xy through the projected ZMP as before
    for height in (0.8, -0.3, 0.01):
        lifted = np.array([2.0, 0.5, height])
        kept = truncate_to_support(lifted, force, np.zeros(3), polygon, 0.0,
                                   keep_force_on_plane=True)
        zmp, out, truncated = truncate_to_support(lifted, force, np.zeros(3), polygon, 0.0)
        assert truncated and np.all(np.isfinite(out)) and out[2] == force[2]
        assert all(np.array_equal(a, b) for a, b in zip(kept[:2], (zmp, out), strict=True))
        np.testing.assert_allclose(zmp_of_wrench(lifted, out, np.zeros(3), 0.0), zmp,
                                   atol=1e-9)
    # a NaN is the caller's to handle, on the plane too: it passes through
    with np.errstate(divide="ignore", invalid="ignore"):
        _, out, _ = truncate_to_support([2.0, 0.5, 0.0], force, [np.nan, 0.0, 0.0], polygon,
                                        0.0)
    assert np.isnan(out[1])


@pytest.mark.parametrize("com_z", [1e-12, 1e-3, -1e-3, 0.0099])
def test_a_com_within_a_centimetre_of_the_contact_plane_is_on_it(com_z):
    """A CoM 1 mm above the plane gave F_xy = (c - zmp)_xy F_z / h through the projected
    ZMP: 50 F_z sideways for a ZMP 5 cm outside the sole, far beyond any floor's friction.
    Below MIN_LEVER_ARM_M (1 cm) the lever arm counts as none, as on the plane: an
    InvalidProblemError, or with keep_force_on_plane the ZMP projected and F kept."""
    from qpforce.control import zmp as zmp_module

    com, force = np.array([1.05, 0.5, com_z]), np.array([0.0, 0.0, 10.0])
    with pytest.raises(InvalidProblemError, match="the CoM is on the contact plane"):
        truncate_to_support(com, force, np.zeros(3), SQUARE, 0.0)
    zmp, out, truncated = truncate_to_support(com, force, np.zeros(3), SQUARE, 0.0,
                                              keep_force_on_plane=True)
    assert truncated and np.array_equal(out, force)
    np.testing.assert_array_equal(zmp, [1.0, 0.5])
    # at the bound and above it the lever arm is F_xy's again, through the projected ZMP
    assert zmp_module.MIN_LEVER_ARM_M == 0.01
    for height in (0.01, -0.01, 0.3):
        lifted = np.array([1.05, 0.5, height])
        zmp, out, truncated = truncate_to_support(lifted, force, np.zeros(3), SQUARE, 0.0)
        assert truncated and out[0] == pytest.approx(0.05 * 10.0 / height)
        np.testing.assert_array_equal(zmp, [1.0, 0.5])


@pytest.mark.parametrize("bad", [1, "yes", None, np.bool_(True)])
def test_keep_force_on_plane_must_be_true_or_false(bad):
    with pytest.raises(InvalidProblemError, match="keep_force_on_plane must be True or False"):
        truncate_to_support([0.5, 0.5, 0.8], [0.0, 0.0, 10.0], np.zeros(3), SQUARE, 0.0,
                            keep_force_on_plane=bad)


@pytest.mark.parametrize("below_com_m", [0.0, 1e-3])
def test_the_controller_on_the_contact_plane_keeps_finite_forces(model1, monkeypatch,
                                                                 below_com_m):
    """The balance controller on a robot whose CoM is on its contact plane (a robot down on
    its supports; here the plane's height patched to the CoM's, or 1 mm below it): the
    truncation's inf F_xy became the tick's forces, replaced by damping as non-finite
    torques, and 1 mm below it F_xy tens of F_z. The ZMP is projected with F kept: finite
    forces summing to F, a ZMP in the support, nothing replaced."""
    import pinocchio as pin

    from qpforce import solvers
    from qpforce.control import balance
    from qpforce.control.balance import BalanceController, BalanceReference
    from qpforce.control.state import RobotState
    from qpforce.robots.posture import standing_configuration

    q = standing_configuration(model1)
    q[3:7] = pin.Quaternion(pin.utils.rpyToMatrix(0.0, 0.4, 0.0)).coeffs()  # leaning 0.4 rad
    for name in ("pinv", "qp-pyramid/daqp"):
        controller = BalanceController(model1, solvers.make(name))
        monkeypatch.setattr(balance, "contact_plane", lambda points, kin=controller.kin: (
            float(kin.com[2]) - below_com_m, True))
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            tau = controller.compute(RobotState(q, np.zeros(model1.nv), 0.0),
                                     BalanceReference(com_position=np.array([0.0, 0.0, 0.79])))
        out = controller.output
        assert np.all(np.isfinite(tau)) and controller.nonfinite_torques == 0, name
        assert controller.solver_failures == 0, name
        assert out.zmp_truncated and np.all(np.isfinite(out.forces_in_world)), name
        assert np.all(np.isfinite(out.force_desired_in_world)), name
        if name == "pinv":  # the closed form meets the wrench's force exactly
            np.testing.assert_allclose(out.forces_in_world.sum(axis=0),
                                       out.force_desired_in_world, rtol=1e-9, atol=1e-6)
        points = controller.kin.site_positions[out.active_sites]
        assert SupportPolygon.from_points(points).contains(out.zmp_desired, tol=1e-9), name
