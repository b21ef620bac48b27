"""Faults between plant and controller: each one against an independent expectation, and
the closed loop at the latency the controller is told."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from qpforce import ConfigError, ControllerConfig, Faults, compute_metrics, solvers
from qpforce.control.state import RobotState
from qpforce.scenarios import make_scenario
from qpforce.sim.faults import FaultInjector
from qpforce.sim.loop import simulate


def _state(k: int, nq: int = 10, nv: int = 9) -> RobotState:
    q = np.zeros(nq)
    q[6] = 1.0  # identity quaternion (x, y, z, w)
    q[7:] = k
    return RobotState(q, np.full(nv, float(k)), k * 1e-3, {"left_foot": True, "right_foot": False})


def test_latency_hands_the_controller_the_state_of_n_ticks_ago():
    inj = FaultInjector(Faults(latency_ticks=3), n_joints=3, dt_s=1e-3)
    seen = [inj.sense(_state(k)) for k in range(10)]
    assert [s.time_s for s in seen] == pytest.approx([0, 0, 0, 0, 1e-3, 2e-3, 3e-3, 4e-3, 5e-3,
                                                      6e-3])
    assert np.all(seen[-1].v == 6.0) and np.all(seen[-1].q[7:] == 6.0)


def test_sensor_noise_has_the_asked_spread_and_is_seeded():
    f = Faults(joint_position_noise_rad=0.01, joint_velocity_noise_radps=0.1,
               base_attitude_noise_rad=0.02, seed=7)
    draws = []
    for _ in range(2):
        inj = FaultInjector(f, n_joints=3, dt_s=1e-3)
        draws.append(np.array([inj.sense(_state(0)).q for _k in range(4000)]))
    assert np.array_equal(draws[0], draws[1])  # the same seed, the same run
    joints = draws[0][:, 7:]
    assert np.std(joints) == pytest.approx(0.01, rel=0.05)
    # the attitude error: angle of the measured quaternion, Rayleigh-like with 3 axes of 0.02
    w = np.abs(draws[0][:, 6])
    angles = 2 * np.arccos(np.clip(w, -1, 1))
    assert np.sqrt(np.mean(angles**2)) == pytest.approx(0.02 * math.sqrt(3), rel=0.05)
    assert np.allclose(np.linalg.norm(draws[0][:, 3:7], axis=1), 1.0)


def test_the_actuator_lag_is_first_order():
    f, dt = Faults(actuator_bandwidth_hz=20.0), 1e-3
    inj = FaultInjector(f, n_joints=2, dt_s=dt)
    inj.actuate(np.zeros(2))
    out = [inj.actuate(np.array([10.0, -4.0]))[0] for _ in range(100)]
    t = dt * np.arange(1, 101)
    assert np.allclose(out, 10.0 * (1 - np.exp(-2 * np.pi * 20.0 * t)), rtol=1e-9)


def test_contact_flag_faults_flip_at_their_rates():
    inj = FaultInjector(Faults(contact_dropout_probability=0.2, false_contact_probability=0.05,
                               seed=3), n_joints=1, dt_s=1e-3)
    flags = [inj.sense(_state(0)).contact_flags for _ in range(5000)]
    assert np.mean([not f["left_foot"] for f in flags]) == pytest.approx(0.2, abs=0.02)
    assert np.mean([f["right_foot"] for f in flags]) == pytest.approx(0.05, abs=0.01)
    assert inj.counters()["contact_dropouts"] == sum(not f["left_foot"] for f in flags)


@settings(max_examples=40, deadline=None)
@given(name=st.sampled_from(["latency_ticks", "joint_position_noise_rad", "torque_noise_Nm",
                             "actuator_bandwidth_hz", "contact_dropout_probability"]),
       value=st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(-5, 5),
                       st.booleans(), st.text(max_size=3)))
def test_bad_fault_settings_are_typed_errors(name, value):
    try:
        f = Faults(**{name: value})
    except ConfigError as exc:
        assert name in str(exc)
        return
    v = getattr(f, name)  # what was accepted is a usable setting
    assert v is None or (math.isfinite(v) and v >= 0)


def test_unknown_fault_names_list_the_valid_ones():
    with pytest.raises(ConfigError, match="latency_ticks"):
        Faults.from_settings({"latency": 5})


@pytest.mark.parametrize("settings", [["latency_ticks"], "latency_ticks=5", None])
def test_fault_settings_that_are_not_a_dict_are_refused(settings):
    """A list or a string of settings was Python's "argument after ** must be a mapping"."""
    with pytest.raises(ConfigError, match="Faults.from_settings takes a dict of fault "
                                          "settings, e.g. {'latency_ticks': 5}"):
        Faults.from_settings(settings)


