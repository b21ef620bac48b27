"""Symmetric Walking Control (Sec. IV, eq. 22): an invariance controller on top of the
balance controller.

The swing foot is held horizontally symmetric to the stance point P with respect to the CoM,
r_Q,xy = -r_P,xy (vectors from the CoM), i.e. Q_xy = 2 c_xy - P_xy, and its height follows a
clearance function of the foot distance d_xy that is zero at the stride: z_Q = z_P + zbar(d)
(eq. 22's third row with its z sign misprint fixed: the swing foot is *above* the ground). The
support is exchanged when d_xy >= dbar_xy, the swing foot is down and the CoM moves away from
P. Following docs/design.md (SWC geometry): P is the stance sole centre (not the truncated
ZMP), d_xy is taken with the nominal lateral half-separation removed, the landing velocity is
shaped, and the stance set is gated by contact. The horizontal placement is a strategy chosen
by name (:mod:`qpforce.control.placement`; the paper's mirror law by default).
"""

from __future__ import annotations

import math
import time
import warnings
from dataclasses import dataclass, fields
from typing import ClassVar

import numpy as np
from numba import njit

from ..checks import expect_type, is_real, sorted_pairs
from ..errors import ConfigError, UnknownNameError
from ..solvers.vectors import floats
from .balance import BalanceController, BalanceReference
from .floating import FloatingPointTarget
from .gaf import GRAVITY_MPS2
from .gains import PDGains
from .placement import FootPlacement, SwingPlacement, make_placement
from .settings import known_fields, validate_settings
from .state import RobotState, time_and_flags
from .torso_reference import TorsoReference, make_torso_reference, torso_reference_options
from .torso_reference import available as torso_rules


@njit(cache=True)
def _hypot(x: float, y: float) -> float:
    """C's hypot (as ``np.hypot``; Python's ``math.hypot`` rounds differently)."""
    return math.hypot(x, y)


@njit(cache=True)
def centroid(points: np.ndarray, start: int, stop: int) -> np.ndarray:
    """The mean of rows ``start:stop`` of ``points`` (n, 3): numpy's ``sum(axis=0) / n``
    (the rows added one after the other), compiled."""
    total = points[start].copy()
    for r in range(start + 1, stop):
        total += points[r]
    return total / (stop - start)


_ZERO3 = np.zeros(3)
_ZERO3.flags.writeable = False

EXCHANGE_RULES = ("away-from-stance", "toward-swing")
"""The exchange's direction tests (:attr:`SWCConfig.exchange`)."""
LANDING_RULES = ("horizontal", "soft")
"""Which target velocities the landing brake scales (:attr:`SWCConfig.landing`)."""


