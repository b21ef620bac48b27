"""Multi-contact: Model II leaning with both hands on a table (feet + hands, alpha = 16)."""

import numpy as np
import pytest

from qpforce import ConfigError, ControllerConfig, robots, simulate, solvers
from qpforce.analysis.metrics import compute_metrics
from qpforce.scenarios import make_scenario


@pytest.fixture(scope="module")
def model2():
    return robots.load("model2")


def _hand_share(log, after_s):
    sel = log["t"] >= after_s
    fz = log["forces_measured"][sel, :, 2]
    hands = [i for i, g in enumerate(log.groups) if "hand" in g]
    return fz[:, hands].sum(axis=1) / fz.sum(axis=1)


@pytest.mark.parametrize("distributor, mu", [
    ("pinv", None), ("qp-pyramid/daqp", 0.3),
    # the exact cone in a closed loop is covered by the slippery push squat
    # (tests/scenarios/test_closed_loop_qp.py) and per problem by tests/solvers
    pytest.param("socp-cone", 0.3, marks=pytest.mark.slow)])
def test_hands_carry_a_share_of_the_weight_inside_their_cones(model2, distributor, mu):
    duration = 5.0 if distributor == "socp-cone" else 8.0  # the SOCP runs at ~0.4 x real time
    config = ControllerConfig(mu=mu if mu is not None else 1.0)  # what the controller assumes
    log = simulate(model2, make_scenario("table-lean"), solvers.make(distributor), duration,
                   base_config=config, mu=mu)
    m = compute_metrics(log)
    assert not m["fell"]
    assert m["com_rms_m"]["x"] <= 0.015 and m["com_rms_m"]["z"] <= 0.01, m["com_rms_m"]
    share = _hand_share(log, 2.5)  # measured (MuJoCo) forces, after the lean
    assert share.min() >= 0.18 and share.mean() >= 0.2, (share.min(), share.mean())
    # the hands rest on the table: their contact flags hold and they do not slide
    hands = [i for i, g in enumerate(log.groups) if "hand" in g]
    assert log["foot_contact"][2500:, hands].mean() > 0.99
    travel = np.abs(log["foot_position"][-1, hands, :2] - log["foot_position"][2500, hands, :2])
    assert travel.max() < 0.005
    if distributor != "pinv":
        # every commanded force inside the true cone (mu 0.3) and no pulling, at every tick
        assert m["friction_violations"] == 0 and m["min_normal_force_N"] >= -1e-6
        assert m["foot_slip_m"] < 0.01


def test_pinv_generalised_closed_form_is_used_on_the_table(model2):
    from qpforce import BalanceController, RobotState

    scenario = make_scenario("table-lean")
    q, v = scenario.initial_state(model2)
    controller = BalanceController(model2, solvers.make("pinv"))
    controller.compute(RobotState(q, v, 3.0, {}), scenario.reference(3.0))
    out = controller.output
    assert len(out.active_sites) == 16
    f = out.forces_in_world
    # the closed form's forces are parallel (one friction ratio) and sum to the desired force
    np.testing.assert_allclose(f.sum(axis=0), out.force_desired_in_world, atol=1e-6)
    np.testing.assert_allclose(np.cross(f, out.force_desired_in_world), 0.0, atol=1e-6)


def test_table_lean_needs_hands(model1):
    with pytest.raises(ConfigError, match="model2"):
        make_scenario("table-lean").initial_state(model1)


@pytest.mark.parametrize("settings, message", [
    ({"table_margin_m": -0.5}, "table_margin_m must be in"),
    ({"table_margin_m": 1.0}, "table_margin_m must be in"),
    ({"lean_m": 2.0}, "beyond the support"), ({"lean_m": -0.3}, "beyond the support")])
def test_a_table_off_the_hands_or_into_the_legs_and_a_lean_off_the_support_are_refused(
        model2, settings, message):
    """Model II's hands rest with their rear corners at x = 0.355 m, its toes at 0.10 m: a
    negative margin leaves the hands off the table (no hand contact in the run), a margin
    beyond 0.255 m puts the 0.5 m table box through the legs, and a lean past the hands or
    behind the heels takes the CoM off the support; the defaults stand."""
    with pytest.raises(ConfigError, match=message):
        make_scenario("table-lean", **settings).initial_state(model2)
    make_scenario("table-lean", table_margin_m=0.0, lean_m=0.2).initial_state(model2)


@pytest.mark.parametrize("settings, message", [
    ({"start_s": -1.0}, r"start_s must be >= 0"),
    ({"start_s": 0.1}, r"start_s must be >= 0.2 s"),
    ({"ramp_s": -1.0}, r"ramp_s must be >= 0"),
])
def test_a_sway_that_starts_before_the_lean_or_ramps_in_negative_time_is_refused(
        model2, settings, message):
    """``start_s`` before the lean's 0.2 s (the 10 cm lean was a step, and a negative one
    started the sway before the run: the reference 3 cm off the initial CoM at t = 0) and a
    negative ``ramp_s`` were accepted; 0.2 s (a lean at once) and ramp_s 0 still are."""
    with pytest.raises(ConfigError, match=message):
        make_scenario("table-lean", **settings)
    make_scenario("table-lean", start_s=0.2, ramp_s=0.0).initial_state(model2)


def test_a_sway_at_zero_frequency_with_an_amplitude_is_refused(model2):
    """At 0 Hz the sway's sine stayed at 0: the 3 cm sway ran as a still lean."""
    with pytest.raises(ConfigError, match="sway_frequency_hz must be > 0 .* sway_amplitude_m "
                                          "would change nothing"):
        make_scenario("table-lean", sway_frequency_hz=0)
    make_scenario("table-lean", sway_frequency_hz=0, sway_amplitude_m=0).initial_state(model2)


@pytest.mark.parametrize("settings, message", [
    ({"hand_forward_m": 0.05}, r"hand_forward_m 0.05 m puts the hands' rear corners at x = "
                               r"0.045 m, not in front of the toes .* give hand_forward_m > "
                               r"0.105 m"),
    ({"hand_forward_m": 0.12}, r"got 0.06 \(its default; or give hand_forward_m > 0.165 m\)"),
])
def test_hands_too_close_to_the_feet_name_the_setting_to_change(model2, settings, message):
    """Hands behind the toes were refused as "table_margin_m must be in [0, -0.055)", an
    empty range of a setting not given; the message names hand_forward_m and its bound."""
    with pytest.raises(ConfigError, match=message):
        make_scenario("table-lean", **settings).initial_state(model2)
    make_scenario("table-lean", hand_forward_m=0.17).initial_state(model2)
