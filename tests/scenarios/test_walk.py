"""The walks' settings: each one given changes the run, or it is refused saying why not."""

import pytest

from qpforce import ConfigError
from qpforce.scenarios import make_scenario
from qpforce.sim.conditions import make_conditions


@pytest.mark.parametrize("name", ["driven-walk", "speed-walk"])
@pytest.mark.parametrize(("settings", "message"), [
    ({"pushes": None, "push_offset_s": 0.1}, "push_offset_s would change nothing: the walk has "
                                             "no pushes"),
    ({"pushes": None, "push_duration_s": 0.2}, "push_duration_s would change nothing"),
    ({"start_push_N": 0.0, "start_push_s": 1.0}, "start_push_N=0 gives no starting push"),
    ({"com_height_m": 0.8, "hip_height_fraction": 0.7}, "com_height_m gives the walking height"),
])
def test_a_setting_that_another_overrides_is_refused(name, settings, message):
    """These were accepted and ignored: the run was the one without them."""
    with pytest.raises(ConfigError, match=message):
        make_scenario(name, **settings)


def test_the_hip_height_fraction_under_the_papers_conditions_is_refused(model1):
    """Under --conditions paper the walk holds the paper's 0.8 m: the fraction was ignored."""
    walk = make_scenario("driven-walk", hip_height_fraction=0.7)
    walk.use_conditions(make_conditions("paper"))
    with pytest.raises(ConfigError, match="give com_height_m instead"):
        walk.initial_state(model1)
    walk.use_conditions(make_conditions("realistic"))
    walk.initial_state(model1)
    plain = make_scenario("driven-walk")
    plain.use_conditions(make_conditions("paper"))
    plain.initial_state(model1)
    assert plain.com_height_m == pytest.approx(model1.spec.nominal_com_height_m)


@pytest.mark.parametrize(("robot_name", "conditions"), [("model1", "paper"), ("g1", "realistic"),
                                                        ("g1", "paper")])
def test_an_swc_setting_replaces_only_its_field_of_the_walks_own(robot_name, conditions):
    """``--set swc.stride_m=0.2`` (Model I's own stride) under --conditions paper swapped the
    paper's exchange, landing and torso rules for the realistic plant's, and on G1 its
    lateral half separation of 0.118 m for Model I's 0.055 m: the whole SWC config was
    Model I's realistic one. Now the field given replaces that field alone."""
    from dataclasses import asdict, replace

    from qpforce import robots

    robot = robots.load(robot_name)
    own = make_scenario("driven-walk")
    own.use_conditions(make_conditions(conditions))
    own.initial_state(robot)
    walk = make_scenario("driven-walk", **{"swc.stride_m": 0.2, "swc.placement": "mirror"})
    walk.use_conditions(make_conditions(conditions))
    walk.initial_state(robot)
    assert asdict(walk.swc) == asdict(replace(own.swc, stride_m=0.2, placement="mirror"))
    assert walk.describe()["swc"]["stride_m"] == 0.2


@pytest.mark.parametrize(("settings", "message"), [
    ({"push_offset_s": -5.0}, r"the walk's push at 4 s starts at -1 s with push_offset_s -5 s, "
                              r"before the run: give push_offset_s >= -4 s"),
    ({"pushes": [[-1.0, 100.0, 0.0]]}, r"push at -1 s starts at -1 s"),
    ({"push_duration_s": 0.0}, r"push_duration_s must be > 0 s"),
])
def test_walk_pushes_before_the_run_or_of_no_duration_name_their_setting(settings, message):
    """These were refused only when the run built its pushes, as "a push needs a finite
    start >= 0 s ... got start -1.0", naming neither push_offset_s nor push_duration_s."""
    with pytest.raises(ConfigError, match=message):
        make_scenario("speed-walk", **settings)
