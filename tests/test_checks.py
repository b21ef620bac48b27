"""A user's numbers: numpy's scalars are numbers, bools are not."""

import json

import numpy as np
import pytest

import qpforce
from qpforce import ConfigError, solvers
from qpforce.checks import is_integer, is_real
from qpforce.scenarios import make_scenario


def test_numpy_scalars_are_numbers_and_bools_are_not():
    for value in (3, np.int64(3), np.int32(3), np.uint8(3)):
        assert is_integer(value) and is_real(value), value
    for value in (3.5, np.float32(3.5), np.float64(3.5)):
        assert is_real(value) and not is_integer(value), value
    for value in (True, np.bool_(False), "3", None, [3], np.array([3])):
        assert not is_integer(value) and not is_real(value), value


def test_settings_take_numpy_scalars_and_keep_python_numbers(model1):
    faults = qpforce.Faults(latency_ticks=np.int64(5), torque_noise_Nm=np.float32(0.5))
    assert type(faults.latency_ticks) is int and type(faults.torque_noise_Nm) is float
    json.dumps(faults.describe())  # numpy's types would not serialize
    assert type(solvers.make("qp-pyramid", faces=np.int64(6)).options.faces) is int
    log = qpforce.simulate(model1, make_scenario("squat"), solvers.make("pinv"), 0.02,
                           plant_mass_scale=np.float32(1.25), mu=np.float32(0.75))
    assert not log.fell
    with pytest.raises(ConfigError, match="latency_ticks must be an integer"):
        qpforce.Faults(latency_ticks=True)
    with pytest.raises(ConfigError, match="actuator_bandwidth_hz must be a finite number > 0"):
        qpforce.Faults(actuator_bandwidth_hz=-5)


@pytest.mark.parametrize("value", [(("speed_mps",),), "speed_mps=0.5", ((1, 0.5),), 5])
def test_settings_pairs_that_are_not_pairs_are_a_config_error(value):
    """A study's settings, distributor options and plant given as something else than
    (name, value) pairs raised Python's ValueError or TypeError from dict()."""
    from qpforce.checks import check_pairs
    from qpforce.comparisons.push_study import PushStudy
    from qpforce.comparisons.robustness import RobustnessStudy

    with pytest.raises(ConfigError, match=r"settings must be \(name, value\) pairs"):
        check_pairs("settings", value, "(('speed_mps', 0.5),)")
    for field in ("settings", "distributor_options", "plant"):
        with pytest.raises(ConfigError, match=rf"^{field} must be \(name, value\) pairs"):
            PushStudy(**{field: value})
    with pytest.raises(ConfigError, match=r"^settings must be \(name, value\) pairs"):
        RobustnessStudy(scenarios=("walk",), faults=("latency",), settings=value)
    check_pairs("settings", {"speed_mps": 0.5}, "")
    check_pairs("settings", [("speed_mps", 0.5)], "")
