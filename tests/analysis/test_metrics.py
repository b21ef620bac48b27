"""Metrics that say when the robot was off the ground."""

import numpy as np
import pytest

from qpforce import compute_metrics, robots, solvers
from qpforce.cli import _summary
from qpforce.scenarios import make_scenario
from qpforce.sim.loop import simulate
from qpforce.sim.plant import Push


def test_a_launched_robot_shows_in_the_feet_loaded_fraction_and_the_summary():
    """A 3000 N upward push on the pelvis for 0.3 s throws Model I off the ground: the feet
    carry no load for most of the run, which the summary line says beside the ZMP's share."""
    model = robots.load("model1")
    standing = compute_metrics(simulate(model, make_scenario("squat"), solvers.make("pinv"),
                                        0.6))
    assert standing["feet_loaded_fraction"] == 1.0
    launched = compute_metrics(simulate(model, make_scenario("squat"), solvers.make("pinv"),
                                        1.0, pushes=[Push(0.1, (0.0, 0.0, 3000.0), 0.3)]))
    assert launched["feet_loaded_fraction"] < 0.5
    assert "of ticks with the feet on the ground" in _summary("squat", "pinv", launched)
    assert "feet on the ground" not in _summary("squat", "pinv", standing)


def test_a_short_walk_lists_only_the_pushes_it_ran():
    """The driven walk's sequence starts at 5 s: a 3 s run lists its start push only and has
    no heading recovery to report; a push within the run is listed and judged."""
    model = robots.load("model1")
    short = compute_metrics(simulate(model, make_scenario("driven-walk"), solvers.make("pinv"),
                                     3.0))
    assert [p["start_s"] for p in short["pushes"]] == [0.2]
    assert short["heading_recovery_s"] == []
    line = _summary("driven-walk", "pinv", short)  # no x, y reference: not "tracked"
    assert "CoM RMS x/y/z" not in line and f"{short['steps']} steps  mean speed" in line
    assert short["leg_crossing_m"] == 0.0 and "crossed" not in line  # an unpushed start
    pushed = compute_metrics(simulate(model, make_scenario("driven-walk"), solvers.make("pinv"),
                                      3.0, pushes=[Push(1.5, (0.0, 200.0, 0.0), 0.1)]))
    assert [p["start_s"] for p in pushed["pushes"]] == [0.2, 1.5]
    assert len(pushed["heading_recovery_s"]) == 1


def test_load_share_skips_ticks_whose_normals_cancel():
    """Two feet carrying 400 and 300 N: shares 4/7 and 3/7. With the left foot's normal given
    the wrong way round (down), its projected force is -400 N and the total 100 N: those
    ticks are no load sharing to report (before, the shares divided by a near-zero total)."""
    import numpy as np

    from qpforce.analysis.metrics import load_share
    from qpforce.sim.loop import SimulationLog

    n = 50
    forces = np.zeros((n, 2, 3))
    forces[:, 0, 2], forces[:, 1, 2] = 400.0, 300.0
    log = SimulationLog("s", "d", "r", ["left_foot", "right_foot"], [], 1e-3,
                        series={"t": np.arange(n) * 1e-3, "forces_measured": forces},
                        group_site_start={"left_foot": 0, "right_foot": 4})
    share = load_share(log)
    assert share["left_foot"]["mean"] == pytest.approx(4 / 7)
    assert share["right_foot"]["max"] == pytest.approx(3 / 7)
    normals = np.zeros((n, 8, 3))
    normals[..., 2] = 1.0
    normals[:, :4, 2] = -1.0
    log.series["site_normals"] = normals
    assert load_share(log) == {}


