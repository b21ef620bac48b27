"""The settings dataclasses refuse a keyword they do not have, naming the ones they do."""

from dataclasses import replace

import pytest

from qpforce.comparisons.grid import Grid
from qpforce.comparisons.push_study import PushStudy
from qpforce.comparisons.robustness import RobustnessStudy
from qpforce.control.balance import ControllerConfig
from qpforce.control.gains import BalanceGains, PDGains
from qpforce.control.swc import SWCConfig
from qpforce.errors import InvalidOptionError, QPForceError
from qpforce.scenarios.reach import ReachConfig
from qpforce.scenarios.squat import SquatConfig
from qpforce.scenarios.table import TableLeanConfig
from qpforce.scenarios.walk import WalkConfig
from qpforce.sim.faults import Faults
from qpforce.sim.ground import CornerSpringGround
from qpforce.sim.variations import PlantVariation
from qpforce.sim.video import VideoConfig


@pytest.mark.parametrize("cls, field", [
    (ControllerConfig, "mu"), (SWCConfig, "stride_m"), (PDGains, "kp"), (BalanceGains, None),
    (SquatConfig, "ramp_s"), (ReachConfig, None), (TableLeanConfig, None),
    (WalkConfig, "com_height_m"), (Faults, "latency_ticks"), (PlantVariation, "slope_deg"),
    (VideoConfig, "fps"), (PushStudy, "forces_N"), (Grid, "scenarios"),
    (RobustnessStudy, "faults"), (CornerSpringGround, None)])
def test_an_unknown_setting_is_a_typed_error_naming_the_settings(cls, field):
    with pytest.raises(InvalidOptionError, match=r"has no setting 'no_such_setting'") as info:
        cls(no_such_setting=1)
    assert isinstance(info.value, QPForceError) and isinstance(info.value, TypeError)
    if field is not None:
        assert field in str(info.value)


def test_known_settings_still_construct_and_replace():
    config = replace(ControllerConfig(), mu=0.5)
    assert config.mu == 0.5
    assert PDGains(10.0, 1.0).kp == 10.0
    with pytest.raises(InvalidOptionError):
        replace(ControllerConfig(), nosuch=1)
