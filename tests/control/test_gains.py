"""Gain sets: a BalanceGains holds PDGains of finite gains >= 0, or is refused when built."""

import math
import re
from dataclasses import replace

import numpy as np
import pytest

from qpforce import PAPER_GAINS, STIFF_GAINS, BalanceGains, ConfigError, ControllerConfig, PDGains


@pytest.mark.parametrize("field, value, message", [
    ("com", PDGains(kp=-100.0, kd=50.0), "BalanceGains.com must be finite and >= 0"),
    ("torso", PDGains(kp=math.nan, kd=10.0), "BalanceGains.torso must be finite and >= 0"),
    ("heading", PDGains(kp=None, kd=10.0), "BalanceGains.heading must be (K_P, K_D)"),
    ("com", PDGains(kp=(100.0, 100.0), kd=50.0), "BalanceGains.com must be (K_P, K_D)"),
    ("base_attitude", PDGains(kp="400", kd=40.0), "BalanceGains.base_attitude must be (K_P"),
    ("com", {"kp": 100.0, "kd": 50.0}, "BalanceGains.com must be a PDGains"),
])
def test_gains_that_are_no_pd_of_finite_gains_ge_0_are_refused(field, value, message):
    """A negative, NaN, missing or misshapen gain (or a dict for a PDGains) ran: a negative
    CoM stiffness pushed the CoM away from its reference, None and a dict failed at the
    first tick with a bare TypeError / AttributeError."""
    with pytest.raises(ConfigError, match=re.escape(message)):
        BalanceGains(**{field: value})
    with pytest.raises(ConfigError, match=re.escape(message)):
        ControllerConfig(gains=replace(PAPER_GAINS, **{field: value}))


def test_the_presets_and_per_axis_gains_are_accepted():
    assert BalanceGains() == PAPER_GAINS
    assert replace(STIFF_GAINS, torso=PDGains(np.array([1.0, 2.0, 3.0]), np.float32(1.0)))
    assert BalanceGains(com=PDGains(0, 0)).com.kp_vector.tolist() == [0.0, 0.0, 0.0]


@pytest.mark.parametrize("kp, kd, bad", [
    (-1000.0, 10.0, "kp"), (1000.0, (10.0, -1.0, 10.0), "kd"), (math.nan, 10.0, "kp"),
    (math.inf, 10.0, "kp"), ("1000", 10.0, "kp"), (1000.0, None, "kd"), (1000.0, (1.0, 2.0), "kd")])
def test_a_pd_built_directly_is_checked_at_its_first_use(model1, kp, kd, bad):
    """A PDGains built without ``checked`` (a floating point target's, every tick) is checked
    where its per-axis gains are first read: a negative, infinite or non-numeric gain is a
    ConfigError naming it, and a controller given such a target refuses it (no torques)."""
    from qpforce.control.floating import FloatingPointTarget
    from qpforce.control.gains import gains_for

    gains = PDGains(kp, kd)
    with pytest.raises(ConfigError, match=f"PDGains {bad} must be"):
        _ = gains.kp_per_axis, gains.kd_per_axis
    from qpforce import BalanceController, BalanceReference, solvers
    from qpforce.sim.plant import MujocoPlant

    plant = MujocoPlant(model1)
    controller = BalanceController(model1, solvers.make("pinv"),
                                   ControllerConfig(gains=gains_for(model1)))
    state = plant.state()
    foot = FloatingPointTarget("right_foot", np.array([0.0, -0.1, 0.1]), gains=gains)
    reference = BalanceReference(com_position=np.array([0.0, 0.0, 0.8]),
                                 support_groups=("left_foot",), floating_points=(foot,))
    with pytest.raises(ConfigError, match=f"PDGains {bad} must be"):
        controller.compute(state, reference)