def test_friction_violations_count_against_the_patch_under_a_foot():
    """Forces at 0.1 of their normal everywhere: inside mu = 1, outside a 0.05 friction
    patch. The left foot stands on the patch for the first 20 of 50 ticks: those 20 count;
    a group above the patch, off the floor (a hand on a table), keeps the floor's mu."""
    import numpy as np

    from qpforce.analysis.metrics import friction_violation_ticks, ground_mu
    from qpforce.sim.loop import SimulationLog

    n = 50
    forces = np.zeros((n, 8, 3))
    forces[..., 2], forces[..., 0] = 100.0, 10.0
    feet = np.zeros((n, 2, 3))
    feet[:20, 0, 0] = 0.7
    feet[:, 1] = (0.7, 0.0, 0.7)  # the other group over the patch but 0.7 m up: a hand
    log = SimulationLog("s", "d", "r", ["left_foot", "right_foot"], [], 1e-3,
                        series={"t": np.arange(n) * 1e-3, "site_forces_commanded": forces,
                                "foot_position": feet},
                        group_site_start={"left_foot": 0, "right_foot": 4}, plant_mu=1.0,
                        plant_variation={"friction_patch_mu": 0.05,
                                         "friction_patch_x_m": (0.5, 1.0)})
    mu = ground_mu(log)
    assert np.all(mu[:20, :4] == 0.05) and np.all(mu[20:, :4] == 1.0) and np.all(mu[:, 4:] == 1)
    assert friction_violation_ticks(forces, mu) == 20
    assert friction_violation_ticks(forces, 1.0) == 0


def _two_feet_log(left_xy, right_xy, yaw_rad, dt_s=1e-3):
    import numpy as np

    from qpforce.sim.loop import SimulationLog

    n = len(yaw_rad)
    feet = np.zeros((n, 2, 3))
    feet[:, 0, :2], feet[:, 1, :2] = left_xy, right_xy
    rpy = np.zeros((n, 3))
    rpy[:, 2] = yaw_rad
    return SimulationLog("s", "d", "r", ["left_foot", "right_foot"], [], dt_s,
                         series={"t": np.arange(n) * dt_s, "foot_position": feet,
                                 "base_rpy": rpy},
                         group_site_start={"left_foot": 0, "right_foot": 4})


def test_leg_crossing_is_the_feet_order_across_the_pelvis_in_any_heading():
    """Feet 0.11 m apart, then the left foot 0.2 m to the right of the right one for 30 of
    100 ticks: crossed by 0.2 m for 30 ms. It is measured across the pelvis, so the same
    scene turned by any yaw (feet and pelvis together) gives the same figures, and a pelvis
    turned by pi over the same footprints swaps the order."""
    import numpy as np

    from qpforce.analysis.metrics import leg_crossing

    n = 100
    left = np.tile([0.0, 0.055], (n, 1))
    right = np.tile([0.0, -0.055], (n, 1))
    left[40:70] = [0.1, -0.255]  # 0.2 m to the right of the right foot (0.1 m ahead of it)
    straight = leg_crossing(_two_feet_log(left, right, np.zeros(n)))
    assert straight["leg_crossing_m"] == pytest.approx(0.2)
    assert straight["legs_crossed_s"] == pytest.approx(0.030)
    for yaw in (0.7, -2.0, 3.0):
        c, s = np.cos(yaw), np.sin(yaw)
        turn = np.array([[c, -s], [s, c]])
        turned = leg_crossing(_two_feet_log(left @ turn.T, right @ turn.T, np.full(n, yaw)))
        assert turned["leg_crossing_m"] == pytest.approx(0.2)
        assert turned["legs_crossed_s"] == pytest.approx(0.030)
    assert leg_crossing(_two_feet_log(left, right, np.zeros(n)), after_s=0.070) == {
        "leg_crossing_m": 0.0, "legs_crossed_s": 0.0}  # the crossing ended before
    fallen = _two_feet_log(left, right, np.zeros(n))
    fallen.fell, fallen.fall_time_s = True, 0.050  # what follows a fall is not counted
    assert leg_crossing(fallen)["legs_crossed_s"] == pytest.approx(0.010)
    backwards = leg_crossing(_two_feet_log(left, right, np.full(n, np.pi)))
    assert backwards["leg_crossing_m"] == pytest.approx(0.11)  # the 70 uncrossed ticks
    assert backwards["legs_crossed_s"] == pytest.approx(0.070)
    # a foot 0.4 m ahead and 0.05 m to the right of the other is a long step, not side by
    # side: the legs pass each other fore and aft
    left[40:70] = [0.4, -0.105]
    assert leg_crossing(_two_feet_log(left, right, np.zeros(n))) == {
        "leg_crossing_m": 0.0, "legs_crossed_s": 0.0}


