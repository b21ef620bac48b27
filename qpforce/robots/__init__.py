"""Robot models shipped with qpforce (MJCF package data) and their registry.

``load("model1")`` returns the controller's :class:`RobotModel`; the MuJoCo plant loads the
same MJCF file (``spec.mjcf_path``).
"""

from __future__ import annotations

from ..errors import UnknownNameError
from .model1 import MODEL1
from .model2 import MODEL2
from .posture import standing_configuration
from .spec import RobotModel, RobotSpec

_REGISTRY: dict[str, RobotSpec] = {MODEL1.name: MODEL1, MODEL2.name: MODEL2}


def available() -> list[str]:
    """Names of the registered robots."""
    return sorted(_REGISTRY)


def register(spec: RobotSpec) -> None:
    """Register a robot spec under ``spec.name`` (overwrites an existing one)."""
    _REGISTRY[spec.name] = spec


def get_spec(name: str) -> RobotSpec:
    """The spec of a registered robot; an error listing the available names otherwise."""
    try:
        return _REGISTRY[name]
    except KeyError:
        raise UnknownNameError(
            f"unknown robot {name!r}; available robots: {', '.join(available())}"
        ) from None


def load(name: str = "model1") -> RobotModel:
    """Build the controller's model of a registered robot."""
    return RobotModel(get_spec(name))


__all__ = ["RobotModel", "RobotSpec", "available", "get_spec", "load", "register",
           "standing_configuration", "MODEL1", "MODEL2"]
