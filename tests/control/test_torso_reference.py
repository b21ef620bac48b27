"""The torso reference rules of SWC: the paper's (world) and the pelvis-following one."""

from __future__ import annotations

import math

import numpy as np
import pytest

from qpforce.control.attitude import rotation_rpy
from qpforce.control.swc import SWCConfig
from qpforce.control.torso_reference import make_torso_reference
from qpforce.errors import ConfigError, QPForceError, UnknownNameError


def _tilt_of(rotation: np.ndarray) -> float:
    """Angle of the rotation's z axis from the world vertical [rad]."""
    return math.acos(float(np.clip(rotation[2, 2], -1.0, 1.0)))


def test_world_is_the_reference_as_given():
    rule = make_torso_reference("world")
    rotation, rate = rotation_rpy(0.0, 0.1, 0.0), np.array([0.0, 0.2, 0.0])
    out = rule.reference(rotation, rate, rotation_rpy(0.5, 0.4, 0.3), np.ones(3))
    assert out[0] is rotation and out[1] is rate


def test_within_the_dead_zone_the_reference_is_the_scenarios_own():
    rule = make_torso_reference("follow-pelvis", deadzone_rad=0.2, fraction=1.0)
    rotation, rate = np.eye(3), np.zeros(3)
    for roll, pitch in ((0.1, 0.1), (0.0, -0.19), (0.14, 0.0)):  # tilts below 0.2 rad
        base = rotation_rpy(roll, pitch, 1.0)
        out = rule.reference(rotation, rate, base, np.array([3.0, -2.0, 1.0]))
        assert out[0] is rotation and out[1] is rate


@pytest.mark.parametrize("fraction", [0.5, 1.0])
def test_beyond_the_dead_zone_the_reference_tilts_with_the_pelvis(fraction):
    deadzone = 0.2
    rule = make_torso_reference("follow-pelvis", deadzone_rad=deadzone, fraction=fraction)
    rng = np.random.default_rng(5)
    for _ in range(50):
        base = rotation_rpy(*rng.uniform(-0.7, 0.7, 2), rng.uniform(-3, 3))
        tilt = _tilt_of(base)
        omega = rng.normal(size=3)
        rotation, rate = rule.reference(np.eye(3), np.zeros(3), base, omega)
        if tilt <= deadzone:
            continue
        # tilted by the fraction of the excess, about the axis the pelvis is tilted about,
        # without any yaw of its own
        assert _tilt_of(rotation) == pytest.approx(fraction * (tilt - deadzone), abs=1e-12)
        z_ref, z_base = rotation[:, 2], base[:, 2]
        assert np.cross(z_ref, z_base) @ np.array([0.0, 0.0, 1.0]) == pytest.approx(0.0,
                                                                                 abs=1e-12)
        assert z_ref[:2] @ z_base[:2] >= 0.0  # toward the same side
        assert np.array_equal(rate, np.zeros(3))  # the scenario's angular velocity
    # with no dead zone and the whole tilt, the reference's z axis is the pelvis's
    full = make_torso_reference("follow-pelvis", deadzone_rad=0.0, fraction=1.0)
    base = rotation_rpy(0.3, -0.4, 0.8)
    np.testing.assert_allclose(full.reference(np.eye(3), np.zeros(3), base, np.zeros(3))[0]
                               [:, 2], base[:, 2], atol=1e-12)


def test_the_rules_are_chosen_by_name_with_typed_errors():
    with pytest.raises(UnknownNameError, match="available: follow-pelvis, world"):
        make_torso_reference("upright")
    with pytest.raises(ConfigError, match="fraction"):
        make_torso_reference("follow-pelvis", fraction=1.5)
    with pytest.raises(ConfigError, match="dead zone"):
        make_torso_reference("follow-pelvis", deadzone_rad=float("nan"))
    with pytest.raises(ConfigError, match="world"):
        make_torso_reference("world", deadzone_rad=0.1)
    with pytest.raises(QPForceError):  # checked when the SWC config is made
        SWCConfig(torso="upright")
    with pytest.raises(QPForceError):
        SWCConfig(torso_follow_fraction=-0.1)


def test_the_shipped_gait_follows_the_pelvis_and_the_papers_holds_the_world():
    assert SWCConfig().torso_rule().name == "follow-pelvis"
    assert SWCConfig.paper_eq22().torso_rule().name == "world"
