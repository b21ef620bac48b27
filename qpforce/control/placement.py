"""Where SWC puts the swing foot: placement strategies chosen by name.

``mirror`` is the paper's law (eq. 22): the swing foot's horizontal position is the stance
point mirrored through the CoM, Q_xy = 2 c_xy - P_xy, moving at 2 c'_xy. It conserves the
walking speed (Lyapunov, not asymptotic stability) and, after a push sideways, mirrors the
stance foot across the walking line: the legs cross.

``capture-point`` steps toward the instantaneous capture point of the linear inverted
pendulum, xi = c + c'/omega, omega = sqrt(g / h) (h: CoM height above the stance point):
a foot placed at xi brings the CoM to rest over it. The target is the mirror target while
the capture point stays within the stride plus the steady gait's lead (v_nominal / omega) of
the stance point; beyond that it moves from the mirror's to the capture point over the next
``blend_m`` (to ``overshoot_m`` beyond it, away from the CoM: the capture point runs on while
the foot is on its way and while the support changes hands), so a pushed step lands on the
capture point when that is within reach.
Either way it is then kept within the leg's horizontal reach of the CoM and on the swing
foot's own side of the stance foot (at least ``min_width_m`` apart across the heading), so
lateral steps do not cross the legs. A push toward the stance foot's side then leaves the
capture point beyond the stance sole's outer edge, where no step of the swing foot reaches it
without crossing: the law answers ``step_now``, and SWC lands the swing foot beside the stance
foot at once and hands it the support, so that the outer foot, lifted next, steps out toward
the capture point (a crossing-free catch in two steps). That outer step is the catch's
(``catching``): its target goes to the capture point (``catch_share`` of the way from the
mirror's) even when the capture point lies within the mirror step's reach, as it does at
speed, where the forward lead hides a lateral one (the mirror step keeps the lateral
velocity). While the capture point lies outward of the stance foot's centre (never in the
unpushed gaits), the law also asks the stance phase for a lateral acceleration
(:meth:`CapturePointPlacement.stance_acceleration`):
the divergent-component law that puts the ZMP beyond the capture point, so that a foot landed
on it stops the CoM over it instead of letting it run on (the driven walk's CoP otherwise
stays under the CoM, clipped to the sole's nearest edge).
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import ClassVar, NamedTuple, Protocol

import numpy as np

from ..errors import ConfigError
from ..solvers.vectors import floats
from .gaf import GRAVITY_MPS2
from .strategy import StrategyRegistry


class SwingPlacement(NamedTuple):
    """A placement law's answer: the horizontal target (world, m), its velocity (m/s), and
    whether the law moved the target off the mirror law's (``SymmetricWalkingController.
    adapted`` keeps the last one), and whether the swing foot should land now and take the
    support (``step_now``: the stance foot cannot hold the capture point and no crossing-free
    step of the swing foot reaches it; SWC then lowers the target to the ground and exchanges
    at touchdown without waiting for the stride)."""

    position_xy: np.ndarray
    velocity_xy: np.ndarray
    adapted: bool = False
    step_now: bool = False


class FootPlacement(Protocol):
    """A swing-foot placement law: horizontal target and its velocity (world, m, m/s)."""

    name: str

    def target(self, com: np.ndarray, com_velocity: np.ndarray, stance_xy: np.ndarray,
               lateral_sign: float, heading_rad: float, stride_m: float,
               stance_sites_xy: np.ndarray | None = None,
               catching: bool = False) -> SwingPlacement:
        """``com``, ``com_velocity`` (3,) world; ``stance_xy`` the stance point P (2,);
        ``lateral_sign`` +1 if the swing foot is the left one (its side is +y in the heading
        frame), -1 for the right; ``heading_rad`` the yaw of the frame "across" is measured
        in (SWC gives the pelvis's, in which the legs cross); ``stride_m``
        SWC's exchange distance dbar_xy now; ``stance_sites_xy`` the stance sole's
        contact sites (world, m, x and y of (n, 2) or (n, 3); None: the sole taken as the
        point P); ``catching``: this swing is the outer step of a crossing-free catch (the
        support was handed over at a ``step_now`` touchdown)."""
        ...

    @property
    def brakes(self) -> bool:
        """Whether :meth:`stance_acceleration` may answer an acceleration."""
        ...

    @property
    def leads_every_step(self) -> bool:
        """Whether SWC tracks every step of this law through a PD target bounded to
        ``SWCConfig.adapted_swing_lead_m`` ahead of the swing foot, not only the targets the
        law adapted (``SwingPlacement.adapted``)."""
        ...

    def stance_acceleration(self, com: np.ndarray, com_velocity: np.ndarray,
                            stance_xy: np.ndarray, lateral_sign: float, heading_rad: float
                            ) -> np.ndarray | None:
        """A CoM acceleration (world, m/s^2, (3,)) the law asks of the stance phase, added to
        the GAF as m c''_ref; None: nothing (the arguments as :meth:`target`'s)."""
        ...


@dataclass(frozen=True)
class MirrorPlacement:
    """Eq. 22: Q_xy = 2 c_xy - P_xy, Q'_xy = 2 c'_xy."""

    name: ClassVar[str] = "mirror"

    def target(self, com, com_velocity, stance_xy, lateral_sign, heading_rad, stride_m,
               stance_sites_xy=None, catching=False):
        # Python floats: numpy's operations on the 2-vectors without their per-call cost
        (cx, cy), (vx, vy), (px, py) = floats(com, 2), floats(com_velocity, 2), \
            floats(stance_xy, 2)
        return SwingPlacement(np.array([2.0 * cx - px, 2.0 * cy - py]),
                              np.array([2.0 * vx, 2.0 * vy]))

    brakes: ClassVar[bool] = False
    """The mirror law asks nothing of the stance phase (:meth:`stance_acceleration`)."""
    leads_every_step: ClassVar[bool] = False
    """The paper's swing PD pulls toward the mirror target itself (eq. 14, 22)."""

    def stance_acceleration(self, com, com_velocity, stance_xy, lateral_sign, heading_rad):
        """None: the mirror law leaves the stance phase to the balance layer."""
        return None


@dataclass(frozen=True)
class CapturePointPlacement:
    """The mirror target, moved toward the capture point when that lies beyond the mirror
    step's reach, within the leg's reach and without crossing the legs; a step now and a
    lateral stance-phase brake when the stance sole cannot hold it.

    The module docstring gives the law in full.

    Attributes:
        max_reach_m: largest horizontal distance of the swing foot's target from the CoM [m]
            (Model I: 0.7 m legs at a 0.8 m CoM height, hips 0.08 m below it, reach about
            0.45 m with the knee still bent).
        min_width_m: the swing foot's target stays at least this far from the stance point
            across the heading, on its own side [m] (the feet are 0.11 m apart at rest; the
            soles 0.10 m wide, so they may overlap by 2 cm: self-collision is off).
        nominal_speed_mps: the fastest unperturbed walk: a capture point within
            ``stride + nominal_speed / omega`` of the stance point is the gait's own and left
            to the mirror law.
        blend_m: beyond that the target moves from the mirror's toward the capture point
            (``overshoot_m`` beyond it) over this distance of the capture point [m] (no jump
            at the threshold).
        step_now_margin_m: ``step_now`` when the capture point lies more than this beyond
            the stance sole's outer edge across the heading (the edge away from the swing
            foot) [m]; inf: never (the exchange waits for the stride, as the mirror law's).
        brake_gain: k of :meth:`stance_acceleration` (0: no stance-phase brake).
        overshoot_m: an adapted target lies this far beyond the capture point, away from
            the CoM [m].
        catch_share: the outer step of a crossing-free catch (``catching``) goes at least
            this share of the way from the mirror's target to the adapted goal
            (``overshoot_m`` beyond the capture point) (0..1; 0: the blend alone decides, as
            for any step).
    """

    name: ClassVar[str] = "capture-point"
    max_reach_m: float = 0.45
    min_width_m: float = 0.08
    nominal_speed_mps: float = 1.0
    blend_m: float = 0.1
    step_now_margin_m: float = 0.0
    brake_gain: float = 1.0
    overshoot_m: float = 0.1
    catch_share: float = 1.0

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name != "name" and (isinstance(value, bool) or not isinstance(
                    value, (int, float, np.integer, np.floating))):
                raise ConfigError(f"capture-point option {f.name} must be a number, got "
                                  f"{value!r}")
        if not (np.isfinite(self.nominal_speed_mps) and self.nominal_speed_mps >= 0):
            raise ConfigError(f"nominal_speed_mps must be a finite speed >= 0 [m/s], got "
                              f"{self.nominal_speed_mps!r}")
        if not (np.isfinite(self.max_reach_m) and self.max_reach_m > 0):
            raise ConfigError(f"max_reach_m must be > 0 [m], got {self.max_reach_m!r}")
        if not (np.isfinite(self.blend_m) and self.blend_m > 0):
            raise ConfigError(f"blend_m must be > 0 [m], got {self.blend_m!r}")
        if not (np.isfinite(self.min_width_m) and self.min_width_m >= 0):
            raise ConfigError(f"min_width_m must be >= 0 [m], got {self.min_width_m!r}")
        if not (np.isfinite(self.brake_gain) and self.brake_gain >= 0):
            raise ConfigError(f"brake_gain must be a finite number >= 0 (0: no brake), got "
                              f"{self.brake_gain!r}")
        if not (np.isfinite(self.overshoot_m) and self.overshoot_m >= 0):
            raise ConfigError(f"overshoot_m must be a finite length >= 0 [m], got "
                              f"{self.overshoot_m!r}")
        if not (0.0 <= self.catch_share <= 1.0):
            raise ConfigError(f"catch_share must be a share in [0, 1] (0: a catch's outer step "
                              f"is adapted as any step), got {self.catch_share!r}")
        if not (self.step_now_margin_m >= 0):  # inf allowed (never), NaN not
            raise ConfigError(f"step_now_margin_m must be >= 0 [m] (inf: never step at once), "
                              f"got {self.step_now_margin_m!r}")
        if self.min_width_m >= self.max_reach_m:  # the width is kept after the reach
            raise ConfigError(f"min_width_m {self.min_width_m!r} m must be below max_reach_m "
                              f"{self.max_reach_m!r} m: the width from the stance point is "
                              f"kept after the reach from the CoM, so with the CoM over the "
                              f"stance foot every target would lie beyond the reach; give a "
                              f"smaller min_width_m or a larger max_reach_m")

    @staticmethod
    def capture_point(com: np.ndarray, com_velocity: np.ndarray, ground_z: float = 0.0
                      ) -> np.ndarray:
        """xi_xy = c_xy + c'_xy / omega, omega = sqrt(g / (c_z - ground_z)) [m]."""
        return com[:2] + com_velocity[:2] / _omega(com, ground_z)

    def target(self, com, com_velocity, stance_xy, lateral_sign, heading_rad, stride_m,
               stance_sites_xy=None, catching=False):
        mirror, mirror_velocity, _, _ = MirrorPlacement().target(
            com, com_velocity, stance_xy, lateral_sign, heading_rad, stride_m)
        xi = self.capture_point(com, com_velocity)
        # the capture point beyond what the mirror step reaches (the stride from P, plus the
        # steady gait's own lead v / omega at the exchange): the target moves from the
        # mirror's toward it (overshoot_m beyond) over the next blend_m
        omega = _omega(com)
        distance = float(np.linalg.norm(xi - stance_xy))
        lead = stride_m + self.nominal_speed_mps / omega
        lateral_axis = np.array([-np.sin(heading_rad), np.cos(heading_rad)])
        # the capture point beyond the stance sole's outer edge: the swing foot goes to the
        # crossing-free point nearest to it (beside the stance foot, the clamps below) at once
        step_now = self.step_now_margin_m < np.inf and self.beyond_outer_edge_m(
            xi, stance_xy, stance_sites_xy, _outward(heading_rad, lateral_sign)) \
            > self.step_now_margin_m
        share = 1.0 if step_now else min(max((distance - lead) / self.blend_m, 0.0), 1.0)
        if catching:  # the catch's outer step: to the capture point, whatever the lead
            share = max(share, self.catch_share)
        adapted = share > 0.0
        goal = xi
        if self.overshoot_m > 0.0:  # beyond the capture point, away from the CoM
            away = xi - com[:2]
            length = float(np.linalg.norm(away))
            if length > 1e-9:
                goal = xi + away * (self.overshoot_m / length)
        target = mirror + share * (goal - mirror)
        # within reach of the CoM
        offset = target - com[:2]
        reach = float(np.linalg.norm(offset))
        if reach > self.max_reach_m:
            target = com[:2] + offset * (self.max_reach_m / reach)
        # on the swing foot's own side of the stance point, across the heading
        across = float((target - stance_xy) @ lateral_axis) * lateral_sign
        if across < self.min_width_m:
            target = target + (self.min_width_m - across) * lateral_sign * lateral_axis
            adapted = True
        return SwingPlacement(target, mirror_velocity, adapted, step_now)

    @property
    def brakes(self) -> bool:
        """Whether :meth:`stance_acceleration` may ask the stance phase for an acceleration
        (the controller must then add m c''_ref to the GAF)."""
        return self.brake_gain > 0.0

    leads_every_step: ClassVar[bool] = True
    """Every step's pull is bounded, not only an adapted one's: a step that keeps the mirror
    target after an adapted or clamped one started 0.15 m across from it (the CoM no
    longer midway between the feet), and the swing PD's unbounded pull rolled the pelvis."""

    def stance_acceleration(self, com: np.ndarray, com_velocity: np.ndarray,
                            stance_xy: np.ndarray, lateral_sign: float, heading_rad: float
                            ) -> np.ndarray | None:
        """The stance phase's lateral capture brake (world, m/s^2, (3,)), None when the
        capture point xi is not outward of the stance point P: with u the unit vector across
        the heading away from the swing foot's side and e = (xi - P) . u > 0, the ZMP wanted
        at z = P + (1 + k) e u along u (k = ``brake_gain``), which the LIP's
        c'' = omega^2 (c - z) gives as a = omega^2 ((c - P) . u - (1 + k) e) u; then
        xi' = omega (xi - z) = -k omega e: the capture point returns to P (the balance layer
        truncates z to the sole, and beyond its edge ``step_now`` takes over)."""
        if self.brake_gain <= 0.0:
            return None
        outward = _outward(heading_rad, lateral_sign)
        omega = _omega(com)
        xi = self.capture_point(com, com_velocity)
        e = float((xi - stance_xy) @ outward)
        if not e > 0.0:
            return None
        a = omega * omega * (float((com[:2] - stance_xy) @ outward) - (1.0 + self.brake_gain) * e)
        return np.array([a * outward[0], a * outward[1], 0.0])

    @staticmethod
    def beyond_outer_edge_m(point_xy: np.ndarray, stance_xy: np.ndarray,
                            stance_sites_xy: np.ndarray | None, outward: np.ndarray) -> float:
        """How far ``point_xy`` lies beyond the stance sole along the unit vector ``outward``
        (horizontal, world): (point - P) . u - max_i (s_i - P) . u over the sole's sites s_i
        (none: the sole is the point P) [m]; negative inside the edge."""
        sites = None if stance_sites_xy is None else np.atleast_2d(stance_sites_xy)
        edge = 0.0 if sites is None or sites.shape[0] == 0 else \
            float(np.max((sites[:, :2] - stance_xy) @ outward))
        return float((point_xy - stance_xy) @ outward) - edge


def _omega(com: np.ndarray, ground_z: float = 0.0) -> float:
    """The linear inverted pendulum's omega = sqrt(g / (c_z - ground_z)) [1/s] (the height
    floored at 1 mm)."""
    return np.sqrt(GRAVITY_MPS2 / max(float(com[2] - ground_z), 1e-3))


def _outward(heading_rad: float, lateral_sign: float) -> np.ndarray:
    """The horizontal unit vector across the heading away from the swing foot's side (the
    swing foot on the left, ``lateral_sign`` +1: the heading frame's -y)."""
    return np.array([np.sin(heading_rad), -np.cos(heading_rad)]) * lateral_sign


_REGISTRY = StrategyRegistry("foot placement", {"mirror": MirrorPlacement,
                                                "capture-point": CapturePointPlacement},
                             members=("name", "target", "brakes", "leads_every_step",
                                      "stance_acceleration"))


def available() -> list[str]:
    return _REGISTRY.available()


def placement_registry() -> StrategyRegistry:
    """The registry of the placement laws (names, options, defaults)."""
    return _REGISTRY


def register_placement(name: str, cls: type) -> None:
    """Add a placement law: ``cls`` a dataclass implementing :class:`FootPlacement`
    (its fields the options), chosen as ``swc.placement=name``; docs/extending.md."""
    _REGISTRY.register(name, cls)


def make_placement(name: str, /, **options) -> FootPlacement:
    """The placement strategy of that name (options: its dataclass fields)."""
    return _REGISTRY.make(name, **options)
