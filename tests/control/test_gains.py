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
