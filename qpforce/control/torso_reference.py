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
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

import numpy as np
import pinocchio as pin

from ..errors import ConfigError
from .strategy import StrategyRegistry


class TorsoReference(Protocol):
    """A torso reference rule: the attitude (3, 3) and angular velocity (3,) asked of the
    torso (world frame, rad/s) from the scenario's and the pelvis's."""

    name: str

    def reference(self, rotation: np.ndarray, angular_velocity: np.ndarray,
                  base_rotation: np.ndarray, base_angular_velocity: np.ndarray
                  ) -> tuple[np.ndarray, np.ndarray]:
        """``rotation``, ``angular_velocity``: the scenario's torso reference;
        ``base_rotation``, ``base_angular_velocity``: the pelvis's measured attitude and
        angular velocity (world)."""
        ...


@dataclass(frozen=True)
class WorldTorso:
    """Eq. 24's reference as given: the torso held at the scenario's attitude in the world."""

    name: str = "world"

    def reference(self, rotation, angular_velocity, base_rotation, base_angular_velocity):
        return rotation, angular_velocity


@dataclass(frozen=True)
class FollowPelvisTorso:
    """The scenario's reference tilted with the pelvis beyond a dead zone (module docstring).

    Attributes:
        deadzone_rad: the pelvis tilt (the angle of its z axis from the vertical) below which
            the reference is the scenario's [rad].
        fraction: the share of the tilt beyond the dead zone the reference follows (0-1).
    """

    name: str = "follow-pelvis"
    deadzone_rad: float = 0.2
    fraction: float = 1.0

    def __post_init__(self) -> None:
        if not (math.isfinite(self.deadzone_rad) and 0.0 <= self.deadzone_rad < math.pi):
            raise ConfigError(f"the torso dead zone must be in [0, pi) rad, got "
                              f"{self.deadzone_rad!r}")
        if not (math.isfinite(self.fraction) and 0.0 <= self.fraction <= 1.0):
            raise ConfigError(f"the torso follow fraction must be in [0, 1], got "
                              f"{self.fraction!r}")

    def reference(self, rotation, angular_velocity, base_rotation, base_angular_velocity):
        z_base = base_rotation[:, 2]
        axis = np.array([-z_base[1], z_base[0], 0.0])  # e_z x z_base: |axis| = sin(tilt)
        sin_tilt = float(np.linalg.norm(axis))
        excess = math.atan2(sin_tilt, float(z_base[2])) - self.deadzone_rad
        if excess <= 0.0 or sin_tilt < 1e-9:
            return rotation, angular_velocity
        tilt = pin.exp3(axis * (self.fraction * excess / sin_tilt))
        return tilt @ rotation, angular_velocity


_REGISTRY = StrategyRegistry("torso reference", {"world": WorldTorso,
                                                 "follow-pelvis": FollowPelvisTorso})


def make_torso_reference(name: str, **options) -> TorsoReference:
    """The torso reference rule of that name (options: its dataclass fields)."""
    return _REGISTRY.make(name, **options)