def test_the_log_keeps_the_true_state_under_sensor_noise(model1):
    """With 10 mrad encoder noise the controller's CoM jumps by millimetres every tick; the
    log's CoM is the plant's, which moves smoothly."""
    log = simulate(model1, make_scenario("squat"), solvers.make("pinv"), 0.3,
                   faults=Faults(joint_position_noise_rad=0.01, seed=2))
    step = np.abs(np.diff(log["com"], axis=0)).max()
    assert step < 2e-4  # 0.2 mm per ms: the squat's own motion
    assert not log.fell and log.faults["joint_position_noise_rad"] == 0.01


def test_five_ms_latency_needs_the_controller_to_know_it(model1):
    """The squat at 5 ms latency: with the base PD limited for the latency it holds, tracking
    as without latency; with the full base damping it falls (the delayed rate feedback on the
    pelvis's inertia)."""
    faults = Faults(latency_ticks=5)
    told = simulate(model1, make_scenario("squat"), solvers.make("pinv"), 4.0, faults=faults,
                    base_config=ControllerConfig(latency_s=0.005))
    m = compute_metrics(told)
    assert not m["fell"] and max(m["com_rms_m"].values()) < 0.015
    untold = simulate(model1, make_scenario("squat"), solvers.make("pinv"), 4.0, faults=faults)
    assert untold.fell


def test_latency_setting_is_checked():
    with pytest.raises(ConfigError, match="latency_s"):
        from qpforce import BalanceController, robots

        BalanceController(robots.load("model1"), solvers.make("pinv"),
                          ControllerConfig(latency_s=-1.0))


def test_a_latency_no_shorter_than_the_run_is_refused(model1):
    """Told a 10 s latency, a 0.05 s squat ran (its base PD limited to next to nothing)
    although no torque could act within the run: a latency at or beyond the run is refused,
    as the CLI's --controller-latency-s (one check, the same message); a shorter one runs."""
    squat, pinv = make_scenario("squat"), solvers.make("pinv")
    for latency in (10.0, 0.05):
        with pytest.raises(ConfigError, match=r"ControllerConfig.latency_s = .* s must be "
                                              r"shorter than the run \(0.05 s\)"):
            simulate(model1, squat, pinv, 0.05, base_config=ControllerConfig(latency_s=latency))
    log = simulate(model1, squat, pinv, 0.05, base_config=ControllerConfig(latency_s=0.049))
    assert log.controller_config["latency_s"] == 0.049


@pytest.mark.parametrize("scenario", ["squat", "table-lean"])
def test_contact_dropout_on_a_controller_that_reads_no_flags_is_warned_and_changes_nothing(
        scenario):
    """``qpforce run squat --fault contact_dropout_probability=1`` ran the fault-free run
    without naming why; the warning names the scenario, and the run is the fault-free one
    (to rounding)."""
    from qpforce import robots

    robot = robots.load("model2" if scenario == "table-lean" else "model1")
    with pytest.warns(UserWarning, match=f"the controller of scenario '{scenario}' does not "
                                         f"read the contact flags"):
        faulty = simulate(robot, make_scenario(scenario), solvers.make("pinv"), 0.05,
                          faults=Faults(contact_dropout_probability=1.0))
    nominal = simulate(robot, make_scenario(scenario), solvers.make("pinv"), 0.05)
    assert faulty.counters["contact_dropouts"] > 0
    np.testing.assert_allclose(faulty["torques"], nominal["torques"], rtol=0, atol=1e-9)
    np.testing.assert_allclose(faulty["com"], nominal["com"], rtol=0, atol=1e-12)


def test_a_latency_the_controller_is_not_told_is_warned_of(model1):
    """simulate(faults=Faults(latency_ticks=5)) left the controller untold (qpforce run and
    the robustness sweep tell it), and a run that falls that way gave no hint; the untold
    latency is warned of, a told one is not."""
    import warnings

    from qpforce import ControllerConfig, simulate, solvers
    from qpforce.scenarios import make_scenario
    from qpforce.sim.faults import Faults

    faults = Faults(latency_ticks=3)
    with pytest.warns(UserWarning, match=r"latency_ticks=3 delays the torques by 0.003 s, but "
                                         r"the controller is not told .*latency_s=0.003\)"):
        simulate(model1, make_scenario("squat"), solvers.make("pinv"), 0.05, faults=faults)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        simulate(model1, make_scenario("squat"), solvers.make("pinv"), 0.05, faults=faults,
                 base_config=ControllerConfig(latency_s=0.003))
    assert not [w for w in caught if "not told" in str(w.message)]
