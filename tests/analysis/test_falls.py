"""The signs of a fall, dated in logs whose signs are known by construction."""

import warnings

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
    series = {"t": np.arange(n) * DT, "foot_position": feet, "foot_rpy": np.zeros((n, 2, 3)),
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
    left sole sliding 1 mm per tick while down from 0.55 s (beyond 0.15 m after 151 ticks,
    at 0.701 s); the right one turning 1.9 mrad per tick from 0.60 s (past 0.3 rad
    at 0.758 s); both feet off from 0.80 s for 50 ticks. An infinite limit never saturates."""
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
    s["foot_rpy"][600:, 1, 2] = -np.arange(400) * 1.9e-3
    s["foot_contact"][800:850] = False
    signs = fall_signs(log, 0.2, LIMITS)
    expected = {"torque_saturation": 0.1, "pelvis_roll": 0.25, "pelvis_yaw": 0.3,
                "pelvis_pitch": 0.5, "stance_slip": 0.501, "sole_turn": 0.558, "flight": 0.6}
    assert signs.onset_s == pytest.approx(expected, abs=1e-9)
    assert signs.saturated_joint == "b" and signs.first == "torque_saturation"
    d = signs.as_dict()
    assert d["first"] == "torque_saturation" and d["onset_s"]["flight"] == \
        pytest.approx(0.6, abs=1e-9)
    # the same log cut by a fall at 0.6 s: what came after the fall is not a sign of it
    log.fell, log.fall_time_s = True, 0.6
    cut = fall_signs(log, 0.2, LIMITS)
    assert cut.onset_s["pelvis_pitch"] is None and cut.onset_s["flight"] is None
    assert cut.onset_s["pelvis_yaw"] == pytest.approx(0.3, abs=1e-9)
    # no limits given: saturation is not dated
    assert fall_signs(log, 0.2).onset_s["torque_saturation"] is None


def test_short_flights_and_the_thresholds():
    """Both feet off for 20 ticks is no flight at the default 30 ms, one at 15 ms; a
    threshold must be a positive number."""
    log = _log()
    log.series["foot_contact"][400:420] = False
    assert fall_signs(log, 0.0).onset_s["flight"] is None
    short = fall_signs(log, 0.0, thresholds=FallSignThresholds(flight_s=0.015))
    assert short.onset_s["flight"] == pytest.approx(0.4, abs=1e-9)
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
    early = {"onset_s": dict.fromkeys(SIGNS), "saturated_joint": None, "first": None,
             "window_s": 0.0}  # fell before the push
    summary = summarize_fall_signs([a, b, c, None, early],
                                   np.array([True, True, False, True, True]))  # numpy's bools
    fell, survived = summary["fell"], summary["survived"]
    assert fell["runs"] == 2 and survived["runs"] == 1 and fell["undated"] == 1
    assert fell["signs"]["pelvis_yaw"] == {"runs": 2, "first": 2, "median_onset_s": 0.4}
    assert fell["signs"]["flight"]["runs"] == 1 and fell["first_saturated_joint"] == {"b": 1}
    assert survived["signs"]["pelvis_yaw"]["median_onset_s"] is None
    table = format_fall_signs(summary)
    assert "fell (2)" in table and "survived (1)" in table and "0.40 s" in table
    assert "first joint at its limit in the falls: b 1" in table


def test_the_edges_of_each_sign_to_the_tick():
    """29 ticks off the ground are no flight, 30 are one, dated from their first tick; a
    flight under way at the push is dated 0; a sign at the fall's own tick is the fall's, not
    a sign of it; a foot that moves while off the ground does not slide; the turn is measured
    from the heading at the push, whatever it drifted before; NaN samples are no sign."""
    log = _log()
    c = log.series["foot_contact"]
    c[300:329] = False
    assert fall_signs(log, 0.0).onset_s["flight"] is None
    c[500:530] = False
    assert fall_signs(log, 0.0).onset_s["flight"] == pytest.approx(0.5, abs=1e-9)
    assert fall_signs(log, 0.51).onset_s["flight"] is None  # 20 of its ticks after 0.51 s
    c[600:700] = False
    assert fall_signs(log, 0.62).onset_s["flight"] == pytest.approx(0.0, abs=1e-9)
    assert fall_signs(log, 0.62).window_s == pytest.approx(0.38, abs=1e-9)

    log = _log()
    log.fell, log.fall_time_s = True, float(log.series["t"][700])
    log.series["base_rpy"][700:, 0] = 0.4  # from the fall's tick on
    assert fall_signs(log, 0.2).onset_s["pelvis_roll"] is None
    log.series["base_rpy"][699, 0] = 0.4
    assert fall_signs(log, 0.2).onset_s["pelvis_roll"] == pytest.approx(0.499, abs=1e-9)
    assert fall_signs(log, 0.8).window_s == 0.0  # fell before: nothing searched

    log = _log()
    p, c = log.series["foot_position"], log.series["foot_contact"]
    p[100:400, 0, 0] = np.arange(300) * 1e-2  # 1 cm per tick while off the ground...
    c[100:400, 0] = False
    p[400:, 0, 0] = p[399, 0, 0] + 0.2  # touching down 0.2 m from its last airborne sample
    assert fall_signs(log, 0.0).onset_s["stance_slip"] is None
    p[600:, 1, 0] = np.arange(400) * 1e-3  # ... and 1 mm per tick while down: 0.15 m at 751
    assert fall_signs(log, 0.0).onset_s["stance_slip"] == pytest.approx(0.751, abs=1e-9)
    p[650, 1, 0] = np.nan  # a NaN sample loses its two steps (2 mm), not the rest
    assert fall_signs(log, 0.0).onset_s["stance_slip"] == pytest.approx(0.753, abs=1e-9)

    log = _log()
    yaw = log.series["base_rpy"][:, 2]
    yaw[:] = np.linspace(-2.0, 0.0, 1000)  # 2 rad of drift before the push...
    y0 = yaw[400]
    yaw[401:], yaw[800:] = y0 + 0.3, y0 + 0.55  # ... then 0.55 rad from the push's heading
    assert fall_signs(log, 0.4).onset_s["pelvis_yaw"] == pytest.approx(0.4, abs=1e-9)
    yaw[400] = np.nan  # the heading at the push unknown: the first finite one after it
    assert fall_signs(log, 0.4).onset_s["pelvis_yaw"] is None  # 0.25 rad from y0 + 0.3
    yaw[900:] = y0 + 0.9
    assert fall_signs(log, 0.4).onset_s["pelvis_yaw"] == pytest.approx(0.5, abs=1e-9)
    for after_s in (float("nan"), -5.0, "abc"):
        with pytest.raises(ConfigError, match="after_s"):
            fall_signs(log, after_s)
    with pytest.raises(ConfigError, match="torque_limits_Nm must be the motors' limits"):
        fall_signs(log, 0.0, "abc")
    with pytest.raises(ConfigError, match="thresholds must be a FallSignThresholds"):
        fall_signs(log, 0.0, thresholds={"pelvis_roll_rad": 0.1})
    for limits in (np.array([100.0, 0.0, 1.0]), np.array([100.0, np.nan, 1.0])):
        with pytest.raises(ConfigError, match="> 0"):
            fall_signs(log, 0.0, limits)


def test_a_sole_turning_on_the_floor_is_dated_by_its_turn_in_contact():
    """The right sole turns 1.9 mrad per tick while down from 0.5 s (past 0.3 rad after 158
    ticks, at 0.658 s from a push at 0.0 s), its yaw wrapping past pi on the way: a sole
    turning within one stance. A flag flickering off for less than 20 ms keeps the stance, a
    longer lift starts a new one; turning while off the ground and touching down turned is
    no sign; a log without ``foot_rpy`` leaves the sign undated."""
    log = _log()
    yaw = np.full(1000, 3.0)
    yaw[500:] += np.arange(500) * 1.9e-3
    log.series["foot_rpy"][:, 1, 2] = (yaw + np.pi) % (2 * np.pi) - np.pi  # as measured
    yaw = log.series["foot_rpy"][:, 1, 2]
    assert fall_signs(log, 0.0).onset_s["sole_turn"] == pytest.approx(0.658, abs=1e-9)
    assert fall_signs(log, 0.9).onset_s["sole_turn"] is None  # 0.19 rad after 0.9 s
    yaw[600] = np.nan  # a NaN sample is skipped, the turn measured over the others
    assert fall_signs(log, 0.0).onset_s["sole_turn"] == pytest.approx(0.658, abs=1e-9)
    c = log.series["foot_contact"]
    c[550:565, 1] = False  # a 15 ms flicker of the flag: the same stance
    assert fall_signs(log, 0.0).onset_s["sole_turn"] == pytest.approx(0.658, abs=1e-9)
    c[550:600, 1] = False  # a 50 ms lift: a new stance from 0.6 s, measured from its first
    assert fall_signs(log, 0.0).onset_s["sole_turn"] == pytest.approx(0.759, abs=1e-9)  # finite
    # sample (0.601 s), 0.3 rad 158 ticks later

    log = _log()
    left, c = log.series["foot_rpy"][:, 0, 2], log.series["foot_contact"]
    left[100:400], c[100:400, 0] = np.linspace(0.0, 1.5, 300), False  # a swing foot turns
    left[400:] = 1.6  # ... and lands turned
    assert fall_signs(log, 0.0).onset_s["sole_turn"] is None
    del log.series["foot_rpy"]
    assert fall_signs(log, 0.0).onset_s["sole_turn"] is None


def test_bad_torque_limits_are_refused_whatever_the_log_holds():
    """The limits were checked only when compared with torques: a run that fell before the
    push, one that ended before it, or a log without its torques took NaN, -inf, 0 or a
    wrong count of limits. They are refused up front; inf (an unlimited motor) is taken."""
    fell_before = _log(fell_at_s=0.1)
    no_torques = _log()
    del no_torques.series["torques"]
    for log, after_s in ((fell_before, 0.2), (_log(), 5.0), (no_torques, 0.2)):
        for limits in ([100.0, np.nan, 1.0], [100.0, -np.inf, 1.0], [100.0, 0.0, 1.0],
                       [-1.0, 50.0, 1.0]):
            with pytest.raises(ConfigError, match=r"torque_limits_Nm must be > 0 \(inf: "
                                                  r"unlimited\), got"):
                fall_signs(log, after_s, limits)
        with pytest.raises(ConfigError, match=r"one limit per joint of the log's joint_names "
                                              r"\(3\), got shape \(2,\)"):
            fall_signs(log, after_s, [100.0, 50.0])
        with pytest.raises(ConfigError, match="torque_limits_Nm must be the motors' limits"):
            fall_signs(log, after_s, "abc")
        with warnings.catch_warnings():  # the log that ended before the push: warned of
            warnings.simplefilter("ignore")
            onset = fall_signs(log, after_s, [np.inf, np.inf, 1.0]).onset_s
        assert onset["torque_saturation"] is None


def test_a_hand_on_a_support_is_no_flight():
    """Both feet up for 100 ticks while a hand holds a table: no flight; the hand letting go
    for the last 40 of them: a flight from then."""
    log = _log()
    log.groups = ["left_foot", "right_foot", "left_hand"]
    flags = np.ones((1000, 3), dtype=bool)
    flags[300:400, :2] = False
    log.series["foot_contact"] = flags
    log.series["foot_position"] = np.concatenate(
        [log.series["foot_position"], np.zeros((1000, 1, 3))], axis=1)
    assert fall_signs(log, 0.0).onset_s["flight"] is None
    flags[360:400, 2] = False
    assert fall_signs(log, 0.0).onset_s["flight"] == pytest.approx(0.36, abs=1e-9)


def test_fall_signs_take_a_log():
    """A path or None for the log raised AttributeError ('str' object has no attribute
    'series'); it is a ConfigError naming SimulationLog.load, as compute_metrics's."""
    for bad in ("runs/walk/log.npz", None, {}):
        with pytest.raises(ConfigError, match="fall_signs takes a SimulationLog .*load"):
            fall_signs(bad, 0.0)


def test_the_summary_takes_one_sign_and_one_verdict_per_run():
    """``summarize_fall_signs([None], [])`` raised zip's bare ValueError."""
    with pytest.raises(ConfigError, match="1 signs and 0 fell"):
        summarize_fall_signs([None], [])


def test_a_push_after_the_logs_end_is_warned_of_unless_a_fall_ended_it():
    """fall_signs(log, after_s=10) on a 1 s log answered an empty window silently: now
    warned of; a log a fall cut short before the push answers no sign without a warning (a
    push study's run that fell before its push)."""
    with pytest.warns(UserWarning, match=r"after_s = 10 s is after the log's end \(0.999 s\)"):
        assert fall_signs(_log(), 10.0, LIMITS).onset_s == dict.fromkeys(SIGNS)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        signs = fall_signs(_log(fell_at_s=0.5), 10.0, LIMITS)
    assert signs.onset_s == dict.fromkeys(SIGNS)