def test_leg_crossing_needs_both_feet():
    import numpy as np

    from qpforce.analysis.metrics import leg_crossing
    from qpforce.sim.loop import SimulationLog

    log = SimulationLog("s", "d", "r", ["left_foot", "left_hand"], [], 1e-3,
                        series={"t": np.arange(3) * 1e-3}, group_site_start={})
    assert leg_crossing(log) is None
    both = SimulationLog("s", "d", "r", ["left_foot", "right_foot"], [], 1e-3, series={})
    assert leg_crossing(both) is None  # no series to measure


def test_the_mean_speed_of_a_run_that_fell_is_the_walk_before_the_fall():
    """1 m/s for 5.5 s, then 3 m/s backward while falling for the 0.5 s the run goes on:
    the mean speed was over the last 3 s (0.33 m/s, the fall's half second in it); it is
    over the 3 s before the fall, 1 m/s. Unfallen, the same log keeps its last 3 s."""
    from qpforce.analysis.metrics import walking_metrics
    from qpforce.sim.loop import SimulationLog

    n, dt = 6000, 1e-3
    t = np.arange(n) * dt
    velocity = np.zeros((n, 3))
    velocity[:, 0] = 1.0
    velocity[t >= 5.5, 0] = -3.0
    log = SimulationLog("s", "d", "r", ["left_foot", "right_foot"], [], dt,
                        series={"t": t, "com_velocity": velocity, "base_rpy": np.zeros((n, 3))})
    assert walking_metrics(log)["mean_speed_mps"] == pytest.approx(1.0 - 4.0 * 0.5 / 3.0,
                                                                   abs=2e-3)
    log.fell, log.fall_time_s = True, 5.5
    assert walking_metrics(log)["mean_speed_mps"] == 1.0
    log.fall_time_s = 1.0  # a fall within the first 3 s: the walk until it
    assert walking_metrics(log)["mean_speed_mps"] == 1.0
    log.fall_time_s = 0.0
    assert walking_metrics(log)["mean_speed_mps"] is None
    line = {"com_rms_m": {"x": 0.0, "y": 0.0, "z": 0.0}, "zmp_inside_fraction": 1.0,
            "torso_rms_rad": 0.0, "tick_time_us": {"median": 1.0}, "real_time_factor": 1.0,
            "steps": 12, "mean_speed_mps": 1.0, "fell": True, "fall_time_s": 5.5}
    assert "mean speed 1.00 m/s (last 3 s before the fall)" in _summary("w", "d", line)
    assert "(last 3 s)" in _summary("w", "d", {**line, "fell": False})


