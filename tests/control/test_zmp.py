"""The yaw moment bound: the torsional friction of the support about the ZMP."""

import math

import numpy as np
import pytest

from qpforce.control.balance import ControllerConfig
from qpforce.control.zmp import bound_yaw_moment, torsional_friction_limit
from qpforce.errors import ConfigError, InvalidProblemError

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
