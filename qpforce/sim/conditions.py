"""Simulation conditions: what the plant is allowed to do, chosen by name.

``realistic`` (the default) is the shipped MJCF as it is: joint ranges, motors with torque
limits, MuJoCo's soft contacts with the model's friction. ``paper`` is Sec. V-A's simulator as
far as the paper states it: "the self-collision between limbs and the joint angle limits are
disregarded" (no joint ranges; self-collision is off in both), no torque limits are stated
(ideal motors, and the controller's torque layer does not clip either), and the ground is
unilateral spring-dampers at the sole corners without a friction bound
(:class:`~qpforce.sim.ground.CornerSpringGround`). ``ideal-motors``, ``no-joint-limits`` and
``unlimited`` lift the realistic plant's torque limits, its joint ranges or both, keeping
MuJoCo's contacts and qpforce's settings: they tell which limit a result runs into.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, replace

from ..checks import is_real
from ..errors import ConfigError, UnknownNameError
from .ground import CornerSpringGround
from .variations import MAX_MUJOCO_FRICTION, MIN_MUJOCO_FRICTION


@dataclass(frozen=True)
class PlantConditions:
    """One set of simulation conditions.

    Attributes:
        name: registry name.
        description: one line for listings.
        joint_limits: keep the MJCF's joint ranges.
        torque_limits: keep the motors' torque limits (plant) and clip in the torque layer
            (controller).
        ground: the corner spring-damper ground for the feet, or None for MuJoCo's contacts.
        paper_settings: the scenarios take the paper's settings where qpforce's defaults
            differ from them (the walks' CoM height: the paper's 0.8 m instead of the
            knee-bent walking height, :class:`~qpforce.scenarios.walk.WalkConfig`), so that
            the paper's figures are run as the paper ran them.
    """

    name: str
    description: str
    joint_limits: bool = True
    torque_limits: bool = True
    ground: CornerSpringGround | None = None
    paper_settings: bool = False

    def __post_init__(self) -> None:
        for name in ("name", "description"):
            if not isinstance(getattr(self, name), str):
                raise ConfigError(f"PlantConditions.{name} must be a string, got "
                                  f"{getattr(self, name)!r:.60}")
        if not self.name:
            raise ConfigError("PlantConditions.name must not be empty (it is the registry's "
                              "and metrics.json's name of the conditions)")
        for name in ("joint_limits", "torque_limits", "paper_settings"):
            if not isinstance(getattr(self, name), bool):  # "no" would read as True
                raise ConfigError(f"PlantConditions.{name} must be True or False, got "
                                  f"{getattr(self, name)!r:.60}")
        if self.ground is not None and not isinstance(self.ground, CornerSpringGround):
            raise ConfigError(f"PlantConditions.ground must be a CornerSpringGround (the "
                              f"paper's corner springs) or None (MuJoCo's contact), got "
                              f"{self.ground!r:.60}")

    def with_friction(self, mu: float | None) -> PlantConditions:
        """The same conditions with the spring ground's friction bound set to ``mu`` (no
        change for MuJoCo's ground, whose friction the plant sets itself)."""
        if mu is None or self.ground is None:
            return self
        if not is_real(mu):
            raise ConfigError(f"the corner ground's friction bound mu must be a number >= 0 "
                              f"or None (no slip), got {mu!r:.60}")
        return replace(self, ground=replace(self.ground, mu=float(mu)))

    def describe(self) -> dict:
        from dataclasses import asdict

        return asdict(self)


REALISTIC = PlantConditions(
    "realistic", "the shipped MJCF: joint ranges, torque-limited motors, MuJoCo contacts")
PAPER = PlantConditions(
    "paper", "Sec. V-A: no joint or torque limits, spring-damper sole corners, no slip",
    joint_limits=False, torque_limits=False, ground=CornerSpringGround(), paper_settings=True)

# the realistic plant with one or both of its limits lifted, on MuJoCo's contact and with
# qpforce's own settings: which of a result's limits binds (docs/walking.md)
IDEAL_MOTORS = PlantConditions(
    "ideal-motors", "the shipped MJCF without torque limits (the torque layer not clipping), "
    "MuJoCo contacts", torque_limits=False)