def test_the_summary_names_the_mean_speeds_window_of_a_short_walk():
    """A 2 s walk's summary said "mean speed ... (last 3 s)": the window is the run's 2 s (or
    the time before its fall); from 3 s on the text is as it was."""
    from qpforce.analysis.metrics import speed_window

    line = {"com_rms_m": {"x": 0.0, "y": 0.0, "z": 0.0}, "zmp_inside_fraction": 1.0,
            "torso_rms_rad": 0.0, "tick_time_us": {"median": 1.0}, "real_time_factor": 1.0,
            "steps": 4, "mean_speed_mps": 0.5, "fell": False, "fall_time_s": None}
    for duration, fell_at, said in ((2.0, None, "last 2 s"),
                                    (1.9999999999999998, None, "last 2 s"),
                                    (0.3, None, "last 0.3 s"),
                                    (3.0, None, "last 3 s"),
                                    (10.0, None, "last 3 s"),
                                    (4.0, 1.5, "last 1.5 s before the fall"),
                                    (10.0, 5.5, "last 3 s before the fall")):
        metrics = {**line, "duration_s": duration, "fell": fell_at is not None,
                   "fall_time_s": fell_at}
        assert speed_window(metrics) == said
        assert f"mean speed 0.50 m/s ({said})  torso RMS" in _summary("w", "d", metrics)
    assert speed_window({}) == "last 3 s"  # a row without a duration: the full window


def test_compute_metrics_takes_a_log():
    from qpforce import ConfigError

    for bad in ("runs/squat", None, {}, 42):
        with pytest.raises(ConfigError, match="takes a SimulationLog .*SimulationLog.load"):
            compute_metrics(bad)


@pytest.mark.parametrize("name", ["walking_metrics", "load_share"])
def test_the_public_metrics_refuse_what_is_no_log_and_a_log_without_ticks(name):
    """walking_metrics raised IndexError and load_share numpy's "zero-size array to
    reduction" on a log of no ticks (a run that ended before its first); a dict for a log
    raised AttributeError or TypeError."""
    from qpforce import ConfigError
    from qpforce.analysis import metrics
    from qpforce.sim.loop import SimulationLog

    series = {"t": np.zeros(0), "com_velocity": np.zeros((0, 3)), "base_rpy": np.zeros((0, 3)),
              "forces_measured": np.zeros((0, 2, 3))}
    empty = SimulationLog("s", "d", "r", ["left_foot", "right_foot"], [], 1e-3, series=series)
    with pytest.raises(ConfigError, match=f"{name}: the log has no ticks"):
        getattr(metrics, name)(empty)
    with pytest.raises(ConfigError, match=f"{name} takes a SimulationLog"):
        getattr(metrics, name)({"t": np.zeros(3)})


def test_the_contact_force_error_is_per_group_whatever_their_number():
    """contact_force_rms_N is the RMS over ticks and groups of each group's error norm,
    computed here from the log's arrays: the table-lean's four groups and a squat's two give
    the same kind of figure (stacked, the groups' errors grew by sqrt(4) and sqrt(2))."""
    for robot, scenario, groups in (("model2", "table-lean", 4), ("model1", "squat", 2)):
        log = simulate(robots.load(robot), make_scenario(scenario), solvers.make("pinv"), 0.3)
        error = log["forces_measured"] - log["forces_commanded"]
        per_group = np.sqrt(np.mean(np.sum(error ** 2, axis=2)))
        assert error.shape[1] == groups
        assert compute_metrics(log)["contact_force_rms_N"] == pytest.approx(per_group,
                                                                            rel=1e-12)


def test_friction_violations_refuse_a_negative_or_nan_mu():
    """A negative mu counted every loaded tick as outside its cone."""
    from qpforce.analysis.metrics import friction_violation_ticks
    from qpforce.errors import ConfigError

    forces = np.tile([0.0, 0.0, 100.0], (5, 4, 1))
    assert friction_violation_ticks(forces, 0.5) == 0
    assert friction_violation_ticks(forces, np.inf) == 0  # no bound: the paper's ground
    for mu in (-1.0, float("nan"), np.full((5, 4), -0.1)):
        with pytest.raises(ConfigError, match="mu must be a number >= 0"):
            friction_violation_ticks(forces, mu)