@known_fields
@dataclass(frozen=True)
class SWCConfig:
    """SWC parameters; the defaults are the shipped gait, :meth:`paper_eq22` the paper's.

    Attributes:
        stride_m: dbar_xy, the exchange distance (paper 0.15 m fixed; may vary with speed,
            footnote 5).
        clearance_m: swing height at d_xy = 0; zbar(d) = clearance (1 - d / dbar), >= 0.
        lateral_half_separation_m: nominal lateral offset of a foot from the walking line,
            removed from the lateral distance before comparing with the stride.
        touchdown_height_m: the swing foot counts as down below this height (or when its
            contact flag is set).
        swing_gains: eq. 14 PD for the swing foot [N/m, N s/m], scalars or per world axis
            (x, y, z). The vertical axis is twice as stiff as the horizontal ones: with
            (3000, 60) on every axis the foot hovered 3-5 cm above a zero-clearance target for
            up to 0.15 s at speed, the exchange (which waits for touchdown) came late and the
            CoM ran on; a stiffer horizontal PD instead pulls the pelvis over (its reaction).
        landing_brake: the mirrored target velocity 2 c' is scaled down to 0 as the
            clearance goes to 0, over this fraction of the clearance (landing-velocity
            shaping); with ``landing="soft"`` the clearance's descent d zbar/dt too.
        landing: which of the target's velocities the landing brake scales, by name
            (:data:`LANDING_RULES`): ``horizontal`` (the mirrored velocity only; what the
            paper's conditions use) or ``soft`` (also the descent). Unbraked, the descent is
            (clearance / stride) x dd/dt, 0.8 m/s at 1 m/s, until the foot meets the floor:
            on the realistic plant the impact bounced the foot and, with the lateral
            velocity after a side push, spun the body.
        exchange_transition_s: double-support blend at an exchange [s].
        stride_time_s: footnote 5, the stride grows with speed: dbar = |c'_xy| * this,
            between ``stride_m`` and ``max_stride_m`` (0: fixed stride).
        max_stride_m: upper bound of the speed-dependent stride [m].
        clearance_from_foot: take d of the clearance from the swing foot itself as well as
            from its target (see :meth:`SymmetricWalkingController.swing_target`).
        clearance_from_exchange: in the first half of a step (the CoM still approaching P),
            measure the clearance against the feet's distance at the exchange instead of the
            stride, so that a late exchange (feet further apart than the stride) lifts the new
            swing foot at once instead of dragging it along the ground at zero clearance
            (the drag's reaction pitched the pelvis forward by up to 0.6 rad every step in
            the driven walk, and the drag sped the gait up to 1 m/s; at 1 m/s it made the
            QP distributors fall or stall). On in both walking scenarios.
        compensate_swing_force: add the swing foot's interaction force to the GAF (eq. 15),
            so that the ground, not the CoM, supplies it. Not while the placement law brakes
            the stance phase (:meth:`~qpforce.control.placement.FootPlacement.
            stance_acceleration`): the brake asks the ground for the whole body's
            deceleration, and the swing foot's pull toward the capture point, compensated,
            took it back (the brake's 234 N of lateral force became 22 N in the GAF).
        adapted_swing_lead_m: a target the placement law moved off the mirror's (``adapted``),
            and every target of a law that ``leads_every_step`` (``capture-point``),
            is tracked through a PD target at most this far ahead of the swing foot,
            horizontally, re-planned every tick: the pull stays under K_P x lead (300 N at
            the default gains) instead of the hip motors saturating on a 0.4 m jump of the
            target, whose reaction spun the new stance foot about the vertical [m]; 0: no
            bound (the target itself). The mirror law never adapts.
        exchange: the exchange's direction test, by name (:data:`EXCHANGE_RULES`):
            ``away-from-stance`` (eq. 22 as printed: the CoM moves away from P) or
            ``toward-swing`` (also toward the swing foot Q). After a side push at speed the
            CoM moves away from P sideways while it still approaches P along the walk; the
            printed test then handed the support to the foot behind the CoM, which ran away
            from it, and the foot ahead, never lifted, took the support back 0.1 s later.
        placement: the swing foot's horizontal placement law, by name
            (:mod:`qpforce.control.placement`): ``mirror`` (the paper's eq. 22) or ``capture-point``
            (step adaptation: toward the capture point, within reach, legs not crossing).
        placement_options: the placement law's options (its dataclass fields), as
            ``{"name": value}`` or ``((name, value), ...)``, e.g. ``--set
            'swc.placement_options={"brake_gain": 2}'``; kept as sorted pairs.
        torso: what the torso PD (eq. 24) is asked while walking, by name
            (:mod:`qpforce.control.torso_reference`): ``world`` (the scenario's attitude in
            the world frame, the paper's; what the paper's conditions use) or
            ``follow-pelvis`` (tilted with the pelvis by ``torso_follow_fraction`` of its tilt
            beyond ``torso_deadzone_rad``, so that after a hard push the HAT shares the swing
            hip's reaction instead of the 7.5 kg pelvis taking it alone) or ``waist-gated``
            (``follow-pelvis`` engaged while the pelvis is beyond the dead zone no later than
            ``torso_hold_s`` after a waist joint reached ``torso_waist_load_fraction`` of its
            torque limit, then held until the pelvis is back within it: the realistic
            default).
        torso_options: the torso rule's options (its dataclass fields), as
            ``placement_options``, e.g. ``--set 'swc.torso_options={"deadzone_rad": 0.3}'``
            (a rule of one's own takes its options only this way).
        torso_deadzone_rad: the follow rules' dead zone: the pelvis tilt below which the
            torso reference is the scenario's [rad].
        torso_follow_fraction: the follow rules' share of the tilt beyond the dead zone.
        torso_waist_load_fraction: ``waist-gated``'s engaging waist torque, a fraction of the
            limit.
        torso_hold_s: ``waist-gated``'s memory of a waist saturation [s].
    """

    stride_m: float = 0.20
    clearance_m: float = 0.08
    lateral_half_separation_m: float = 0.055
    touchdown_height_m: float = 0.01
    swing_gains: tuple[float | tuple[float, float, float],
                       float | tuple[float, float, float]] = ((3000.0, 3000.0, 6000.0),
                                                             (60.0, 60.0, 120.0))
    landing_brake: float = 0.3
    exchange_transition_s: float = 0.03
    compensate_swing_force: bool = True
    adapted_swing_lead_m: float = 0.1
    clearance_from_foot: bool = True
    stride_time_s: float = 0.2
    max_stride_m: float = 0.45
    clearance_from_exchange: bool = True
    exchange: str = "toward-swing"
    landing: str = "soft"
    placement: str = "mirror"
    placement_options: tuple[tuple[str, float], ...] = ()
    torso: str = "waist-gated"
    torso_options: tuple[tuple[str, float], ...] = ()
    torso_deadzone_rad: float = 0.2
    torso_follow_fraction: float = 1.0
    torso_waist_load_fraction: float = 0.95
    torso_hold_s: float = 1.0

    @classmethod
    def paper_eq22(cls, **overrides) -> SWCConfig:
        """Eq. 22 as printed (its z sign fixed): a fixed 0.15 m stride, 5 cm clearance taken
        from the target's distance alone (the defaults are the shipped gait: the stride growing
        with speed, 8 cm, the clearance also from the swing foot and from the exchange)."""
        return cls(**{"stride_m": 0.15, "clearance_m": 0.05, "stride_time_s": 0.0,
                      "clearance_from_foot": False, "clearance_from_exchange": False,
                      "exchange": "away-from-stance", "landing": "horizontal", "torso": "world",
                      **overrides})

    NONNEGATIVE: ClassVar[tuple[str, ...]] = (
        "stride_m", "clearance_m", "lateral_half_separation_m", "touchdown_height_m",
        "landing_brake", "exchange_transition_s", "stride_time_s", "max_stride_m",
        "torso_deadzone_rad", "torso_follow_fraction", "torso_waist_load_fraction",
        "torso_hold_s", "adapted_swing_lead_m")
    """The settings that cannot be negative (lengths, times, fractions)."""

    def __post_init__(self) -> None:
        validate_settings(self)
        if self.stride_m == 0:
            raise ConfigError("SWCConfig.stride_m must be > 0 m (dbar_xy, the exchange "
                              "distance: at 0 eq. 22's exchange test holds at every tick and "
                              f"the swing clearance is 0), got {self.stride_m!r}; the paper's is "
                              f"0.15 m")
        if self.landing_brake > 1:
            raise ConfigError(f"SWCConfig.landing_brake must be in [0, 1] (a fraction of the "
                              f"clearance over which the landing is braked; beyond 1 every "
                              f"step is braked from lift-off), got {self.landing_brake!r}")
        if self.stride_m > self.max_stride_m:
            raise ConfigError(f"SWCConfig.stride_m {self.stride_m:g} m exceeds max_stride_m "
                              f"{self.max_stride_m:g} m, which bounds every stride; give "
                              f"stride_m <= max_stride_m (or raise max_stride_m)")
        PDGains.checked(self.swing_gains, "SWCConfig.swing_gains")
        for name, example in (("placement_options", "brake_gain"),
                              ("torso_options", "deadzone_rad")):
            object.__setattr__(self, name, sorted_pairs(
                f"SWCConfig.{name}", getattr(self, name),
                f'{{"{example}": 2}} or (("{example}", 2),)', keyed=False,
                note=" (the last value would be taken silently)"))
        self.placement_law()  # a typed error for an unknown name or option, at once
        self.torso_rule()
        if self.exchange not in EXCHANGE_RULES:
            raise UnknownNameError(f"unknown SWC exchange rule {self.exchange!r}; "
                                   f"available: {', '.join(EXCHANGE_RULES)}")
        if self.landing not in LANDING_RULES:
            raise UnknownNameError(f"unknown SWC landing rule {self.landing!r}; "
                                   f"available: {', '.join(LANDING_RULES)}")

    _TORSO_OPTIONS = {"torso_deadzone_rad": "deadzone_rad", "torso_follow_fraction": "fraction",
                      "torso_waist_load_fraction": "waist_load_fraction",
                      "torso_hold_s": "hold_s"}
    """SWC's torso settings -> the torso reference rules' options."""

    def placement_law(self) -> FootPlacement:
        """The placement strategy :attr:`placement` names, with :attr:`placement_options`."""
        return make_placement(self.placement, **dict(self.placement_options))

    def torso_rule(self) -> TorsoReference:
        """The torso reference strategy :attr:`torso` names, with :attr:`torso_options` and
        the torso settings changed from their defaults (the shipped rules' own defaults are
        the same; a rule of one's own keeps its own); a torso setting changed for a rule that
        does not take it, or given both ways, is an error."""
        taken = torso_reference_options(self.torso)
        defaults = {f.name: f.default for f in fields(self)}
        options = dict(self.torso_options)
        for setting, option in self._TORSO_OPTIONS.items():
            value = getattr(self, setting)
            if value == defaults[setting]:
                continue
            if option not in taken:
                users = [n for n in torso_rules() if option in torso_reference_options(n)]
                raise ConfigError(f"swc.{setting} is an option of the torso rule(s) "
                                  f"{', '.join(users)}, not of {self.torso!r}")
            if option in options:
                raise ConfigError(f"the torso rule's {option} is given twice, as swc.{setting} "
                                  f"and in swc.torso_options: give it once")
            options[option] = value
        return make_torso_reference(self.torso, **options)