NO_JOINT_LIMITS = PlantConditions(
    "no-joint-limits", "the shipped MJCF without joint ranges, MuJoCo contacts",
    joint_limits=False)
UNLIMITED = PlantConditions(
    "unlimited", "the shipped MJCF without joint ranges or torque limits, MuJoCo contacts",
    joint_limits=False, torque_limits=False)

_REGISTRY: dict[str, PlantConditions] = {
    c.name: c for c in (REALISTIC, PAPER, IDEAL_MOTORS, NO_JOINT_LIMITS, UNLIMITED)}


def available() -> list[str]:
    return sorted(_REGISTRY)


def make_conditions(conditions: str | PlantConditions) -> PlantConditions:
    """The registered conditions of that name (or ``conditions`` itself)."""
    if isinstance(conditions, PlantConditions):
        return conditions
    if not isinstance(conditions, str):
        raise ConfigError(f"conditions must be a name, one of {', '.join(available())}, or a "
                          f"PlantConditions, got {conditions!r:.60}")
    if conditions not in _REGISTRY:
        raise UnknownNameError(f"unknown conditions {conditions!r}; available: "
                               f"{', '.join(available())}")
    return _REGISTRY[conditions]


def registered_name(conditions: str | PlantConditions, what: str) -> str:
    """The registry's name of ``conditions``, a name (checked by :func:`make_conditions`) or
    a registered :class:`PlantConditions` (``PAPER``): what a grid's cells keep, whose keys
    and results table name their conditions by name. A ``ConfigError`` for conditions the
    registry does not hold; ``what`` names the field in the message."""
    made = make_conditions(conditions)
    if _REGISTRY.get(made.name) != made:
        raise ConfigError(f"{what} must be registered conditions, a name "
                          f"({', '.join(available())}) or the registry's PlantConditions "
                          f"(e.g. qpforce.sim.conditions.PAPER): a grid's cells name their "
                          f"conditions in their keys and the results table; got a "
                          f"PlantConditions {made.name!r} that the registry does not hold "
                          f"(simulate(conditions=...) runs it)")
    return made.name


def refuse_friction_beyond_contact(mus: Iterable[float | None],
                                   conditions: str | PlantConditions, what: str,
                                   scene: bool = False) -> None:
    """A ``ConfigError`` if a friction coefficient of ``mus`` (None: the model's) lies outside
    what MuJoCo's contact takes (``MIN_MUJOCO_FRICTION`` to ``MAX_MUJOCO_FRICTION``) where
    the robot meets it: the feet under ``conditions`` without the corner springs, and a
    ``scene``'s furniture (e.g. the table-lean's table) under any. ``what`` names them in
    the message (e.g. "the grid's friction coefficients"). The one check of the plant, the
    grids and the push studies, so a value is refused alike when a study is built and when
    a plant is."""
    if make_conditions(conditions).ground is not None and not scene:  # the springs take any
        return
    mus = tuple(mus)
    among = f" in {mus}" if len(mus) > 1 else ""
    below = [mu for mu in mus if mu is not None and mu < MIN_MUJOCO_FRICTION]
    if below:
        raise ConfigError(f"{what} must be at least {MIN_MUJOCO_FRICTION:g} on MuJoCo's "
                          f"contact (the feet's, or a scene's furniture): below it its "
                          f"pyramidal cone loses the normal stiffness too (mu = 1e-4: the "
                          f"standing robot sinks 8 cm and tips); a floor of ice is about "
                          f"0.02; got {below[0]!r}{among}")
    beyond = [mu for mu in mus if mu is not None and mu > MAX_MUJOCO_FRICTION]
    if beyond:
        where = ("the scene's furniture stands on MuJoCo's contact under any conditions (mu "
                 "= 10: the hands sink 27 cm through the table-lean's table)" if scene else
                 "the feet sink (mu = 10: 45 mm, a fall within 0.1 s); for a floor that never "
                 "slips run the paper's corner ground (conditions='paper', --conditions "
                 "paper), whose mu is unbounded")
        raise ConfigError(f"{what} must be at most {MAX_MUJOCO_FRICTION:g} on MuJoCo's contact "
                          f"(its pyramidal cone loses the normal stiffness beyond), got "
                          f"{beyond[0]!r}{among}; {where}")
