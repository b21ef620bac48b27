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
