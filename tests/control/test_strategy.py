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


@pytest.mark.parametrize("module, registry", [("placement", "make_placement"),
                                              ("torso_reference", "make_torso_reference")])
def test_a_strategys_name_is_its_class_s_not_an_option(module, registry):
    """``CapturePointPlacement(name="mirror")`` ran the capture-point law under the mirror
    law's name (in the log and the warnings); a strategy's name is its class's, and every
    strategy made by name carries that name."""
    import importlib
    from dataclasses import fields

    mod = importlib.import_module(f"qpforce.control.{module}")
    for name in mod.available():
        strategy = getattr(mod, registry)(name)
        assert strategy.name == name
        assert "name" not in [f.name for f in fields(strategy)]
        with pytest.raises(TypeError, match="name"):
            type(strategy)(name="other")
