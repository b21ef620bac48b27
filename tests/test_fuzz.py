"""Bad input, fuzzed: every public entry point either accepts a value or raises a typed
qpforce error with a message, never a bare Python exception, a crash or NaN forces."""

import json
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from qpforce import (
    ContactProblem,
    ControllerConfig,
    Faults,
    PlantVariation,
    Push,
    QPForceError,
    robots,
    scenarios,
    solvers,
)
from qpforce.control.balance import BalanceController

ANY = st.one_of(st.none(), st.booleans(), st.integers(-10**6, 10**6),
                st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=6),
                st.lists(st.floats(allow_nan=True, allow_infinity=True), max_size=4))
FUZZ = settings(max_examples=60, deadline=None,
                suppress_health_check=[HealthCheck.function_scoped_fixture])


def _accepts_or_explains(make, /, *args, **kwargs):
    """``make`` returns, or raises a QPForceError whose message is a sentence (``make``
    positional-only: a fuzzed keyword may be called "make")."""
    try:
        return make(*args, **kwargs)
    except QPForceError as exc:
        assert len(str(exc)) > 15, f"an error without an explanation: {exc!r}"
        return None


@FUZZ
@given(name=st.sampled_from(scenarios.available()),
       key=st.one_of(st.sampled_from(["squat_amplitude_m", "com_height_m", "duration_s",
                                      "pushes", "speed_mps", "start_s", "push_offset_s",
                                      "swc.placement", "swc.stride_m", "table_height_m"]),
                     st.text(min_size=1, max_size=8)),
       value=ANY)
def test_scenario_settings(name, key, value):
    """A scenario made from any setting either refuses it or stands the robot and gives
    finite references (the loop calls initial_state first)."""
    scenario = _accepts_or_explains(scenarios.make_scenario, name, **{key: value})
    if scenario is None:
        return
    robot = robots.load(scenario.default_robot)
    if _accepts_or_explains(scenario.initial_state, robot) is None:
        return
    ref = _accepts_or_explains(scenario.reference, 1.0)
    if ref is not None:
        assert np.all(np.isfinite(ref.com_position))


@FUZZ
@given(text=st.one_of(st.text(max_size=30),
                      st.builds(lambda t, f, d: f"{t}:{f}:{d}",
                                st.sampled_from(["1", "-1", "nan", "x", "2.5"]),
                                st.sampled_from(["1,2,3", "1,2", "nan,0,0", "a,b,c", "1e9,0,0"]),
                                st.sampled_from(["0.1", "0", "-1", "inf", ""]))))
def test_push_text(text):
    push = _accepts_or_explains(Push.parse, text)
    if push is not None:
        assert push.duration_s > 0 and push.start_s >= 0 and np.all(np.isfinite(push.force_N))


@FUZZ
@given(name=st.sampled_from(["pinv", "qp-unilateral/daqp", "qp-pyramid/proxqp", "socp-cone",
                             "qp-pyramid/daqp"]),
       key=st.one_of(st.sampled_from(["faces", "pyramid", "torque_limits", "moment_scale_m",
                                      "wrench_weight", "nonnegative_region", "max_iter",
                                      "wrench_tolerance", "general_contacts"]),
                     st.text(min_size=1, max_size=8)),
       value=ANY)
def test_distributor_options(name, key, value):
    _accepts_or_explains(solvers.make, name, **{key: value})


@FUZZ
@given(name=st.text(max_size=20))
def test_distributor_and_robot_names(name):
    _accepts_or_explains(solvers.make, name)
    _accepts_or_explains(robots.load, name) if not name.endswith((".toml", ".xml", ".urdf")) \
        else None


def _finite_or_not(size: int):
    """Mostly plausible numbers, sometimes NaN or inf."""
    return st.lists(st.floats(min_value=-2.0, max_value=2.0) | st.floats(-1e4, 1e4)
                    | st.sampled_from([float("nan"), float("inf"), -float("inf"), 0.0]),
                    min_size=size, max_size=size)


@FUZZ
@given(n=st.integers(0, 6), data=st.data(),
       distributor=st.sampled_from(["pinv", "qp-unilateral/daqp", "qp-pyramid/daqp",
                                    "socp-cone"]),
       mu=st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.just(0.6)))
