"""The squat's settings: refused when they would not do what they say."""

import warnings

import pytest

from qpforce import ConfigError
from qpforce.scenarios import make_scenario


@pytest.mark.parametrize(("settings", "message"), [
    ({"squat_frequency_hz": 0}, "squat_frequency_hz must be > 0 .* squat_amplitude_m would "
                                "change nothing"),
    ({"squat_frequency_hz": 0, "squat_amplitude_m": 0.02}, "squat_amplitude_m=0 holds it"),
    ({"torso_frequency_hz": 0}, "torso_pitch_amplitude_rad would change nothing"),
])
def test_a_sinusoid_at_zero_frequency_with_an_amplitude_is_refused(settings, message):
    """At 0 Hz sin(0) held the reference at its start: the 4 cm squat ran standing still."""
    with pytest.raises(ConfigError, match=message):
        make_scenario("squat", **settings)


def test_a_zero_frequency_with_no_amplitude_is_a_still_reference(model1):
    squat = make_scenario("squat", squat_frequency_hz=0, squat_amplitude_m=0,
                          torso_frequency_hz=0, torso_pitch_amplitude_rad=0)
    squat.initial_state(model1)
    assert squat.reference(3.0).com_position[2] == pytest.approx(squat.com_height_m)


def test_a_squat_faster_than_the_com_falls_is_refused(model1):
    """4 cm at 4 Hz asks 25 m/s^2 downward, which unilateral feet cannot give: the run
    tracked half of it (CoM z RMS 23 mm) and reported no fall. 2.4 Hz (9.1 m/s^2) goes."""
    with pytest.raises(ConfigError, match=r"accelerate downward at 25.3 m/s\^2, faster than "
                                          r"it falls .* below 2.49 Hz"):
        make_scenario("squat", squat_frequency_hz=4).initial_state(model1)
    make_scenario("squat", squat_frequency_hz=2.4).initial_state(model1)


def test_a_torso_swing_no_sole_can_carry_is_warned_of(model1):
    """``torso_frequency_hz=400`` (below the 500 Hz Nyquist frequency) ran silently: 0.2 rad
    at 400 Hz asks 1.26e6 rad/s^2 of the torso. The paper's 0.5 Hz does not warn."""
    with pytest.warns(UserWarning, match=r"torso pitch of 0.2 rad at 400 Hz asks an angular "
                                         r"acceleration of 1.26e\+06 rad/s\^2, beyond 100 "
                                         r"rad/s\^2.* below 3.56 Hz"):
        make_scenario("squat", torso_frequency_hz=400).initial_state(model1)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        make_scenario("squat").initial_state(model1)
        make_scenario("squat", torso_frequency_hz=3.5).initial_state(model1)