def test_the_smallest_zmp_margin_is_of_the_ticks_with_a_measured_zmp(model1):
    """Ticks without a measured ZMP (the feet unloaded) hold a margin of 0 in the log; the
    smallest margin is of the other ticks, as zmp_inside_fraction is (it was 0 for any run
    with an unloaded tick, however far inside its ZMP stayed)."""
    import numpy as np

    from qpforce import compute_metrics, simulate, solvers
    from qpforce.scenarios import make_scenario

    log = simulate(model1, make_scenario("squat"), solvers.make("pinv"), 0.02)
    loaded_min = float(log["zmp_margin_m"].min())
    assert loaded_min > 0.03  # the squat's ZMP well inside its soles
    log.series["zmp_measured"][5:8] = np.nan  # as the recorder writes an unloaded tick
    log.series["zmp_margin_m"][5:8] = 0.0
    log.series["zmp_inside"][5:8] = 0.0
    metrics = compute_metrics(log)
    assert metrics["zmp_min_margin_m"] == pytest.approx(
        float(np.delete(log["zmp_margin_m"], range(5, 8)).min()))
    assert metrics["zmp_min_margin_m"] > 0.03 and metrics["zmp_inside_fraction"] == 1.0


def test_the_max_tilt_is_the_pelvis_axis_angle_whatever_branch_the_angles_are_on():
    """Past 90 deg of pitch the roll-pitch-yaw angles flip to a roll of pi: the largest
    |roll| read as pi (a paper-conditions squat without base attitude reported 3.14 rad for
    a pelvis tilted 1.84 rad). The tilt is the angle between the pelvis's z axis and the
    world's, checked against pinocchio's rotation matrix of each tick's angles."""
    import pinocchio as pin

    log = simulate(robots.load("model1"), make_scenario("squat"), solvers.make("pinv"), 0.02)
    n = len(log["t"])
    rpy = np.zeros((n, 3))
    rpy[:, 0] = np.pi  # the flipped branch of a pelvis pitched beyond 90 deg
    rpy[:, 1] = np.linspace(np.pi - 1.0, np.pi - 1.84, n)
    rpy[:, 2] = 0.3
    log.series["base_rpy"] = rpy
    expected = max(np.arccos(pin.rpy.rpyToMatrix(*row)[2, 2]) for row in rpy)
    assert compute_metrics(log)["base_max_tilt_rad"] == pytest.approx(expected, abs=1e-9)
    assert expected == pytest.approx(1.84, abs=1e-9)
    rpy[:, :2] = [[0.1, -0.2]]  # on the usual branch: the combined tilt, above either angle
    assert compute_metrics(log)["base_max_tilt_rad"] == pytest.approx(
        np.arccos(np.cos(0.1) * np.cos(0.2)), abs=1e-12)


def test_a_loaded_support_off_the_ground_is_timed_in_stretches_of_20_ms():
    """A foot flung by pulling corner forces while the reach reported no fall (Unitree
    H1_2 with pinv) showed only in min_normal_force_N; support_lost_s times a group loaded
    (>= 5 % of the median total commanded normal force) and out of contact, in stretches of
    20 ms or more, summed over the groups."""
    from qpforce.analysis.metrics import support_lost_s

    n, dt = 1000, 1e-3
    forces = np.zeros((n, 2, 3))
    forces[:, :, 2] = 350.0  # 700 N shared
    contact = np.ones((n, 2), dtype=bool)
    assert support_lost_s(forces, contact, dt) == 0.0
    contact[100:119, 0] = False  # 19 ms: a touchdown's few ticks, not counted
    assert support_lost_s(forces, contact, dt) == 0.0
    contact[500:530, 0] = False  # 30 ms loaded and off the ground
    contact[600:625, 1] = False  # 25 ms, the other foot
    assert support_lost_s(forces, contact, dt) == pytest.approx(0.055)
    forces[500:530, 0, 2] = 30.0  # unloaded there (under 5 % of 700 N): a swing, not a loss
    assert support_lost_s(forces, contact, dt) == pytest.approx(0.025)
    assert support_lost_s(forces[:0], contact[:0], dt) == 0.0
