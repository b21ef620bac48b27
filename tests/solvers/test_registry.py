"""The distributors' registry: a name that make() can reach, a factory it can call."""

import pytest

from qpforce import ConfigError, solvers
from qpforce.solvers import registry


@pytest.fixture
def scratch_registry(monkeypatch):
    monkeypatch.setattr(registry, "_REGISTRY", dict(registry._REGISTRY))


@pytest.mark.parametrize("name", ["my/qp", "", "  ", "a,b", 5, None])
def test_a_name_make_cannot_reach_is_refused(scratch_registry, name):
    """'my/qp' was registered and listed, and make('my/qp') said "unknown distributor 'my';
    available distributors: my/qp" (it reads NAME/BACKEND); '' and 'a,b' cannot be named on
    the command line."""
    with pytest.raises(ConfigError, match="a distributor's name must be a non-empty string"):
        registry.register(name, lambda: solvers.make("pinv"), "a user's")
    assert name not in registry._REGISTRY


def test_a_factory_that_is_not_callable_is_refused(scratch_registry):
    """A number for the factory was registered; make() then raised Python's TypeError."""
    with pytest.raises(ConfigError, match="the factory must be a callable"):
        registry.register("mine", 5, "a user's")
    registry.register("mine", lambda: solvers.make("pinv"), "a user's")
    assert solvers.make("mine").name == "pinv" and "mine" in solvers.available()


def _pinv_of(gain=1.0, faces=4):
    """A user's factory that converts its options itself, as plugins do."""
    float(gain), int(faces)
    return solvers.make("pinv")


def test_a_factorys_own_value_or_type_error_is_an_invalid_option_error(scratch_registry):
    """A plugin's factory doing float("abc") stopped the command line with Python's
    ValueError and a traceback; it (and a TypeError) is an InvalidOptionError naming the
    distributor, the options given and the cause. A factory's own typed errors pass as
    they are."""
    from qpforce import InvalidOptionError

    registry.register("mine", _pinv_of, "a user's")
    with pytest.raises(InvalidOptionError, match=r"distributor 'mine' could not be made with "
                                                 r"gain='abc': ValueError: could not convert "
                                                 r"string to float: 'abc'; give each option "
                                                 r"a value .*gain=1.0, faces=4\)") as caught:
        solvers.make("mine", gain="abc")
    assert isinstance(caught.value.__cause__, ValueError)
    with pytest.raises(InvalidOptionError, match=r"with gain=2, faces=\[8\]: TypeError: int\(\)"):
        solvers.make("mine", gain=2, faces=[8])
    assert solvers.make("mine", gain="2").name == "pinv"

    def refusing(gain=1.0):
        raise ConfigError("gain must be positive")

    registry.register("refusing", refusing, "a user's")
    with pytest.raises(ConfigError, match="^gain must be positive$"):
        solvers.make("refusing", gain=-1)
