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


def test_a_registered_strategys_options_are_checked_against_their_annotations():
    """A plugin's strategy took ``--set 'swc.placement_options={"gain": "2"}'`` as the string
    "2" (and True as 1), failing later inside SWC or not at all; options annotated float,
    int, bool or str are checked by the registry when made, others left to the class."""
    from dataclasses import dataclass

    from qpforce.control.strategy import StrategyRegistry
    from qpforce.errors import ConfigError

    @dataclass(frozen=True)
    class Law:
        name = "law"
        gain: float = 1.0
        steps: int = 2
        wide: bool = False
        label: str = "a"
        anything: object = None

    registry = StrategyRegistry("test law", {"law": Law})  # not a shipped kind's registry
    import numpy as np

    made = registry.make("law", gain=np.float64(2.0), steps=np.int64(3), wide=True,
                         label="b", anything="x")
    assert (made.gain, made.steps, made.wide, made.label, made.anything) == (2.0, 3, True,
                                                                             "b", "x")
    assert registry.make("law", gain=2).gain == 2  # an integer is a number
    for option, bad, what in (("gain", "2", "a number"), ("gain", True, "a number"),
                              ("steps", 2.5, "an integer"), ("steps", False, "an integer"),
                              ("wide", 1, "True or False"), ("label", 3, "a string")):
        with pytest.raises(ConfigError, match=f"test law 'law': option {option} must "
                                              f"be {what} .*got {bad!r}"):
            registry.make("law", **{option: bad})


@pytest.mark.parametrize("module", ["placement", "torso_reference"])
def test_a_strategys_summary_stands_alone(module):
    """``qpforce strategies`` described the capture-point law and the torso rules ending in
    "(module docstring)", a pointer into the source; a summary is the first paragraph of the
    class's docstring and reads on its own."""
    import importlib

    registry = importlib.import_module(f"qpforce.control.{module}")._REGISTRY
    for name in registry.available():
        summary = registry.summary(name)
        assert summary.endswith(".") and len(summary) > 20, (name, summary)
        assert "docstring" not in summary, (name, summary)
