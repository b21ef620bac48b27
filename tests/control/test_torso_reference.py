"""The torso reference rules of SWC: the paper's (world), the pelvis-following one and the
pelvis-following one engaged by a saturated waist."""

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
    out = rule.reference(rotation, rate, rotation_rpy(0.5, 0.4, 0.3), np.ones(3), 1.0, 0.0)
    assert out[0] is rotation and out[1] is rate


def test_within_the_dead_zone_the_reference_is_the_scenarios_own():
    rule = make_torso_reference("follow-pelvis", deadzone_rad=0.2, fraction=1.0)
    rotation, rate = np.eye(3), np.zeros(3)
    for roll, pitch in ((0.1, 0.1), (0.0, -0.19), (0.14, 0.0)):  # tilts below 0.2 rad
        base = rotation_rpy(roll, pitch, 1.0)
        out = rule.reference(rotation, rate, base, np.array([3.0, -2.0, 1.0]), 1.0, 0.0)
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
        rotation, rate = rule.reference(np.eye(3), np.zeros(3), base, omega, 0.0, 0.0)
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
    rotation = full.reference(np.eye(3), np.zeros(3), base, np.zeros(3), 0.0, 0.0)[0]
    np.testing.assert_allclose(rotation[:, 2], base[:, 2], atol=1e-12)


def test_waist_gated_follows_only_after_a_waist_saturation_and_until_the_pelvis_is_back():
    follow = make_torso_reference("follow-pelvis", deadzone_rad=0.2, fraction=1.0)
    gated = make_torso_reference("waist-gated", deadzone_rad=0.2, fraction=1.0,
                                 waist_load_fraction=0.95, hold_s=0.5)
    upright, tilted = rotation_rpy(0.0, 0.1, 0.5), rotation_rpy(0.0, 0.5, 0.5)
    rotation, rate = rotation_rpy(0.0, 0.0, 0.5), np.zeros(3)

    def follows(time_s, base, load):  # tilted with the pelvis at this tick?
        out = gated.reference(rotation, rate, base, np.zeros(3), load, time_s)
        assert out[1] is rate
        return out[0] is not rotation

    # beyond the dead zone, the waist below the threshold: the scenario's reference
    assert not follows(0.0, tilted, 0.9) and not gated.engaged
    # the waist saturates: engaged, the very reference follow-pelvis gives
    assert follows(0.001, tilted, 0.95) and gated.engaged
    np.testing.assert_array_equal(
        gated.reference(rotation, rate, tilted, np.zeros(3), 0.2, 0.002)[0],
        follow.reference(rotation, rate, tilted, np.zeros(3), 0.0, 0.0)[0])
    # held while the pelvis stays beyond the dead zone, long after the saturation
    assert follows(3.0, rotation_rpy(0.3, 0.0, 0.0), 0.0)
    # released once the pelvis is back within it
    assert not follows(3.001, upright, 0.0) and not gated.engaged
    assert not follows(3.2, tilted, 0.5)  # 3 s after the saturation: not re-engaged
    # a saturation with the pelvis within the dead zone engages it when the pelvis leaves
    # the dead zone within hold_s, and not later
    assert not follows(4.0, upright, 1.0)
    assert follows(4.4, tilted, 0.3)
    assert not follows(4.5, upright, 0.3) and not follows(4.6, tilted, 0.3)
    # one state per controller: two rules made from one config do not share it
    config = SWCConfig()
    a, b = config.torso_rule(), config.torso_rule()
    a.reference(rotation, rate, tilted, np.zeros(3), 1.0, 0.0)
    assert a.engaged and not b.engaged
    # a time earlier than the last call's (the controller run again) holds nothing over
    assert follows(5.0, tilted, 1.0)
    assert not follows(0.0, tilted, 0.0) and not gated.engaged


def test_the_rules_are_chosen_by_name_with_typed_errors():
    with pytest.raises(UnknownNameError, match="available: follow-pelvis, waist-gated, world"):
        make_torso_reference("upright")
    with pytest.raises(ConfigError, match="fraction"):
        make_torso_reference("follow-pelvis", fraction=1.5)
    with pytest.raises(ConfigError, match="dead zone"):
        make_torso_reference("follow-pelvis", deadzone_rad=float("nan"))
    with pytest.raises(ConfigError, match="fraction in \\(0, 1\\]"):
        make_torso_reference("waist-gated", waist_load_fraction=0.0)
    with pytest.raises(ConfigError, match="hold"):
        make_torso_reference("waist-gated", hold_s=-1.0)
    with pytest.raises(ConfigError, match="dead zone"):
        make_torso_reference("waist-gated", deadzone_rad=-0.1)
    with pytest.raises(ConfigError, match="world"):
        make_torso_reference("world", deadzone_rad=0.1)
    with pytest.raises(QPForceError):  # checked when the SWC config is made
        SWCConfig(torso="upright")
    with pytest.raises(QPForceError):
        SWCConfig(torso_follow_fraction=-0.1)


def test_the_shipped_gait_gates_on_the_waist_and_the_papers_holds_the_world():
    rule = SWCConfig(torso_deadzone_rad=0.3, torso_waist_load_fraction=0.9,
                     torso_hold_s=0.4).torso_rule()
    assert (rule.name, rule.deadzone_rad, rule.waist_load_fraction, rule.hold_s) == (
        "waist-gated", 0.3, 0.9, 0.4)
    assert SWCConfig(torso="follow-pelvis", torso_deadzone_rad=0.3).torso_rule().deadzone_rad \
        == 0.3
    assert SWCConfig.paper_eq22().torso_rule().name == "world"


@pytest.mark.parametrize("rule, option", [("follow-pelvis", "deadzone_rad"),
                                          ("follow-pelvis", "fraction"),
                                          ("waist-gated", "waist_load_fraction"),
                                          ("waist-gated", "hold_s")])
def test_an_option_that_is_not_a_number_is_named(rule, option):
    """True was taken as 1 (a hold of 1 s, a full follow), a string said only "must be real
    number, not str"; numpy's numbers are numbers."""
    for bad in (True, "0.1", None):
        with pytest.raises(ConfigError, match=f"{rule}'?: option {option} must be a number"):
            make_torso_reference(rule, **{option: bad})
    assert getattr(make_torso_reference(rule, **{option: np.float64(0.5)}), option) == 0.5
