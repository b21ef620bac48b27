"""The signs of a fall, dated in logs whose signs are known by construction."""

import numpy as np
import pytest

from qpforce.analysis.falls import (
    SIGNS,
    FallSignThresholds,
    fall_signs,
    format_fall_signs,
    summarize_fall_signs,
)
from qpforce.errors import ConfigError, InvalidOptionError
from qpforce.sim.loop import SimulationLog

DT = 1e-3


def _log(n=1000, fell_at_s=None):
    """Both feet down and still, the pelvis level, torques at zero: no sign anywhere."""
    feet = np.zeros((n, 2, 3))
    feet[:, 0, 1], feet[:, 1, 1] = 0.055, -0.055
    series = {"t": np.arange(n) * DT, "foot_position": feet,
              "foot_contact": np.ones((n, 2), dtype=bool), "base_rpy": np.zeros((n, 3)),
              "torques": np.zeros((n, 3))}
    return SimulationLog("s", "d", "r", ["left_foot", "right_foot"], ["a", "b", "c"], DT,
                         series=series, fell=fell_at_s is not None, fall_time_s=fell_at_s)


LIMITS = np.array([100.0, 50.0, np.inf])


def test_a_quiet_log_shows_no_sign():
    """Nothing moves, and a heading that crosses +-pi by 0.1 rad is no turn."""
    log = _log()
    yaw = np.linspace(3.1, 3.2, 1000)
    log.series["base_rpy"][:, 2] = (yaw + np.pi) % (2 * np.pi) - np.pi
    signs = fall_signs(log, 0.2, LIMITS)
    assert signs.onset_s == dict.fromkeys(SIGNS) and signs.first is None
    assert signs.saturated_joint is None


def test_each_sign_is_dated_from_the_push():
    """From the push at 0.2 s: joint b at 98 % of its 50 N m at 0.30 s; the pelvis rolled
    past 0.3 rad at 0.45 s; turned by more than 0.5 rad from its yaw at the push (which
    was already 3 rad, wrapping past pi) at 0.50 s; pitched past 0.5 rad at 0.70 s; the
    left sole sliding 1 mm per tick while down from 0.55 s (0.15 m after 150 ticks, at
    0.70 s); both feet off from 0.80 s for 50 ticks. An infinite limit never saturates."""
    log = _log()
    s = log.series
    s["torques"][300:, 1] = 49.0
    s["torques"][:, 2] = 1e9  # joint c: unlimited
    s["base_rpy"][450:, 0] = 0.31
    yaw = np.full(1000, 3.0)
    yaw[500:] = 3.0 + 0.51
    s["base_rpy"][:, 2] = (yaw + np.pi) % (2 * np.pi) - np.pi  # as measured: wrapped
    s["base_rpy"][700:, 1] = -0.51
    s["foot_position"][550:, 0, 0] = np.arange(450) * 1e-3
    s["foot_contact"][800:850] = False
    signs = fall_signs(log, 0.2, LIMITS)
    expected = {"torque_saturation": 0.1, "pelvis_roll": 0.25, "pelvis_yaw": 0.3,
                "pelvis_pitch": 0.5, "stance_slip": 0.5, "flight": 0.6}
    assert signs.onset_s == pytest.approx(expected, abs=1.5e-3)
    assert signs.saturated_joint == "b" and signs.first == "torque_saturation"
    d = signs.as_dict()
    assert d["first"] == "torque_saturation" and d["onset_s"]["flight"] == \
        pytest.approx(0.6, abs=1.5e-3)
    # the same log cut by a fall at 0.6 s: what came after the fall is not a sign of it
    log.fell, log.fall_time_s = True, 0.6
    cut = fall_signs(log, 0.2, LIMITS)
    assert cut.onset_s["pelvis_pitch"] is None and cut.onset_s["flight"] is None
    assert cut.onset_s["pelvis_yaw"] == pytest.approx(0.3, abs=1.5e-3)
    # no limits given: saturation is not dated
    assert fall_signs(log, 0.2).onset_s["torque_saturation"] is None


def test_short_flights_and_the_thresholds():
    """Both feet off for 20 ticks is no flight at the default 30 ms, one at 15 ms; a
    threshold must be a positive number."""
    log = _log()
    log.series["foot_contact"][400:420] = False
    assert fall_signs(log, 0.0).onset_s["flight"] is None
    short = fall_signs(log, 0.0, thresholds=FallSignThresholds(flight_s=0.015))
    assert short.onset_s["flight"] == pytest.approx(0.4, abs=1.5e-3)
    for bad in (0.0, -1.0, float("nan"), True, "0.3"):
        with pytest.raises(ConfigError, match="pelvis_roll_rad"):
            FallSignThresholds(pelvis_roll_rad=bad)
    with pytest.raises(InvalidOptionError, match="flight_s"):  # lists the settings it has
        FallSignThresholds(flight_ms=30)
    with pytest.raises(ConfigError, match="torque_limits_Nm"):
        fall_signs(log, 0.0, np.ones(5))


def test_the_summary_counts_falls_and_survivors_apart():
    a = {"onset_s": {**dict.fromkeys(SIGNS), "pelvis_yaw": 0.3, "flight": 0.5},
         "saturated_joint": "b", "first": "pelvis_yaw"}
    b = {"onset_s": {**dict.fromkeys(SIGNS), "pelvis_yaw": 0.5}, "saturated_joint": None,
         "first": "pelvis_yaw"}
    c = {"onset_s": dict.fromkeys(SIGNS), "saturated_joint": None, "first": None}
    summary = summarize_fall_signs([a, b, c, None], [True, True, False, True])
    fell, survived = summary["fell"], summary["survived"]
    assert fell["runs"] == 2 and survived["runs"] == 1
    assert fell["signs"]["pelvis_yaw"] == {"runs": 2, "first": 2, "median_onset_s": 0.4}
    assert fell["signs"]["flight"]["runs"] == 1 and fell["first_saturated_joint"] == {"b": 1}
    assert survived["signs"]["pelvis_yaw"]["median_onset_s"] is None
    table = format_fall_signs(summary)
    assert "fell (2)" in table and "survived (1)" in table and "0.40 s" in table
    assert "first joint at its limit in the falls: b 1" in table
