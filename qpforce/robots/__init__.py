"""Robot models shipped with qpforce (MJCF package data) and their registry.

``load("model1")`` returns the controller's :class:`RobotModel`; the MuJoCo plant loads the
same MJCF file (``spec.mjcf_path``). ``load("g1")`` builds the Unitree G1 from the PyPI
package example-robot-data through its shipped description; ``load("path/robot.toml")``
(or a model file with a ``ROBOT.qpforce.toml`` beside it) loads any described humanoid
(:mod:`qpforce.robots.description`).
"""

from __future__ import annotations

from pathlib import Path

from .. import plugins
from ..checks import expect_type
from ..errors import ConfigError, UnknownNameError
from .description import load_description
from .model1 import MODEL1
from .model2 import MODEL2
from .posture import standing_configuration
from .spec import RobotModel, RobotSpec

_REGISTRY: dict[str, RobotSpec] = {MODEL1.name: MODEL1, MODEL2.name: MODEL2}
_DESCRIPTIONS = Path(__file__).parent / "descriptions"
# the shipped descriptions are registered when first loaded, and shipped all the same
plugins.track("robot", _REGISTRY, shipped=[p.stem for p in _DESCRIPTIONS.glob("*.toml")])


def available() -> list[str]:
    """Names of the registered robots and of the shipped descriptions (built on demand)."""
    return sorted(set(_REGISTRY) | {p.stem for p in _DESCRIPTIONS.glob("*.toml")})


def register(spec: RobotSpec) -> None:
    """Register a robot spec under ``spec.name`` (overwrites an existing one); a
    ``ConfigError`` for what is no :class:`RobotSpec` or has no name."""
    expect_type(spec, RobotSpec, "robots.register(): spec",
                "a RobotSpec, e.g. dataclasses.replace(qpforce.robots.MODEL1, name='mine')")
    if not isinstance(spec.name, str) or not spec.name.strip():
        raise ConfigError(f"robots.register(): the spec's name must be a non-empty string "
                          f"(the name robots.load takes), got {spec.name!r}")
    _REGISTRY[spec.name] = spec
    plugins.note_registration("robot", spec.name)


def get_spec(name: str) -> RobotSpec:
    """The spec of a registered robot, a shipped description or a description file (a path
    ending in .toml, .xml or .urdf); an error listing the available names otherwise."""
    if isinstance(name, Path):
        name = str(name)
    if not isinstance(name, str):
        raise UnknownNameError(f"a robot is named by a string or a path, got {name!r}; "
                               f"available robots: {', '.join(available())}")
    if name in _REGISTRY:
        return _REGISTRY[name]
    shipped = _DESCRIPTIONS / f"{name}.toml"
    if shipped.is_file():
        _REGISTRY[name] = load_description(shipped)
        return _REGISTRY[name]
    if Path(name).suffix in (".toml", ".xml", ".urdf"):
        return load_description(name)
    raise UnknownNameError(
        f"unknown robot {name!r}; available robots: {', '.join(available())}, or a path to a "
        f"robot description (.toml, or ROBOT.xml/.urdf with ROBOT.qpforce.toml beside it)"
        f"{plugins.unknown_hint('robot', name)}")


def load(name: str = "model1") -> RobotModel:
    """Build the controller's model of a registered robot or a described one (see
    :func:`get_spec`)."""
    return RobotModel(get_spec(name))


__all__ = ["RobotModel", "RobotSpec", "available", "get_spec", "load", "load_description",
           "register",
           "standing_configuration", "MODEL1", "MODEL2"]