def _checked_placement(answer, law: str) -> SwingPlacement:
    """A placement law's answer that is not a :class:`SwingPlacement` (a law of one's own):
    as one if it is one in all but type, a ``ConfigError`` naming the law otherwise."""
    try:
        position, velocity, adapted, step_now = answer
        position = np.asarray(position, dtype=float).reshape(2)
        velocity = np.asarray(velocity, dtype=float).reshape(2)
    except (TypeError, ValueError):
        raise ConfigError(f"the foot placement {law!r}'s target() returned {answer!r:.80}, not "
                          f"a SwingPlacement (position_xy (2,) m, velocity_xy (2,) m/s, "
                          f"adapted, step_now) of qpforce.control.placement") from None
    return SwingPlacement(position, velocity, bool(adapted), bool(step_now))


def _check_walking_controller(balance, config, stance, swing, start_s, gain) -> None:
    """A ``ConfigError`` naming what a :class:`SymmetricWalkingController` is built from
    wrongly (each failed later: a KeyError at the first tick, an AttributeError, a float()
    ValueError, or a walk on one foot)."""
    expect_type(balance, BalanceController, "SWC's balance layer", "a BalanceController (or "
                "None for its geometry alone), e.g. BalanceController(robot, "
                "solvers.make('pinv'))", optional=True)
    expect_type(config, SWCConfig, "SWC's config", "an SWCConfig or None (the defaults), e.g. "
                "SWCConfig(stride_m=0.2)", optional=True)
    feet = balance.robot.foot_groups if balance is not None else None
    for name, group in (("stance", stance), ("swing", swing)):
        if not isinstance(group, str) or (feet is not None and group not in feet):
            raise ConfigError(f"SWC's {name} must be a foot group of the robot"
                              f"{': ' + ', '.join(feet) if feet is not None else ''}; got "
                              f"{group!r}")
    if stance == swing:
        raise ConfigError(f"SWC's stance and swing must be two feet, got {stance!r} for both")
    for name, value, low in (("start_s", start_s, -math.inf),
                             ("speed_integral_gain_N_per_m", gain, 0.0)):
        if not (is_real(value) and math.isfinite(value) and value >= low):
            bound = "a finite number >= 0 (0: no integral term)" if low == 0.0 \
                else "a finite time [s]"
            raise ConfigError(f"SWC's {name} must be {bound}, got {value!r}")


