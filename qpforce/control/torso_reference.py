"""What SWC asks of the torso: torso attitude references chosen by name.

The torso PD (eq. 24) holds the HAT (head, arms, trunk) at the scenario's attitude in the
world frame, the paper's "desired torso attitude set to zero" while walking. Its reaction
goes through the waist into the pelvis, a light body (7.5 kg of Model I's 75 kg) between the
HAT and the legs. After a hard push (1500 N for 0.1 s) the swing hip saturates and its
reaction tilts the pelvis while the waist, saturated too, holds the HAT upright: the pelvis
tilts by up to 1.4 rad, the stance leg's geometry goes with it and the feet leave the ground.

``world`` is the paper's rule: the reference as the scenario gives it.

``follow-pelvis`` lets the HAT share the reaction once the pelvis is tilted beyond a dead
zone: the torso's reference is tilted with the pelvis by ``fraction`` of the tilt beyond
``deadzone_rad`` (about the horizontal axis the pelvis is tilted about); its angular
velocity reference stays the scenario's (following the pelvis's rate too made the torso's
damping track the pelvis's wobble: the 0.5 m/s walk with 5 ms of latency fell). Within the
dead zone the reference is the scenario's own, bit for bit: an unpushed walk (pelvis within
0.18 rad of upright on Model I) is unchanged.

``waist-gated`` is ``follow-pelvis`` engaged only by the mechanism it answers: at any tick with
the pelvis beyond the dead zone no later than ``hold_s`` after some waist joint's torque (the
last tick's) reached ``waist_load_fraction`` of its limit, and then held until the pelvis is
back within the dead zone (a push saturates the waist while it lasts; the pelvis tilts
0.2-0.4 s later, the waist then no longer saturated: engaging only on a saturation seen
beyond the dead zone came late and stepped the reference by the tilt built up meanwhile).
It engages at the tilt the pelvis has then, so the reference steps by the excess at that
tick (none when the pelvis is just leaving the dead zone; the excess when the waist
saturates with the pelvis already beyond it). A plant that tilts the pelvis without loading
the waist (a CoM offset of 10 cm, a 15 deg slope, a soft ground: the waist at 38-47 % of its
limit) keeps the paper's reference; after a hard push, where the waist saturates, the HAT
follows the pelvis as with ``follow-pelvis``. Without torque limits the waist never saturates
and the rule is ``world``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields
from typing import ClassVar, Protocol

import numpy as np
import pinocchio as pin

from ..checks import is_real
from ..errors import ConfigError
from .strategy import StrategyRegistry


class TorsoReference(Protocol):
    """A torso reference rule: the attitude (3, 3) and angular velocity (3,) asked of the
    torso (world frame, rad/s) from the scenario's and the pelvis's."""

    name: str

    def reference(self, rotation: np.ndarray, angular_velocity: np.ndarray,
                  base_rotation: np.ndarray, base_angular_velocity: np.ndarray,
                  waist_load: float, time_s: float) -> tuple[np.ndarray, np.ndarray]:
        """``rotation``, ``angular_velocity``: the scenario's torso reference;
        ``base_rotation``, ``base_angular_velocity``: the pelvis's measured attitude and
        angular velocity (world); ``waist_load``: the largest |torque| of the waist joints at
        the last tick as a fraction of their limits (0 without limits or before a tick);
        ``time_s``: the tick's time [s] (a time earlier than the last call's starts the rule
        afresh)."""
        ...


def _pelvis_tilt(base_rotation: np.ndarray) -> tuple[tuple[float, float], float, float]:
    """(the axis e_z x z_base (x, y; z = 0), its norm sin(tilt), the tilt [rad]) of the
    pelvis's z axis from the vertical, in Python floats (numpy's norm of the 3-vector:
    sqrt of the sum of the squares in order)."""
    zx, zy, zz = base_rotation[:, 2].tolist()
    ax, ay = -zy, zx
    sin_tilt = math.sqrt(ax * ax + ay * ay + 0.0 * 0.0)
    return (ax, ay), sin_tilt, math.atan2(sin_tilt, zz)


def _refuse_non_numbers(rule) -> None:
    """A ``ConfigError`` naming the first option of the torso ``rule`` (a dataclass) that is
    not a real number (a bool, a string, None: ``math.isfinite`` took True as 1 and said of
    a string only "must be real number, not str")."""
    for f in fields(rule):
        value = getattr(rule, f.name)
        if f.init and not is_real(value):
            raise ConfigError(f"torso reference {rule.name!r}: option {f.name} must be a "
                              f"number, got {value!r}")


def _check_follow_options(deadzone_rad: float, fraction: float) -> None:
    if not (math.isfinite(deadzone_rad) and 0.0 <= deadzone_rad < math.pi):
        raise ConfigError(f"the torso dead zone must be in [0, pi) rad, got {deadzone_rad!r}")
    if not (math.isfinite(fraction) and 0.0 <= fraction <= 1.0):
        raise ConfigError(f"the torso follow fraction must be in [0, 1], got {fraction!r}")


def _tilted(rotation: np.ndarray, axis: tuple[float, float], sin_tilt: float,
            excess_rad: float, fraction: float) -> np.ndarray:
    """``rotation`` tilted about ``axis`` (horizontal) by ``fraction`` of the tilt beyond the
    dead zone."""
    return pin.exp3(np.array([axis[0], axis[1], 0.0]) * (fraction * excess_rad / sin_tilt)) \
        @ rotation


@dataclass(frozen=True)
class WorldTorso:
    """Eq. 24's reference as given: the torso held at the scenario's attitude in the world."""

    name: ClassVar[str] = "world"

    def reference(self, rotation, angular_velocity, base_rotation, base_angular_velocity,
                  waist_load, time_s):
        return rotation, angular_velocity


@dataclass(frozen=True)
class FollowPelvisTorso:
    """The scenario's reference tilted with the pelvis beyond a dead zone.

    The module docstring gives the rule in full.

    Attributes:
        deadzone_rad: the pelvis tilt (the angle of its z axis from the vertical) below which
            the reference is the scenario's [rad].
        fraction: the share of the tilt beyond the dead zone the reference follows (0-1).
    """

    name: ClassVar[str] = "follow-pelvis"
    deadzone_rad: float = 0.2
    fraction: float = 1.0

    def __post_init__(self) -> None:
        _refuse_non_numbers(self)
        _check_follow_options(self.deadzone_rad, self.fraction)

    def reference(self, rotation, angular_velocity, base_rotation, base_angular_velocity,
                  waist_load, time_s):
        axis, sin_tilt, tilt = _pelvis_tilt(base_rotation)
        excess = tilt - self.deadzone_rad
        if excess <= 0.0 or sin_tilt < 1e-9:
            return rotation, angular_velocity
        return _tilted(rotation, axis, sin_tilt, excess, self.fraction), angular_velocity


@dataclass
class WaistGatedTorso:
    """``follow-pelvis`` engaged by a saturated waist, held while the pelvis is beyond the dead
    zone. Stateful: one instance per controller.

    The module docstring gives the rule in full.

    Attributes:
        deadzone_rad, fraction: as :class:`FollowPelvisTorso`'s.
        waist_load_fraction: the share of its torque limit some waist joint must reach to
            engage the rule (0-1].
        hold_s: how long after the waist's last saturation the pelvis beyond the dead zone
            still engages the rule [s].
    """

    name: ClassVar[str] = "waist-gated"
    deadzone_rad: float = 0.2
    fraction: float = 1.0
    waist_load_fraction: float = 0.95
    hold_s: float = 1.0
    engaged: bool = field(default=False, init=False, compare=False)
    last_saturation_s: float = field(default=-math.inf, init=False, compare=False)
    _last_time_s: float = field(default=-math.inf, init=False, compare=False, repr=False)

    def __post_init__(self) -> None:
        _refuse_non_numbers(self)
        _check_follow_options(self.deadzone_rad, self.fraction)
        if not (math.isfinite(self.waist_load_fraction) and 0.0 < self.waist_load_fraction <= 1.0):
            raise ConfigError(f"the waist load that engages the torso rule must be a fraction "
                              f"in (0, 1] of the limit, got {self.waist_load_fraction!r}")
        if not (math.isfinite(self.hold_s) and self.hold_s >= 0.0):
            raise ConfigError(f"the torso rule's hold after a waist saturation must be >= 0 s, "
                              f"got {self.hold_s!r}")

    def reference(self, rotation, angular_velocity, base_rotation, base_angular_velocity,
                  waist_load, time_s):
        if time_s < self._last_time_s:  # a new run: nothing of the last one's is held
            self.engaged, self.last_saturation_s = False, -math.inf
        self._last_time_s = time_s
        if waist_load >= self.waist_load_fraction:
            self.last_saturation_s = time_s
        axis, sin_tilt, tilt = _pelvis_tilt(base_rotation)
        excess = tilt - self.deadzone_rad
        if excess <= 0.0:
            self.engaged = False
            return rotation, angular_velocity
        if time_s - self.last_saturation_s <= self.hold_s:
            self.engaged = True
        if not self.engaged or sin_tilt < 1e-9:
            return rotation, angular_velocity
        return _tilted(rotation, axis, sin_tilt, excess, self.fraction), angular_velocity


_REGISTRY = StrategyRegistry("torso reference", {"world": WorldTorso,
                                                 "follow-pelvis": FollowPelvisTorso,
                                                 "waist-gated": WaistGatedTorso},
                             members=("name", "reference"))


def available() -> list[str]:
    """The torso reference rules' names."""
    return _REGISTRY.available()


def torso_reference_options(name: str) -> tuple[str, ...]:
    """The options the torso reference rule of that name takes."""
    return _REGISTRY.options(name)


def torso_reference_registry() -> StrategyRegistry:
    """The registry of the torso reference rules (names, options, defaults)."""
    return _REGISTRY


def register_torso_reference(name: str, cls: type) -> None:
    """Add a torso reference rule: ``cls`` a dataclass implementing
    :class:`TorsoReference` (its fields the options), chosen as ``swc.torso=name``."""
    _REGISTRY.register(name, cls)


def make_torso_reference(name: str, /, **options) -> TorsoReference:
    """The torso reference rule of that name (options: its dataclass fields)."""
    return _REGISTRY.make(name, **options)
