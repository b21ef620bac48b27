"""Reaching on one leg (Sec. V-B, Figs. 9-10): floating-point control, single support,
support transitions without torque spikes."""

import numpy as np
import pytest

from qpforce import simulate, solvers
from qpforce.analysis.metrics import compute_metrics
from qpforce.scenarios import make_scenario


@pytest.fixture(scope="module")
def reach_log(model1):
    return simulate(model1, make_scenario("reach"), solvers.make("pinv"), 15.0)


def test_reach_tracks_and_balances(reach_log):
    m = compute_metrics(reach_log)
    assert not m["fell"]
    for axis in "xyz":
        assert m["swing_rms_m"][axis] <= 0.01, m["swing_rms_m"]
    assert m["com_rms_m"]["x"] <= 0.02 and m["com_rms_m"]["y"] <= 0.02
    assert m["foot_slip_m"] <= 0.005
    assert m["zmp_inside_fraction"] == 1.0 and m["solver_failures"] == 0
    # the swing foot really moved: 20 cm in x, 10 cm in y, off the ground
    ref = reach_log["floating_reference"][:, 1]
    sel = np.isfinite(ref[:, 0])
    assert np.ptp(ref[sel, 0]) > 0.19 and np.ptp(ref[sel, 1]) > 0.09
    assert np.nanmin(reach_log["floating_position"][-5000:, 1, 2]) > 0.02
    # single support: all the weight on the stance foot
    assert np.abs(reach_log["forces_measured"][-5000:, 1, 2]).max() < 1.0


def test_lift_off_is_smooth(reach_log):
    """The support switch blends the forces: no torque step, the swing foot unloads over
    the transition time instead of in one tick."""
    t = reach_log["t"]
    tau = reach_log["torques"]
    step = np.abs(np.diff(tau, axis=0)).max(axis=1)
    assert step[100:].max() < 2.0  # N m per tick, everywhere including the switch
    fz = reach_log["forces_commanded"][:, 1, 2]
    scenario = make_scenario("reach")
    k = np.searchsorted(t, scenario.config.shift_start_s + scenario.config.shift_s
                        + scenario.config.hold_s)
    assert fz[k - 1] > 50.0  # loaded just before the switch
    assert np.abs(np.diff(fz[k - 1:k + 250])).max() < 0.1 * fz[k - 1]  # no jump
    assert fz[k + 250] == pytest.approx(0.0, abs=1e-9)  # unloaded after the ramp


def test_reach_with_qp(model1):
    log = simulate(model1, make_scenario("reach"), solvers.make("qp-pyramid/daqp"), 9.0)
    m = compute_metrics(log)
    assert not m["fell"] and m["solver_failures"] == 0
    assert m["swing_rms_m"]["z"] <= 0.01 and m["foot_slip_m"] <= 0.005
    assert m["friction_violations"] == 0


@pytest.mark.parametrize("name", ["model1", "model2", "g1"])
def test_reach_stands_each_robot_at_its_nominal_height(name):
    """The reach starts from the robot's own nominal CoM height (the G1's is 0.65 m, where
    0.80 m cannot be stood), checked by pinocchio's CoM of the initial configuration."""
    import pinocchio as pin

    from qpforce import robots

    robot = robots.load(name)
    q, _ = make_scenario("reach").initial_state(robot)
    data = robot.model.createData()
    com = pin.centerOfMass(robot.model, data, q)
    assert com[2] == pytest.approx(robot.spec.nominal_com_height_m, abs=1e-3)


@pytest.mark.parametrize("settings, match", [
    ({"stance": "bogus"}, "stance must be one of model1's feet"),
    ({"swing": "left_hand"}, "swing must be one of model1's feet"),
    ({"stance": "right_foot", "swing": "right_foot"}, "two different feet"),
])
def test_reach_feet_that_are_not_two_of_the_robots_are_refused(model1, settings, match):
    from qpforce.errors import ConfigError

    with pytest.raises(ConfigError, match=match):
        make_scenario("reach", **settings).initial_state(model1)


@pytest.mark.parametrize("settings, match", [
    ({"amplitude_m": (0.0, 0.0, 0.12)}, "would go 6.0 cm into the floor"),
    ({"amplitude_m": (0.0, 0.0, -0.07)}, "would go 1.0 cm into the floor"),
    ({"lift_height_m": 0.0}, "would go 3.0 cm into the floor"),
    ({"frequency_hz": 0}, "frequency_hz must be > 0"),
])
def test_a_swing_target_into_the_floor_or_without_frequency_is_refused(model1, settings, match):
    """The swing foot's target swung below the floor it was lifted from (6 cm under it with
    a 12 cm vertical amplitude): the sole pressed on the ground half the time, unknown to the
    single-support controller, and the run reported a reach (CoM z RMS 18 mm against 1.2);
    a frequency of 0 raised ZeroDivisionError at the lift-off."""
    from qpforce.errors import ConfigError

    with pytest.raises(ConfigError, match=match):
        make_scenario("reach", **settings).initial_state(model1)
    make_scenario("reach", amplitude_m=(0.0, 0.0, 0.06)).initial_state(model1)  # touches


def test_a_negative_ramp_is_refused():
    """The sinusoids' ramp_s < 0 was taken as 0 (the full amplitude at once)."""
    from qpforce.errors import ConfigError

    with pytest.raises(ConfigError, match="ramp_s must be >= 0"):
        make_scenario("reach", ramp_s=-1.0)


@pytest.mark.parametrize("amplitude_m", [(0.75, 0.0, 0.0), (0.0, 0.36, 0.0), (0.3, 0.2, 0.05)])
def test_a_swing_target_beyond_the_straight_leg_is_refused(model1, amplitude_m):
    """Model I's leg is 0.70 m from the hip pitch axis to the sole: a target 0.75 m ahead of
    the lifted foot, or 0.72 m outward of it (y swings over 0..2 a_y), lies beyond it whatever
    the hip's height, and is refused before the run (the swing leg would stretch to its
    singularity chasing it); the shipped robots' defaults are within reach."""
    from qpforce import robots
    from qpforce.errors import ConfigError

    with pytest.raises(ConfigError, match=r"comes \d\.\d{3} m from the swing hip, beyond "
                                          r"model1's straight leg \(0\.700 m"):
        make_scenario("reach", amplitude_m=amplitude_m).initial_state(model1)
    for name in robots.available():
        make_scenario("reach").initial_state(robots.load(name))


def test_an_inward_swing_through_the_stance_foot_is_refused(model1):
    """amplitude_m's y is the outward reach (1 - cos: 0..2 y outward); a negative y swung the
    right foot's target to y = +0.045 m, 1 cm from the left sole's centre, through it (the
    within-reach check measured the outward box instead)."""
    from qpforce.errors import ConfigError

    with pytest.raises(ConfigError, match=r"amplitude_m's y must be >= 0.*0.1 m toward and "
                                          r"through the stance foot"):
        make_scenario("reach", amplitude_m=(0.1, -0.05, 0.03))
    make_scenario("reach", amplitude_m=(-0.1, 0.0, -0.03)).initial_state(model1)