def test_contact_problems(n, data, distributor, mu):
    points = np.array(data.draw(_finite_or_not(3 * n))).reshape(n, 3) if n else np.zeros((0, 3))
    com = data.draw(_finite_or_not(3))
    force = data.draw(_finite_or_not(3))
    problem = _accepts_or_explains(ContactProblem, points, com, force, mu=mu)
    if problem is None:
        return
    result = _accepts_or_explains(solvers.make(distributor).distribute, problem)
    if result is not None:
        assert np.all(np.isfinite(result.forces_in_world)), "a distributor returned NaN"


@FUZZ
@given(key=st.sampled_from([f for f in Faults.__dataclass_fields__]), value=ANY)
def test_fault_settings(key, value):
    _accepts_or_explains(Faults.from_settings, {key: value})


@FUZZ
@given(key=st.sampled_from([f for f in PlantVariation.__dataclass_fields__]), value=ANY)
def test_plant_variations(key, value):
    _accepts_or_explains(PlantVariation.from_settings, {key: value})


@FUZZ
@given(key=st.sampled_from(["min_normal_force_fraction", "zmp_margin_m", "mu",
                            "friction_margin", "min_point_normal_force_N", "fallback_ticks",
                            "transition_s", "contact_off_delay_s", "latency_s",
                            "com_integral_gain_N_per_ms"]),
       value=st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(-5, 5),
                       st.tuples(st.floats(allow_nan=True), st.floats(), st.floats())))
def test_controller_config(model1, key, value):
    """A config the controller accepts gives finite torques at the standing posture."""
    from qpforce.control.balance import BalanceReference
    from qpforce.control.state import RobotState
    from qpforce.robots.posture import standing_configuration

    try:
        config = ControllerConfig(**{key: value})
    except QPForceError:
        return
    ctrl = _accepts_or_explains(BalanceController, model1, solvers.make("pinv"), config)
    if ctrl is None:
        return
    q = standing_configuration(model1)
    ref = BalanceReference(com_position=np.array([0.0, 0.0, 0.79]))
    tau = _accepts_or_explains(ctrl.compute, RobotState(q, np.zeros(model1.nv), 0.0), ref)
    if tau is not None:
        assert np.all(np.isfinite(tau)) and not math.isnan(float(tau.sum()))


def test_the_fuzzers_reach_the_error_paths():
    """Not vacuous: each entry point does raise a typed error for a bad value."""
    for make, args, kwargs in [
            (scenarios.make_scenario, ("squat",), {"squat_amplitude_m": "x"}),
            (Push.parse, ("1:nan,0,0:0.1",), {}),
            (solvers.make, ("qp-pyramid/daqp",), {"faces": -3}),
            (ContactProblem, (np.zeros((0, 3)), [0, 0, 1], [0, 0, 1]), {}),
            (Faults.from_settings, ({"seed": "x"},), {}),
            (PlantVariation.from_settings, ({"slope_deg": math.inf},), {})]:
        with pytest.raises(QPForceError):
            make(*args, **kwargs)


G1_TOML = Path(robots.__file__).parent / "descriptions" / "g1.toml"
_VALUES = st.one_of(st.integers(-3, 3), st.floats(allow_nan=True, allow_infinity=True),
                    st.text(max_size=8), st.booleans(),
                    st.lists(st.floats(-1, 1), max_size=4),
                    st.lists(st.lists(st.floats(-1, 1), min_size=3, max_size=3), max_size=5))


def _toml_value(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return {math.inf: "inf", -math.inf: "-inf"}.get(value, "nan" if value != value
                                                          else repr(value))
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, list):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    return str(value)


@settings(max_examples=25, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(line=st.sampled_from(["name", "base_body", "torso_body", "torso_joints",
                             "nominal_com_height_m", "body", "corners", "sagittal", "*"]),
       value=_VALUES, drop=st.booleans())
def test_robot_descriptions(tmp_path_factory, line, value, drop):
    """The shipped G1 description with one key dropped or given another value."""
    lines = G1_TOML.read_text().splitlines()
    for i, row in enumerate(lines):
        key = row.split("=", 1)[0].strip().strip('"')
        if "=" in row and key == line:
            lines[i] = "" if drop else f'{row.split("=", 1)[0]}= {_toml_value(value)}'
            break
    path = tmp_path_factory.mktemp("robot") / "g1.toml"
    path.write_text("\n".join(lines) + "\n")
    robot = _accepts_or_explains(robots.load, str(path))
    if robot is not None:
        assert robot.mass_kg > 0 and len(robot.site_names) >= 2