class SymmetricWalkingController:
    """Wraps a :class:`BalanceController`; ``compute`` has the same signature."""

    def __init__(self, balance: BalanceController, config: SWCConfig | None = None,
                 stance: str = "left_foot", swing: str = "right_foot", start_s: float = 0.0,
                 speed_integral_gain_N_per_m: float = 0.0):
        """``speed_integral_gain_N_per_m``: K_I of an integral term of the upper layer's
        speed loop (0: none), see :meth:`speed_integral_force`; ``stance``, ``swing``: two
        foot groups of the robot; ``balance`` None: the geometry alone (:meth:`stride`,
        :meth:`clearance`, ...), no ticks."""
        _check_walking_controller(balance, config, stance, swing, start_s,
                                  speed_integral_gain_N_per_m)
        self.balance = balance
        self.speed_integral_gain_N_per_m = float(speed_integral_gain_N_per_m)
        self._speed_error_integral = np.zeros(2)
        self._last_time: float | None = None
        self.config = config or SWCConfig()
        self.placement = self.config.placement_law()
        if self.placement.brakes and not balance.config.com_feedforward:
            warnings.warn(f"the {self.placement.name!r} placement's capture brake reaches the "
                          f"GAF as a desired CoM acceleration, which this balance controller "
                          f"ignores (ControllerConfig.com_feedforward is False): give "
                          f"com_feedforward=True, or brake_gain=0 in placement_options to "
                          f"say so (the walking scenarios set it)", stacklevel=2)
        self.torso = self.config.torso_rule()
        self.stance, self.swing = stance, swing
        self._lateral_sign: dict[str, float] | None = None  # from the robot, at first use
        self.start_s = start_s
        self.steps = 0
        self.adapted = False  # the placement law moved the last target off the mirror's
        self.step_now = False  # the placement law's last target is to be landed on at once
        self.catching = False  # this swing is a catch's outer step (exchanged at a step now)
        self.exchange_times: list[float] = []
        self._last_exchange = -np.inf
        self._exchange_distance = 0.0
        self._swing_gains = PDGains(*self.config.swing_gains)
        centroid(np.zeros((1, 3)), 0, 1)  # compiled before the first tick
        _hypot(0.0, 0.0)

    SPEED_INTEGRAL_BAND = 0.2
    """The speed error is integrated only while it is below this fraction of the desired
    speed (anti-windup: a push's large error is the proportional term's)."""
    SPEED_INTEGRAL_LIMIT_G = 0.1
    """|K_I integral| is clamped to this fraction of m g [N]."""

    def speed_integral_force(self, state: RobotState, desired_velocity_xy: np.ndarray,
                             com_velocity_xy: np.ndarray) -> np.ndarray:
        """f_I = K_I * integral(v_des - v) dt, horizontal [N], added to f_u of eq. 23 by the
        upper layer: the proportional speed loop alone leaves the steady error at which
        K_D (v_des - v) balances the gait's losses (about 12 % at 1 m/s with K_D = 200)."""
        dt = 0.0 if self._last_time is None else state.time_s - self._last_time
        self._last_time = state.time_s
        desired = desired_velocity_xy
        if self.speed_integral_gain_N_per_m <= 0.0 or not (
                any(desired.tolist()) if isinstance(desired, np.ndarray) and desired.ndim == 1
                else np.any(desired)):  # a float's truth is numpy's: nonzero or NaN
            return np.zeros(2)
        error = desired_velocity_xy - com_velocity_xy
        if np.linalg.norm(error) < self.SPEED_INTEGRAL_BAND * np.linalg.norm(desired_velocity_xy):
            self._speed_error_integral += error * dt
        limit = self.SPEED_INTEGRAL_LIMIT_G * self.balance.robot.mass_kg * GRAVITY_MPS2
        return (self.speed_integral_gain_N_per_m * self._speed_error_integral).clip(-limit, limit)

    # -- the controller interface (qpforce.control.interface.Controller) ------------------
    @property
    def name(self) -> str:
        return self.balance.name

    @property
    def robot(self):
        return self.balance.robot

    @property
    def kin(self):
        return self.balance.kin

    @property
    def output(self):
        return self.balance.output

    @property
    def reference(self):
        """The reference of the last tick as the balance layer got it (with the swing
        target), None before the first."""
        return self.balance.reference

    @property
    def floating(self):
        return self.balance.floating

    @property
    def com_stiffness_N_per_m(self) -> np.ndarray:  # noqa: N802 - the unit's capital N
        return self.balance.com_stiffness_N_per_m

    def counters(self) -> dict[str, int]:
        """The balance layer's counters and the steps taken."""
        return {**self.balance.counters(), "steps": int(self.steps)}

    @staticmethod
    def _lateral_signs(robot) -> dict[str, float]:
        """+1 for the foot group on the robot's left (+y at the neutral posture), -1 else."""
        import pinocchio as pin

        data = robot.model.createData()
        pin.framesForwardKinematics(robot.model, data, pin.neutral(robot.model))
        ys = {g: float(robot.group_centre(data, g)[1]) for g in robot.foot_groups}
        middle = float(np.mean(list(ys.values())))
        return {g: 1.0 if y > middle else -1.0 for g, y in ys.items()}

    def distance(self, q_xy: np.ndarray, p_xy: np.ndarray) -> float:
        """d_xy with the nominal lateral separation removed (docs/design.md, SWC geometry);
        of the points' x and y (a third entry is ignored)."""
        qx, qy = float(q_xy[0]), float(q_xy[1])
        px, py = float(p_xy[0]), float(p_xy[1])
        lateral = max(abs(qy - py) - 2.0 * self.config.lateral_half_separation_m, 0.0)
        return _hypot(qx - px, lateral)  # np.hypot's (C's)

    @staticmethod
    def _approaching(com: np.ndarray, com_velocity: np.ndarray, p: np.ndarray) -> float:
        """(c_xy - P_xy) . c'_xy [m^2/s] in Python floats (the same products and sum as
        numpy's 2-vector dot): negative while the CoM still approaches the stance point."""
        cx, cy = float(com[0]), float(com[1])
        vx, vy = float(com_velocity[0]), float(com_velocity[1])
        return (cx - float(p[0])) * vx + (cy - float(p[1])) * vy

    def stride(self, com_velocity: np.ndarray) -> float:
        """dbar_xy [m]: ``stride_m``, or the speed-dependent stride of footnote 5."""
        c = self.config
        if c.stride_time_s <= 0.0:
            return c.stride_m
        speed = _hypot(float(com_velocity[0]), float(com_velocity[1]))  # numpy's (libm's)
        return min(max(speed * c.stride_time_s, c.stride_m), c.max_stride_m)

    def clearance(self, d: float, stride: float | None = None) -> tuple[float, float]:
        """zbar(d) [m] and d zbar / dd: linear, zero at and beyond the stride."""
        c = self.config
        stride = c.stride_m if stride is None else stride
        if d >= stride:
            return 0.0, 0.0
        return c.clearance_m * (1.0 - d / stride), -c.clearance_m / stride

    def swing_target(self, com: np.ndarray, com_velocity: np.ndarray, p: np.ndarray,
                     swing_position: np.ndarray | None = None,
                     exchange_distance_m: float = 0.0,
                     heading_rad: float = 0.0,
                     stride_m: float | None = None,
                     stance_sites_xy: np.ndarray | None = None
                     ) -> tuple[np.ndarray, np.ndarray]:
        """Eq. 22: Q_xy from the placement law (``mirror``: 2 c_xy - P_xy), z_Q = z_P + zbar(d)
        (P fixed while it stands). With ``swing_position`` (the swing foot's measured centre)
        d is the smaller of the target's and the foot's own distance to P: a foot lagging
        behind its target (after a push) stays lifted instead of being pulled down to the
        ground behind the body. ``stride_m``: :meth:`stride` at ``com_velocity`` if the caller
        has it. When the placement law answers ``step_now`` (``stance_sites_xy``: the stance
        sole's sites it measures the capture point against), the clearance is zero: the foot
        lands at the target at once (:meth:`_maybe_exchange` then exchanges at touchdown),
        and the swing that follows is the catch's outer step (``catching``, passed to the law)."""
        c = self.config
        stride = self.stride(com_velocity) if stride_m is None else stride_m
        if self._lateral_sign is None:
            self._lateral_sign = self._lateral_signs(self.balance.robot)
        answer = self.placement.target(
            com, com_velocity, p[:2], self._lateral_sign.get(self.swing, 1.0), heading_rad,
            stride, stance_sites_xy, self.catching)
        if type(answer) is not SwingPlacement:
            answer = _checked_placement(answer, self.config.placement)
        q_xy, v_xy, self.adapted, self.step_now = answer
        d = self.distance(q_xy, p)  # (x, y of each)
        if self.adapted:  # a target the law moved (or clamped): the foot stays up until there
            stride = max(stride, d)
        if swing_position is not None:
            d = min(d, self.distance(swing_position, p))
        if self._approaching(com, com_velocity, p) < 0.0:
            # first half (the CoM still approaches P): clearance against the feet's distance
            # at the exchange, so that a late exchange (d > stride) still lifts the foot at once
            stride = max(stride, exchange_distance_m)
        z, dz_dd = (0.0, 0.0) if self.step_now else self.clearance(d, stride)
        # rel = Q_xy - P_xy; dd/dt = rel . Q'_xy / |rel| (Python floats, numpy's operations)
        (qx, qy), (vx, vy), (px, py, pz) = floats(q_xy, 2), floats(v_xy, 2), floats(p, 3)
        rx, ry = qx - px, qy - py
        dd_dt = (rx * vx + ry * vy) / max(math.sqrt(rx * rx + ry * ry), 1e-6)
        brake = min(1.0, z / max(c.clearance_m * c.landing_brake, 1e-9))
        position = np.array([qx, qy, pz + z])
        descent = dz_dd * dd_dt * (brake if c.landing == "soft" else 1.0)
        velocity = np.array([vx * brake, vy * brake, descent])
        return position, velocity

    def _within_lead(self, position: np.ndarray, swing_xy: np.ndarray) -> np.ndarray:
        """``position`` (world, m) with its horizontal part moved to at most
        ``adapted_swing_lead_m`` from the swing foot's ``swing_xy`` (its height kept)."""
        lead = self.config.adapted_swing_lead_m
        (qx, qy, qz), (sx, sy) = floats(position, 3), floats(swing_xy, 2)
        dx, dy = qx - sx, qy - sy
        gap = math.hypot(dx, dy)
        if lead <= 0.0 or gap <= lead:
            return position
        scale = lead / gap
        return np.array([sx + dx * scale, sy + dy * scale, qz])

    def _maybe_exchange(self, state: RobotState, swing_pos: np.ndarray, p: np.ndarray,
                        com: np.ndarray, com_velocity: np.ndarray,
                        stride_m: float | None = None) -> bool:
        """Exchange the support if eq. 22's conditions hold (``stride_m``: :meth:`stride`
        now, if the caller has it), or at the swing foot's touchdown when the placement law
        asked the last tick to step now (whatever the feet's distance and the CoM's
        direction); True if it did."""
        c = self.config
        d = self.distance(swing_pos, p)
        down = (swing_pos[2] - p[2] < c.touchdown_height_m
                or state.contact_flags.get(self.swing, False))
        away = self._approaching(com, com_velocity, p) > 0.0
        if c.exchange == "toward-swing":
            away = away and self._approaching(com, com_velocity, swing_pos) < 0.0
        recent = state.time_s - self._last_exchange < 0.1
        stride = self.stride(com_velocity) if stride_m is None else stride_m
        if down and not recent and (self.step_now or (d >= stride and away)):
            self.stance, self.swing = self.swing, self.stance
            self.steps += 1
            self._last_exchange = state.time_s
            self.exchange_times.append(state.time_s)
            self._exchange_distance = d
            self.catching = self.step_now  # the outer foot, lifted now, catches
            self.step_now = False  # the new swing foot's law answers next
            return True
        return False

    def compute(self, state: RobotState, reference: BalanceReference) -> np.ndarray:
        """The balance layer's torques for this tick's swing target and support; the tick
        time reported (``output.tick_time_s``) includes SWC's own work."""
        t, flags = time_and_flags(state)
        if t < self.start_s:
            return self.balance.compute(state, reference)
        start = time.perf_counter()
        if self.balance.state_is_nonfinite(state):  # a sensor's NaN: no exchange, no integral
            return self.balance.nonfinite_state_torques(state, start)
        tau = self._compute(state, reference)
        self.balance.output.tick_time_s = time.perf_counter() - start
        return tau

    def _compute(self, state: RobotState, reference: BalanceReference) -> np.ndarray:
        kin = self.balance.kin
        kin.update(state.q, state.v)
        robot = self.balance.robot
        stance_sl, swing_sl = robot.group_slices[self.stance], robot.group_slices[self.swing]
        p = centroid(kin.site_positions, stance_sl.start, stance_sl.stop)
        swing_pos = centroid(kin.site_positions, swing_sl.start, swing_sl.stop)
        v_ref = reference.com_velocity
        stride = self.stride(kin.com_velocity)
        if self._maybe_exchange(state, swing_pos, p, kin.com, kin.com_velocity, stride):
            p, swing_pos = swing_pos, p  # the feet swapped roles
        heading = reference.base_rotation
        # the placement law's "across" is the pelvis's: the legs cross in its frame, and after
        # a push it can turn far from the walk's heading (the mirror law reads neither)
        base = kin.base_rotation
        heading_rad = math.atan2(float(base[1, 0]), float(base[0, 0]))
        position, velocity = self.swing_target(
            kin.com, kin.com_velocity, p, swing_pos if self.config.clearance_from_foot else None,
            self._exchange_distance if self.config.clearance_from_exchange else 0.0,
            heading_rad, stride, kin.site_positions[robot.group_slices[self.stance]])
        if self.adapted or self.placement.leads_every_step:
            position = self._within_lead(position, swing_pos)
        brake = self.placement.stance_acceleration(
            kin.com, kin.com_velocity, p[:2], self._lateral_sign.get(self.swing, 1.0),
            heading_rad) if self.placement.brakes else None
        gains = self._swing_gains
        target = FloatingPointTarget(self.swing, position, velocity, gains,
                                     rotation=heading,
                                     compensate_force=self.config.compensate_swing_force
                                     and brake is None,
                                     compensate_moment=False)  # its moment: internal
        floating = (target,)
        if state.contact_flags and not state.contact_flags.get(self.stance, True):
            # the stance foot left the ground (a push, a bounce): no stance torques for it
            # (the balance layer gates it by its contact flag); bring it back down instead
            down = FloatingPointTarget(self.stance, np.array([p[0], p[1], 0.0]), np.zeros(3),
                                       gains, rotation=heading,
                                       compensate_force=False)
            floating = (target, down)
        if self.speed_integral_gain_N_per_m > 0.0:
            integral = self.speed_integral_force(state, reference.com_velocity[:2],
                                                 kin.com_velocity[:2])
            ix, iy = floats(integral, 2)
            mass = robot.mass_kg  # the division of numpy's array, in Python floats
            acceleration = np.array([ix / mass, iy / mass, 0.0 / mass])
        else:  # no integral term: its zero force over the mass, as computed
            acceleration = _ZERO3
        if brake is not None:  # the placement law's capture brake (the stance phase)
            acceleration = acceleration + brake
        torso = self.torso.reference(
            reference.torso_rotation, reference.torso_angular_velocity, kin.base_rotation,
            kin.base_angular_velocity, self.balance.torso_joint_load(), state.time_s)
        try:
            torso_rotation, torso_rate = torso
            if torso_rotation.shape != (3, 3) or torso_rate.shape != (3,):
                raise ValueError
        except (TypeError, ValueError, AttributeError):
            raise ConfigError(f"the torso reference {self.config.torso!r}'s reference() "
                              f"returned {torso!r:.80}, not (rotation (3, 3), angular "
                              f"velocity (3,)) as numpy arrays, world frame") from None
        (cx, cy, _), (vx, vy) = floats(kin.com, 3), floats(v_ref, 2)
        ref = BalanceReference(
            com_position=np.array([cx, cy, float(reference.com_position[2])]),
            com_velocity=np.array([vx, vy, 0.0]),
            com_acceleration=acceleration,
            torso_rotation=torso_rotation, torso_angular_velocity=torso_rate,
            base_rotation=heading, support_groups=(self.stance,), floating_points=floating)
        return self.balance.compute(state, ref, update_kinematics=False)
