"""Where SWC puts the swing foot: placement strategies chosen by name.

``mirror`` is the paper's law (eq. 22): the swing foot's horizontal position is the stance
point mirrored through the CoM, Q_xy = 2 c_xy - P_xy, moving at 2 c'_xy. It conserves the
walking speed (Lyapunov, not asymptotic stability) and, after a push sideways, mirrors the
stance foot across the walking line: the legs cross.

``capture-point`` steps toward the instantaneous capture point of the linear inverted
pendulum, xi = c + c'/omega, omega = sqrt(g / h) (h: CoM height above the stance point):
a foot placed at xi brings the CoM to rest over it. The target is the mirror target while
the capture point stays within the stride plus the steady gait's lead (v_nominal / omega) of
the stance point; beyond that it moves from the mirror's to the capture point itself over the
next ``blend_m``, so a pushed step lands on the capture point when that is within reach.
Either way it is then kept within the leg's horizontal reach of the CoM and on the swing
foot's own side of the stance foot (at least ``min_width_m`` apart across the heading), so
lateral steps do not cross the legs.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple, Protocol

import numpy as np

from ..errors import ConfigError
from ..solvers.vectors import floats
from .gaf import GRAVITY_MPS2
from .strategy import StrategyRegistry


class SwingPlacement(NamedTuple):
    """A placement law's answer: the horizontal target (world, m), its velocity (m/s), and
    whether the law moved the target off the mirror law's (``SymmetricWalkingController.
    adapted`` keeps the last one)."""

    position_xy: np.ndarray
    velocity_xy: np.ndarray
    adapted: bool = False


class FootPlacement(Protocol):
    """A swing-foot placement law: horizontal target and its velocity (world, m, m/s)."""

    name: str

    def target(self, com: np.ndarray, com_velocity: np.ndarray, stance_xy: np.ndarray,
               lateral_sign: float, heading_rad: float, stride_m: float) -> SwingPlacement:
        """``com``, ``com_velocity`` (3,) world; ``stance_xy`` the stance point P (2,);
        ``lateral_sign`` +1 if the swing foot is the left one (its side is +y in the heading
        frame), -1 for the right; ``heading_rad`` the walking heading (yaw); ``stride_m``
        SWC's exchange distance dbar_xy now."""
        ...


@dataclass(frozen=True)
class MirrorPlacement:
    """Eq. 22: Q_xy = 2 c_xy - P_xy, Q'_xy = 2 c'_xy."""

    name: str = "mirror"

    def target(self, com, com_velocity, stance_xy, lateral_sign, heading_rad, stride_m):
        # Python floats: numpy's operations on the 2-vectors without their per-call cost
        (cx, cy), (vx, vy), (px, py) = floats(com, 2), floats(com_velocity, 2), \
            floats(stance_xy, 2)
        return SwingPlacement(np.array([2.0 * cx - px, 2.0 * cy - py]),
                              np.array([2.0 * vx, 2.0 * vy]))


@dataclass(frozen=True)
class CapturePointPlacement:
    """The mirror target, moved to the capture point when that lies beyond the mirror step's
    reach, within the leg's reach and without crossing the legs (module docstring).

    Attributes:
        max_reach_m: largest horizontal distance of the swing foot's target from the CoM [m]
            (Model I: 0.7 m legs at a 0.8 m CoM height, hips 0.08 m below it, reach about
            0.45 m with the knee still bent).
        min_width_m: the swing foot's target stays at least this far from the stance point
            across the heading, on its own side [m] (the feet are 0.11 m apart at rest).
        nominal_speed_mps: the fastest unperturbed walk: a capture point within
            ``stride + nominal_speed / omega`` of the stance point is the gait's own and left
            to the mirror law.
        blend_m: beyond that the target moves from the mirror's to the capture point over
            this distance of the capture point [m] (no jump at the threshold).
    """

    name: str = "capture-point"
    max_reach_m: float = 0.45
    min_width_m: float = 0.08
    nominal_speed_mps: float = 1.0
    blend_m: float = 0.1

    def __post_init__(self) -> None:
        if not (np.isfinite(self.max_reach_m) and self.max_reach_m > 0):
            raise ConfigError(f"max_reach_m must be > 0 [m], got {self.max_reach_m!r}")
        if not (np.isfinite(self.blend_m) and self.blend_m > 0):
            raise ConfigError(f"blend_m must be > 0 [m], got {self.blend_m!r}")
        if not (np.isfinite(self.min_width_m) and self.min_width_m >= 0):
            raise ConfigError(f"min_width_m must be >= 0 [m], got {self.min_width_m!r}")

    @staticmethod
    def capture_point(com: np.ndarray, com_velocity: np.ndarray, ground_z: float = 0.0
                      ) -> np.ndarray:
        """xi_xy = c_xy + c'_xy / omega, omega = sqrt(g / (c_z - ground_z)) [m]."""
        omega = np.sqrt(GRAVITY_MPS2 / max(float(com[2] - ground_z), 1e-3))
        return com[:2] + com_velocity[:2] / omega

    def target(self, com, com_velocity, stance_xy, lateral_sign, heading_rad, stride_m):
        mirror, mirror_velocity, _ = MirrorPlacement().target(
            com, com_velocity, stance_xy, lateral_sign, heading_rad, stride_m)
        xi = self.capture_point(com, com_velocity)
        # the capture point beyond what the mirror step reaches (the stride from P, plus the
        # steady gait's own lead v / omega at the exchange): the target moves from the
        # mirror's to the capture point itself over the next blend_m
        omega = np.sqrt(GRAVITY_MPS2 / max(float(com[2]), 1e-3))
        excess_vector = xi - stance_xy
        distance = float(np.linalg.norm(excess_vector))
        lead = stride_m + self.nominal_speed_mps / omega
        share = min(max((distance - lead) / self.blend_m, 0.0), 1.0)
        adapted = share > 0.0
        target = mirror + share * (xi - mirror)
        # within reach of the CoM
        offset = target - com[:2]
        reach = float(np.linalg.norm(offset))
        if reach > self.max_reach_m:
            target = com[:2] + offset * (self.max_reach_m / reach)
        # on the swing foot's own side of the stance point, across the heading
        lateral_axis = np.array([-np.sin(heading_rad), np.cos(heading_rad)])
        across = float((target - stance_xy) @ lateral_axis) * lateral_sign
        if across < self.min_width_m:
            target = target + (self.min_width_m - across) * lateral_sign * lateral_axis
            adapted = True
        return SwingPlacement(target, mirror_velocity, adapted)


_REGISTRY = StrategyRegistry("foot placement", {"mirror": MirrorPlacement,
                                                "capture-point": CapturePointPlacement})


def available() -> list[str]:
    return _REGISTRY.available()


def make_placement(name: str, **options) -> FootPlacement:
    """The placement strategy of that name (options: its dataclass fields)."""
    return _REGISTRY.make(name, **options)
