"""Gain sets. Defaults are the paper's (Sec. V-A) unless marked as a qpforce extension."""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from ..checks import is_real
from ..errors import ConfigError
from .settings import known_fields


def _per_axis(gain) -> np.ndarray:
    """``gain`` (a number or 3) as a (3,) float array; TypeError or ValueError for anything
    else ("1", True and None are no gains, nor is a list holding one)."""
    if isinstance(gain, np.ndarray):
        if gain.dtype.kind not in "fiu":
            raise TypeError
    elif not all(is_real(x) for x in (gain if isinstance(gain, (tuple, list)) else (gain,))):
        raise TypeError
    return np.broadcast_to(np.asarray(gain, dtype=float), (3,)).copy()


def _finite_nonnegative(per_axis: np.ndarray) -> bool:
    return all(0.0 <= v < math.inf for v in per_axis.tolist())


def _read_only(gain, name: str) -> np.ndarray:
    """``gain`` per axis, read-only; a ConfigError for a gain that is not a finite number
    >= 0 (a PDGains built directly, not through :meth:`PDGains.checked`, is checked here, at
    its first use)."""
    try:
        out = _per_axis(gain)
    except (TypeError, ValueError):
        raise ConfigError(f"PDGains {name} must be a number or 3 numbers, e.g. 1000.0 or "
                          f"(1000.0, 1000.0, 5000.0), got {gain!r}") from None
    if not _finite_nonnegative(out):
        raise ConfigError(f"PDGains {name} must be finite and >= 0 on every axis (a negative "
                          f"gain pushes away from the reference), got {gain!r}")
    out.flags.writeable = False
    return out


@known_fields
@dataclass(frozen=True)
class PDGains:
    """A diagonal PD pair; scalars apply to every axis."""

    @classmethod
    def checked(cls, pair, what: str) -> PDGains:
        """``pair`` = (K_P, K_D), each a number or 3 numbers (per axis), all finite and >= 0;
        a ``ConfigError`` naming ``what`` otherwise."""
        try:
            kp, kd = pair
            per_axis = [_per_axis(g) for g in (kp, kd)]
        except (TypeError, ValueError):
            raise ConfigError(f"{what} must be (K_P, K_D), each a number or 3 numbers, e.g. "
                              f"[3000, 60], got {pair!r}") from None
        if not all(_finite_nonnegative(g) for g in per_axis):
            raise ConfigError(f"{what} must be finite and >= 0, got {pair!r}")
        return cls(kp, kd)

    kp: float | tuple[float, float, float]
    kd: float | tuple[float, float, float]

    @cached_property
    def kp_per_axis(self) -> np.ndarray:
        """K_P per axis (3,), read-only (computed once; for the per-tick terms)."""
        return _read_only(self.kp, "kp")

    @cached_property
    def kd_per_axis(self) -> np.ndarray:
        """K_D per axis (3,), read-only."""
        return _read_only(self.kd, "kd")

    @cached_property
    def neg_kp_per_axis(self) -> np.ndarray:
        """-K_P per axis (3,), read-only: the per-tick PD's -K_P e without negating each tick."""
        out = -self.kp_per_axis
        out.flags.writeable = False
        return out

    @property
    def kp_vector(self) -> np.ndarray:
        """K_P per axis (3,), a fresh copy."""
        return self.kp_per_axis.copy()

    @property
    def kd_vector(self) -> np.ndarray:
        """K_D per axis (3,), a fresh copy."""
        return self.kd_per_axis.copy()


@known_fields
@dataclass(frozen=True)
class BalanceGains:
    """Gains of the balance controller.

    Attributes:
        com: CoM PD of eq. 23 [N/m, N s/m] per axis (x, y, z); paper: (100, 50) horizontal,
            (5000, 500) vertical.
        torso: torso attitude PD of eq. 24 [N m/rad, N m s/rad]; paper (1000, 10).
        heading: base yaw PD of eq. 19 [N m/rad, N m s/rad]; paper (1000, 10).
        base_attitude: base roll/pitch PD, a qpforce extension (the paper leaves the pelvis
            attitude uncontrolled; docs/design.md, base attitude) [N m/rad, N m s/rad].
    """

    com: PDGains = PDGains(kp=(100.0, 100.0, 5000.0), kd=(50.0, 50.0, 500.0))
    torso: PDGains = PDGains(kp=1000.0, kd=10.0)
    heading: PDGains = PDGains(kp=1000.0, kd=10.0)
    base_attitude: PDGains = PDGains(kp=400.0, kd=40.0)

    def __post_init__(self) -> None:
        for name in ("com", "torso", "heading", "base_attitude"):
            gains = getattr(self, name)
            if not isinstance(gains, PDGains):
                raise ConfigError(f"BalanceGains.{name} must be a PDGains, e.g. "
                                  f"PDGains(kp=1000.0, kd=10.0), got {gains!r}")
            PDGains.checked((gains.kp, gains.kd), f"BalanceGains.{name}")


PAPER_GAINS = BalanceGains()

#: Stiffer horizontal CoM gains for push recovery (a qpforce preset, not the paper's): for
#: Model I (75 kg, CoM 0.8 m, omega_0 = sqrt(g/h) = 3.5 rad/s) K_P ~ m omega_0^2 = 900 N/m and
#: K_D ~ 2 m omega_0 = 500 N s/m put the desired ZMP near the capture point, using the
#: support polygon the paper's compliant gains (100, 50) leave unused.
STIFF_GAINS = BalanceGains(com=PDGains(kp=(900.0, 900.0, 5000.0), kd=(500.0, 500.0, 500.0)))

GAIN_PRESETS = {"paper": PAPER_GAINS, "stiff": STIFF_GAINS}


def gains_for(robot, preset: str | None = None) -> BalanceGains:
    """The gains of ``preset`` ("paper", "stiff"), or of the robot's own preset when None
    (a description's ``gains`` key; "paper" for Model I and Model II)."""
    return gain_preset(robot.spec.gain_preset if preset is None else preset)


def gain_preset(name: str) -> BalanceGains:
    """The gains of the preset ``name``; a ``ConfigError`` listing the presets otherwise."""
    from ..errors import ConfigError

    if not isinstance(name, str) or name not in GAIN_PRESETS:
        raise ConfigError(f"unknown gain preset {name!r}; valid: {sorted(GAIN_PRESETS)}")
    return GAIN_PRESETS[name]
