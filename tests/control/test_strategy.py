"""Strategies chosen by name (foot placement, torso reference): the registry's lookups."""

import pytest

from qpforce.control.placement import make_placement
from qpforce.control.swc import SWCConfig
from qpforce.control.torso_reference import make_torso_reference
from qpforce.errors import UnknownNameError


@pytest.mark.parametrize("make", [make_placement, make_torso_reference,
                                  lambda name: SWCConfig(placement=name),
                                  lambda name: SWCConfig(torso=name)])
def test_a_name_that_is_not_a_string_is_an_unknown_name(make):
    """A list (``--set 'swc.placement=["mirror"]'``) was a bare "unhashable type" TypeError."""
    with pytest.raises(UnknownNameError, match="name must be a string, one of .*got \\['x'\\]"):
        make(["x"])
    with pytest.raises(UnknownNameError, match="got 3"):
        make(3)
