"""The balance controller: state -> GAF -> distribution -> torques (Sec. III, V-B).

Per tick (1 kHz):
  1. kinematics of the controller's own model (pinocchio) at the measured (q, v);
  2. GAF: gravity compensation + CoM PD (eqs. 13, 23), optional m c''_ref feed-forward;
  3. desired moment about the CoM: base roll/pitch PD (qpforce extension, see README) and base
     heading PD (eq. 19);
  4. desired ZMP on the wrench's line of action, truncated to the support polygon, F_xy
     recomputed accordingly (Sec. V-B, footnote 2);
  5. contact forces from the pluggable distributor (eqs. 9-11, 16-18 for ``pinv``);
  6. torques tau = -sum J_Sj^T f_j - D q' + tau_a (eq. 12), tau_a = torso PD (eq. 24).

The controller sees only a :class:`~qpforce.control.state.RobotState` and its own model, never the
simulator, so it can drive a plant whose model differs (``--plant-mass-scale``).
"""

from __future__ import annotations

import math
import time
import warnings
from dataclasses import dataclass, field, replace

import numpy as np

from ..checks import is_real
from ..errors import ConfigError, InvalidOptionError, InvalidProblemError, QPForceError
from ..robots.spec import RobotModel
from ..solvers.formulation import FormulationOptions
from ..solvers.interface import Distributor, require_distributor, zmp_truncation_of
from ..solvers.kernels import all_finite
from ..solvers.kernels import warm_up as warm_up_kernels
from ..solvers.problem import ContactProblem, Distribution, DistributionStatus, contact_plane
from ..solvers.support import SupportPolygon, SupportPolygonCache
from ..solvers.vectors import EMPTY, vector3
from .attitude import IDENTITY, orientation_error
from .fallback import USABLE, FailureFallback
from .floating import FloatingPointTarget, FloatingTerms, floating_terms
from .gaf import (
    GRAVITY_MPS2,
    WRENCH_BASE,
    WRENCH_COM_PD,
    WRENCH_FEEDFORWARD,
    WRENCH_FLOATING,
    WRENCH_TORSO,
    desired_wrench_into,
)
from .gains import PAPER_GAINS, BalanceGains, PDGains
from .kinematics import Kinematics
from .settings import known_fields
from .state import RobotState, refuse_bad_state, time_and_flags
from .support import SupportSchedule, SupportScheduler
from .torque import TorqueLayer
from .zmp import bound_yaw_moment, truncate_to_support

BOTH_FEET = ("left_foot", "right_foot")
POLYGON_REFRESH_TICKS = 50
"""The support polygon of a contact set is recomputed every this many ticks (the feet move
little in 50 ms; its hull's vertex order is kept in between)."""


@known_fields
@dataclass(frozen=True)
class ControllerConfig:
    """Switches and bounds of :class:`BalanceController`.

    Attributes:
        gains: PD gains (paper's defaults, Sec. V-A).
        com_pd: apply f_u of eq. 23 (False: gravity compensation and damping only).
        com_feedforward: add m c''_ref to the GAF (the paper's experiments have it off).
        base_attitude: base roll/pitch PD through the contact moment (qpforce extension).
        heading: base yaw PD, eq. 19.
        torso_attitude: torso PD, eq. 24.
        min_normal_force_fraction: lower bound on F_z as a fraction of m g (no take-off;
            > 0: a desired wrench without an upward force has no ZMP to truncate).
        zmp_margin_m: the desired ZMP is truncated to the support polygon shrunk by this [m],
            and to the distributor's admissible region if it has one (``pinv``: where its
            normal forces are non-negative). A margin at or beyond a sole's inradius (half
            the width of a rectangular sole) leaves its deepest points only and is warned
            of when the controller is built.
        mu: friction coefficient of the ground (the plant's, if known).
        friction_margin: the distributor is given ``friction_margin * mu`` (1: the true
            cone). Below 1 keeps forces off the cone's surface, where MuJoCo's soft contacts
            creep, at the cost of friction: measured, 0.8 made socp-cone fall in the mu = 0.1
            push squat that it survives with 1.
        min_point_normal_force_N: per-point normal-force bound given to the distributor.
        fallback_ticks: after a failed distribution, reuse the last good forces for at most
            this many ticks (same contact set), then fall back to the closed form (eqs. 10-11)
            on the truncated ZMP, which is always defined, clipped to the friction cone and
            the normal-force bound.
        transition_s: when the support set changes, the contact forces are blended from the
            old set's distribution to the new one's over this time [s], with the desired ZMP
            kept in the support the two sets share (no force step at lift-off/touchdown).
        gate_with_contact_flags: drop support groups whose contact is lost (a real robot's
            force sensors), so a foot that left the ground gets no stance torques. A group
            counts as lost once its flag has been False for ``contact_off_delay_s`` (a landing
            foot's flag flickers for milliseconds while it bounces), and gating never empties
            the support: if every support group is lost, all are kept (gravity compensation is
            not dropped for a bounce).
        contact_off_delay_s: see ``gate_with_contact_flags`` [s].
        clip_torques: clip the torques to the robot's actuator limits (and give those limits
            to distributors with ``torque_limits=True``); False for ideal actuators (the
            paper's conditions, :mod:`qpforce.sim.conditions`).
        com_integral_gain_N_per_ms: K_I per axis (x, y, z) of an integral term added to f_u
            (eq. 23), f_I = K_I integral(c_ref - c) dt, clamped to ``COM_INTEGRAL_LIMIT_G`` m g
            per axis (anti-windup: the integral stops at the clamp); zero (the default, the
            paper's PD): none. With a plant heavier or lighter than the model the PD alone
            leaves the CoM lower or higher by dm g / K_P (29 mm for +20 % on Model I); z alone,
            e.g. (0, 0, 5000), learns the missing weight within about a second.
        yaw_torsion_fraction: the yaw moment asked of the support (heading, eq. 19) is
            bounded by this fraction of the torsional friction the support can give about the
            ZMP, mu F_z rho (:func:`~qpforce.control.zmp.bound_yaw_moment`); inf: unbounded
            (the paper's ground, where the corners do not slip). Without the bound a side
            push at 1 m/s asked 300-650 N m of a sole that gives about 50: the hip and ankle
            yaw motors saturated and the stance leg launched the robot.
        latency_s: the measurement-to-torque latency tau the controller is to expect [s]
            (0: none). The base roll/pitch PD (the extension's stiff, fast loop on the pelvis
            alone) is then limited to K_D <= I / tau and K_P <= I (0.5 / tau)^2, I the base
            body's smaller horizontal inertia: a rate feedback delayed by tau on an inertia I
            is unstable beyond K_D tau = (pi / 2) I, and the crossover is kept below 0.5 / tau
            (docs/results/robustness.md). The paper's gains are not changed. ``simulate``
            refuses a latency that is not shorter than the run (:func:`check_latency_s`).
    """

    gains: BalanceGains = PAPER_GAINS
    com_pd: bool = True
    com_feedforward: bool = False
    base_attitude: bool = True
    heading: bool = True
    torso_attitude: bool = True
    min_normal_force_fraction: float = 0.2
    zmp_margin_m: float = 0.01
    mu: float = 1.0
    friction_margin: float = 1.0
    min_point_normal_force_N: float = 0.0
    fallback_ticks: int = 20
    transition_s: float = 0.2
    gate_with_contact_flags: bool = False
    contact_off_delay_s: float = 0.02
    clip_torques: bool = True
    latency_s: float = 0.0
    yaw_torsion_fraction: float = 1.0
    com_integral_gain_N_per_ms: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        """Every setting checked: a typed error naming it and its valid range."""
        def number(name: str, low: float, high: float = math.inf, low_open: bool = False):
            value = getattr(self, name)
            ok = not isinstance(value, bool) and isinstance(value, (int, float, np.floating)) \
                and math.isfinite(value) and (value > low if low_open else value >= low) \
                and value <= high
            if not ok:
                bound = (f"in ({low}, {high}]" if math.isfinite(high) else f"> {low}") \
                    if low_open else (
                    f"in [{low}, {high}]" if math.isfinite(high) else f">= {low}")
                raise ConfigError(f"ControllerConfig.{name} must be a finite number {bound}, "
                                  f"got {value!r}")

        number("min_normal_force_fraction", 0.0, 1.0, low_open=True)  # F_z > 0: a ZMP
        number("zmp_margin_m", 0.0)
        number("mu", 0.0, low_open=True)  # mu = 0: no horizontal force, nothing to balance with
        number("friction_margin", 0.0, 1.0, low_open=True)
        number("min_point_normal_force_N", 0.0)
        number("transition_s", 0.0)
        number("contact_off_delay_s", 0.0)
        check_latency_s(self.latency_s)
        y = self.yaw_torsion_fraction
        if isinstance(y, bool) or not isinstance(y, (int, float, np.floating)) \
                or math.isnan(y) or y < 0:
            raise ConfigError(f"ControllerConfig.yaw_torsion_fraction must be a number >= 0 "
                              f"(inf: no bound), got {y!r}")
        if isinstance(self.fallback_ticks, bool) or not isinstance(self.fallback_ticks,
                                                                  (int, np.integer)) \
                or self.fallback_ticks < 0:
            raise ConfigError(f"ControllerConfig.fallback_ticks must be an integer >= 0, got "
                              f"{self.fallback_ticks!r}")
        for name in ("com_pd", "com_feedforward", "base_attitude", "heading", "torso_attitude",
                     "gate_with_contact_flags", "clip_torques"):
            if not isinstance(getattr(self, name), (bool, np.bool_)):
                raise ConfigError(f"ControllerConfig.{name} must be True or False, got "
                                  f"{getattr(self, name)!r}")
        if not isinstance(self.gains, BalanceGains):
            raise ConfigError(f"ControllerConfig.gains must be a BalanceGains (e.g. "
                              f"qpforce.PAPER_GAINS), got {self.gains!r}")
        try:
            ki = np.asarray(self.com_integral_gain_N_per_ms, dtype=float)
        except (TypeError, ValueError):
            ki = np.full(1, np.nan)
        if ki.shape != (3,) or not np.all(np.isfinite(ki)) or np.any(ki < 0):
            raise ConfigError(f"ControllerConfig.com_integral_gain_N_per_ms must be three "
                              f"finite gains >= 0 (x, y, z) [N/(m s)], got "
                              f"{self.com_integral_gain_N_per_ms!r}")


def check_latency_s(latency_s, name: str = "ControllerConfig.latency_s",
                    duration_s: float | None = None) -> None:
    """A ``ConfigError`` unless ``latency_s``, the measurement-to-torque latency a controller
    is told (:attr:`ControllerConfig.latency_s`), is a finite number >= 0 [s] and, given the
    run's ``duration_s`` (a valid one), shorter than the run: told a latency as long as the
    run, the controller expects none of its torques to act within it. ``name`` names the
    setting in the message (``--controller-latency-s`` for the CLI's)."""
    if not is_real(latency_s) or not math.isfinite(latency_s) or latency_s < 0:
        raise ConfigError(f"{name} must be a finite number >= 0 [s] (the latency the "
                          f"controller expects; 0: none), got {latency_s!r}")
    if duration_s is not None and latency_s > 0 and latency_s >= duration_s:
        raise ConfigError(f"{name} = {latency_s:g} s must be shorter than the run "
                          f"({duration_s:g} s): told a latency no shorter than the run, the "
                          f"controller expects none of its torques to act within it; give the "
                          f"latency the plant has, below {duration_s:g} s (qpforce run: "
                          f"--controller-latency-s, by default the injected latency_ticks x "
                          f"the time step), or a longer run")


COM_INTEGRAL_LIMIT_G = 0.3
"""|f_I| per axis is clamped to this fraction of m g [N]."""

LATENCY_CROSSOVER_RAD = 0.5
"""With ``latency_s``, the base roll/pitch PD's natural frequency times the latency is kept
below this (the phase the delay costs at crossover) [rad]."""


_ZERO3 = np.zeros(3)
_ZERO3.flags.writeable = False
_EYE3 = IDENTITY  # read-only as well


@dataclass(slots=True)
class BalanceReference:
    """References at one instant, world frame (positions m, velocities m/s, angles rad).

    The defaults are shared read-only arrays (zero, identity): a reference is built every
    tick, so they are not allocated anew; give an array of your own to modify it in place."""

    com_position: np.ndarray
    com_velocity: np.ndarray = field(default_factory=lambda: _ZERO3)
    com_acceleration: np.ndarray = field(default_factory=lambda: _ZERO3)
    torso_rotation: np.ndarray = field(default_factory=lambda: _EYE3)
    torso_angular_velocity: np.ndarray = field(default_factory=lambda: _ZERO3)
    base_rotation: np.ndarray = field(default_factory=lambda: _EYE3)
    support_groups: tuple[str, ...] = BOTH_FEET
    floating_points: tuple[FloatingPointTarget, ...] = ()
    contact_normals: dict[str, tuple[float, float, float]] | None = None
    """World normal of the surface under each contact group (the direction it pushes the
    robot), e.g. ``{"left_hand": (-1, 0, 0)}`` for a wall in front; groups not listed (and
    None) are on flat ground, +z."""


@dataclass(slots=True)
class ControlOutput:
    """What the last tick computed (for logging and analysis)."""

    torques_Nm: np.ndarray
    force_desired_in_world: np.ndarray
    moment_desired_about_com: np.ndarray
    zmp_desired: np.ndarray
    zmp_truncated: bool
    forces_in_world: np.ndarray
    active_sites: np.ndarray
    status: DistributionStatus
    solve_time_s: float
    tick_time_s: float
    kinematics_time_s: float = float("nan")
    """The tick's pinocchio kinematics update (part of ``tick_time_s``) [s]."""


_NO_FLOATING = FloatingTerms(EMPTY, EMPTY, EMPTY, {}, {})
_NO_SITES = np.zeros(0, dtype=np.int64)
_NO_SITES.flags.writeable = False  # the support set of a tick that computed none


def _float_vectors(vectors: tuple) -> tuple[np.ndarray, ...]:
    """A reference's vectors (CoM position, velocity, acceleration, torso rate) as float
    3-vectors (a user's lists or integers; None for an optional one: zero); a
    ``ConfigError`` for anything else."""
    names = ("com_position", "com_velocity", "com_acceleration", "torso_angular_velocity")
    return tuple(_ZERO3 if value is None and name != "com_position"
                 else vector3(value, f"BalanceReference.{name}", ConfigError)
                 for name, value in zip(names, vectors, strict=True))


def _refuse_nonfinite_reference(reference: BalanceReference) -> None:
    """A ``ConfigError`` naming the reference's field that holds a NaN or an infinity (the
    reason a tick on a finite state gave non-finite torques)."""
    values = [(f"BalanceReference.{name}", getattr(reference, name))
              for name in ("com_position", "com_velocity", "com_acceleration",
                           "torso_rotation", "torso_angular_velocity", "base_rotation")]
    for i, target in enumerate(reference.floating_points or ()):
        values += [(f"BalanceReference.floating_points[{i}].{name}", getattr(target, name))
                   for name in ("position", "velocity")]
    for what, value in values:
        if value is not None and not np.all(np.isfinite(np.asarray(value, dtype=float))):
            raise ConfigError(f"{what} must be finite, got {value!r}")


def _refuse_bad_reference(reference, groups) -> None:
    """A ``ConfigError`` naming what is wrong with a reference that made a tick fail: not a
    :class:`BalanceReference`, support groups that are not a tuple of the robot's
    ``groups``, rotations that are not 3 x 3 rotation matrices, floating points and contact
    normals of the wrong kind, non-finite values. Returns if it finds nothing (the failure
    is then not the reference's). Run only after a failure: it costs more than a tick's
    use of the reference."""
    if not isinstance(reference, BalanceReference):
        raise ConfigError(f"the reference must be a BalanceReference (what a scenario's "
                          f"reference(t) returns), got {type(reference).__name__}: "
                          f"{reference!r:.80}")
    _float_vectors((reference.com_position, reference.com_velocity,
                    reference.com_acceleration, reference.torso_angular_velocity))
    support = reference.support_groups
    if isinstance(support, str) or not isinstance(support, (tuple, list)):
        raise ConfigError(f"BalanceReference.support_groups must be a tuple of contact "
                          f"groups, e.g. ('left_foot', 'right_foot'), got {support!r}")
    normals = reference.contact_normals
    if normals is not None and not isinstance(normals, dict):
        raise ConfigError(f"BalanceReference.contact_normals must be a dict of group -> "
                          f"normal, e.g. {{'left_hand': (-1, 0, 0)}}, got {normals!r}")
    for name, items in (("support_groups", support),
                        ("floating_points", [getattr(t, "group", None)
                                             for t in _sequence(reference.floating_points)]),
                        ("contact_normals", list(reference.contact_normals or {}))):
        unknown = [g for g in items if g not in groups]
        if unknown:
            raise ConfigError(f"BalanceReference.{name} names {unknown}, not contact groups "
                              f"of the robot: {list(groups)}")
    for name in ("torso_rotation", "base_rotation"):
        _refuse_non_rotation(getattr(reference, name), name)
    if normals is not None:
        for group, normal in normals.items():
            n = vector3(normal, f"BalanceReference.contact_normals[{group!r}]", ConfigError)
            if not np.all(np.isfinite(n)) or np.linalg.norm(n) < 1e-9:
                raise ConfigError(f"BalanceReference.contact_normals[{group!r}] must be a "
                                  f"finite non-zero direction, got {normal!r}")
    for i, target in enumerate(_sequence(reference.floating_points)):
        if not isinstance(target, FloatingPointTarget):
            raise ConfigError(f"BalanceReference.floating_points[{i}] must be a "
                              f"FloatingPointTarget, got {target!r:.80}")
        for name in ("position", "velocity"):
            vector3(getattr(target, name), f"BalanceReference.floating_points[{i}].{name}",
                    ConfigError)
        if target.rotation is not None:
            _refuse_non_rotation(target.rotation, f"floating_points[{i}].rotation")
        for name, default in (("gains", "None: the paper's 1000 N/m, 10 N s/m"),
                              ("orientation_gains", "used with a rotation")):
            gains = getattr(target, name)
            if not isinstance(gains, PDGains) and (gains is not None or name != "gains"):
                raise ConfigError(f"BalanceReference.floating_points[{i}].{name} must be a "
                                  f"PDGains ({default}), e.g. qpforce.PDGains(kp=3000.0, "
                                  f"kd=60.0), got {gains!r:.80}")
    _refuse_nonfinite_reference(reference)


def _refuse_non_rotation(value, name: str) -> None:
    """A ``ConfigError`` unless ``value`` is a 3 x 3 rotation matrix."""
    try:
        matrix = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        matrix = np.empty(0)
    if matrix.shape != (3, 3) or not np.all(np.isfinite(matrix)) \
            or not np.allclose(matrix.T @ matrix, np.eye(3), atol=1e-6) \
            or np.linalg.det(matrix) <= 0:
        raise ConfigError(f"BalanceReference.{name} must be a 3 x 3 rotation matrix "
                          f"(orthonormal, det +1), got {value!r}")


def _sequence(items) -> tuple:
    """A reference's tuple field as a tuple (a single item given bare is refused)."""
    if items is None:
        return ()
    if not isinstance(items, (tuple, list)):
        raise ConfigError(f"BalanceReference.floating_points must be a tuple of "
                          f"FloatingPointTarget, got {items!r:.80}")
    return tuple(items)


def _block(indices: np.ndarray) -> slice | None:
    """The slice of consecutive ``indices`` (None if they are not)."""
    n = len(indices)
    if n == 0 or int(indices[-1]) - int(indices[0]) != n - 1 or not np.all(np.diff(indices) == 1):
        return None
    return slice(int(indices[0]), int(indices[-1]) + 1)


def _check_construction(robot, distributor, config) -> None:
    """A ``ConfigError`` saying what a controller is built from, for arguments of another
    kind (a robot's name, a distributor's name)."""
    if not isinstance(robot, RobotModel):
        raise ConfigError(f"a controller's robot must be a RobotModel, e.g. "
                          f"qpforce.robots.load('model1'), got {robot!r:.80}")
    if isinstance(distributor, str) or not callable(getattr(distributor, "distribute", None)):
        hint = f"solvers.make({distributor!r})" if isinstance(distributor, str) \
            else "qpforce.solvers.make('pinv')"
        raise ConfigError(f"a controller's distributor must be a Distributor (an object with "
                          f"distribute(problem)), e.g. {hint}, got {distributor!r:.80}")
    require_distributor(distributor, "a controller's distributor")
    if config is not None and not isinstance(config, ControllerConfig):
        raise ConfigError(f"a controller's config must be a ControllerConfig or None, got "
                          f"{config!r:.80}")


def _check_point_bound(robot: RobotModel, min_point_normal_force_N: float,
                       what: str = "ControllerConfig.min_point_normal_force_N",
                       error: type[QPForceError] = ConfigError) -> None:
    """An ``error`` when the per-point normal-force bound times the corners of a foot
    exceeds the robot's weight: a support on that foot alone would have to push the robot
    up at every tick (the constrained distributors would relax every fit). ``what`` names
    the bound in the message (the config's, or a distributor's option)."""
    weight_N = robot.mass_kg * GRAVITY_MPS2
    for group in robot.foot_groups:
        n = len(robot.spec.contact_groups[group])
        if n * min_point_normal_force_N > weight_N:
            raise error(
                f"{what} {min_point_normal_force_N:g} N on each of the {n} points of {group} "
                f"asks {n * min_point_normal_force_N:g} N of that foot alone, more than "
                f"{robot.spec.name}'s weight ({weight_N:.0f} N): give at most "
                f"{weight_N / n:.0f} N (a few N keep the points loaded)")


def warn_margin_beyond_soles(robot: RobotModel, zmp_margin_m: float) -> None:
    """Warn when ``ControllerConfig.zmp_margin_m`` reaches a foot's inradius (the largest
    margin its sole's support polygon has, at the zero posture): standing on that foot
    alone, no point is that far inside every edge and the desired ZMP is held to the
    sole's deepest point or segment (:meth:`SupportPolygon.shrunk`). Once, when the
    controller is built: a margin a sole has no room for is a setting's mistake, not
    something to find from the ticks (a foot tipping onto its edge thins its polygon
    too, which the loop takes without a word)."""
    radii = {}
    for group in robot.foot_groups:
        sole = SupportPolygon.from_points(
            robot.neutral_site_positions[robot.group_slices[group]])
        if len(sole.vertices) >= 3:
            radii[group] = sole.inradius()
    if not radii or zmp_margin_m < min(radii.values()):
        return
    group = min(radii, key=radii.__getitem__)
    warnings.warn(f"ControllerConfig.zmp_margin_m = {zmp_margin_m:g} m is not smaller than "
                  f"the inradius of {robot.spec.name}'s {group} sole ({radii[group]:.3g} m, "
                  f"the radius of the largest circle inside it: no point of it is farther "
                  f"inside every edge): on that foot alone the desired ZMP is held to the "
                  f"sole's deepest point or segment, not a margin inside its edges; give a "
                  f"margin below {radii[group]:.3g} m (the default is 0.01 m)", stacklevel=3)


def check_distributor_point_bound(robot: RobotModel, distributor: Distributor) -> None:
    """The same bound for a distributor's own ``min_normal_force_N`` option (a QP's, which
    overrides the config's): an ``InvalidOptionError`` naming the option, when a controller
    or a push study is built."""
    options = getattr(distributor, "options", None)
    if isinstance(options, FormulationOptions) and options.min_normal_force_N is not None:
        name = getattr(distributor, "name", "the distributor")
        _check_point_bound(robot, options.min_normal_force_N,
                           f"{name}'s option min_normal_force_N (--distributor-option)",
                           InvalidOptionError)


class BalanceController:
    """Hyon & Cheng's passivity-based full-body force controller for one robot.

    The tick (:meth:`compute`) is the pipeline of the module docstring; support scheduling
    (:class:`~qpforce.control.support.SupportScheduler`) and the failure fallback
    (:class:`~qpforce.control.fallback.FailureFallback`) are parts of their own.
    """

    def __init__(self, robot: RobotModel, distributor: Distributor,
                 config: ControllerConfig | None = None):
        _check_construction(robot, distributor, config)
        self.robot = robot
        self.distributor = distributor
        self.config = config or ControllerConfig()  # its settings checked on construction
        c = self.config
        _check_point_bound(robot, c.min_point_normal_force_N)
        check_distributor_point_bound(robot, distributor)
        warn_margin_beyond_soles(robot, c.zmp_margin_m)
        self._mu = c.friction_margin * c.mu
        warm_up_kernels()  # the compiled distribution kernels, before the first tick
        self.kin = Kinematics(robot)
        self._torque_limits = robot.torque_limits_Nm if c.clip_torques \
            else np.full(robot.n_joints, np.inf)
        self.torque_layer = TorqueLayer(robot.damping_Nms, self._torque_limits, robot.nv)
        self._set_gains(c)
        self._min_fz = c.min_normal_force_fraction * robot.mass_kg * GRAVITY_MPS2
        self._active_cache: dict[tuple[str, ...], np.ndarray] = {}
        self._spans: dict[int, tuple[np.ndarray, slice | None]] = {}
        self._unions: dict[tuple[int, int], tuple] = {}
        self._polygons = SupportPolygonCache(c.zmp_margin_m, POLYGON_REFRESH_TICKS,
                                             distributor.admissible_zmp_region)
        self.scheduler = SupportScheduler(c.gate_with_contact_flags, c.contact_off_delay_s,
                                          c.transition_s)
        self.fallback = FailureFallback(self._mu, c.min_point_normal_force_N, c.fallback_ticks)
        self._distributor_warned = False  # a user's distributor's unusable answer: said once
        # the distributor fits the GAF's wrench itself (``zmp_truncation`` "fit") instead of
        # being given the one the ZMP's truncation leaves (footnote 2, "paper")
        self._fits_asked_wrench = zmp_truncation_of(distributor) == "fit"
        self.nonfinite_torques = 0
        self._warned_nonfinite_state = False
        self.wrench_relaxations = 0
        self.inaccurate_solves = 0
        self._last_time_s = -math.inf  # the last tick's time [s]
        self.output: ControlOutput | None = None
        self._group_names = frozenset(robot.groups)
        self._needs_torque_map = bool(distributor.needs_torque_map)
        self.floating: FloatingTerms | None = None
        self.reference: BalanceReference | None = None
        self._normals: dict[str, tuple[float, float, float]] | None = None
        self._normals_cache: dict[tuple, np.ndarray | None] = {}
        self._warm_up()

    def _set_gains(self, c: ControllerConfig) -> None:
        g = c.gains
        self._com_kp, self._com_kd = g.com.kp_vector, g.com.kd_vector
        ki = np.asarray(c.com_integral_gain_N_per_ms, dtype=float)
        self._com_ki = ki if np.any(ki > 0) else None
        self._com_error_integral = np.zeros(3)
        self._com_integral_time: float | None = None
        self._base_kp = np.zeros(3)
        self._base_kd = np.zeros(3)
        if c.base_attitude:
            self._base_kp[:2] = g.base_attitude.kp_vector[:2]
            self._base_kd[:2] = g.base_attitude.kd_vector[:2]
            if c.latency_s > 0.0:  # the delay-limited base PD (see ControllerConfig)
                inertia = self.robot.model.inertias[1].inertia
                i_h = float(min(inertia[0, 0], inertia[1, 1]))
                np.minimum(self._base_kd, i_h / c.latency_s, out=self._base_kd)
                crossover = LATENCY_CROSSOVER_RAD / c.latency_s  # [rad/s]
                # beyond 1e150 rad/s (a latency under 1e-150 s) the square would overflow
                # Python's float: no limit then
                np.minimum(self._base_kp, i_h * crossover ** 2 if crossover < 1e150 else math.inf,
                           out=self._base_kp)
        if c.heading:
            self._base_kp[2] = g.heading.kp_vector[2]
            self._base_kd[2] = g.heading.kd_vector[2]
        self._torso_kp, self._torso_kd = g.torso.kp_vector, g.torso.kd_vector
        # -K_P of the attitude PDs, negated once (the same IEEE values as -kp each tick)
        self._neg_base_kp, self._neg_torso_kp = -self._base_kp, -self._torso_kp
        self._com_stiffness = self._com_kp.copy() if c.com_pd else np.zeros(3)
        self._com_stiffness.flags.writeable = False  # handed out as is, every tick
        self._torso_v_indices = np.asarray(self.robot.torso_v_indices, dtype=np.int64)
        self._torso_joint_indices = self._torso_v_indices - 6
        self._torso_torque_limits = self._torque_limits[self._torso_joint_indices]
        self._torso_joints_list = self._torso_joint_indices.tolist()
        self._torso_limits_list = self._torso_torque_limits.tolist() \
            if np.all(self._torso_torque_limits > 0) else None
        self._wrench_gains = np.ascontiguousarray(np.stack(
            [self._neg_base_kp, self._base_kd, self._com_kp, self._com_kd,
             self._neg_torso_kp, self._torso_kd]), dtype=float)
        self._wrench_terms = (
            (WRENCH_BASE if c.base_attitude or c.heading else 0)
            | (WRENCH_COM_PD if c.com_pd else 0) | (WRENCH_TORSO if c.torso_attitude else 0)
            | (WRENCH_FEEDFORWARD if c.com_feedforward else 0))

    def _warm_up(self) -> None:
        """Compile (or load from the disk cache) the tick's kernels for the types the loop
        gives them, so that the first ticks do not pay for it: the floating points with and
        without orientation, an attitude error against a reference, a ZMP truncation."""
        robot, kin = self.robot, self.kin
        groups = [g for g in robot.foot_groups if g in robot.group_slices][:1]
        if groups:
            floating_terms(kin, robot, (FloatingPointTarget(groups[0], np.zeros(3),
                                                            rotation=np.eye(3)),),
                           np.zeros(robot.nv))
        for rotation_ref in (IDENTITY, np.eye(3), np.asfortranarray(np.eye(3))):  # pinocchio's
            orientation_error(np.eye(3), rotation_ref)  # matrices are column-major
        square = SupportPolygon(np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]))
        for polygon in (square, SupportPolygon(np.array([[0.0, 0.0], [1.0, 0.0]]))):
            truncate_to_support(np.array([2.0, 0.5, 1.0]), np.array([0.0, 0.0, 10.0]),
                                np.zeros(3), polygon, 0.0)
        bound_yaw_moment(np.float64(0.0), kin.site_positions, np.zeros(2), 1.0, 1.0, 1.0)

    # -- the controller interface the simulation loop reads ------------------------------
    def torso_joint_load(self) -> float:
        """The largest |torque| of the torso joints (the waist) at the last tick as a fraction
        of their limits: 1 when one is saturated, 0 before the first tick or without limits."""
        if self.output is None or not self._torso_joints_list:
            return 0.0
        if self._torso_limits_list is None:  # a zero limit: numpy's inf or NaN
            idx = self._torso_joint_indices
            return float(np.max(np.abs(self.output.torques_Nm[idx]) / self._torso_torque_limits))
        tau = self.output.torques_Nm  # Python floats: numpy's abs, division and max
        load = None
        for i, limit in zip(self._torso_joints_list, self._torso_limits_list, strict=True):
            x = abs(float(tau[i])) / limit
            if load is None or x > load:  # max()'s rule: the first of equals, NaN kept first
                load = x
        return load

    @property
    def name(self) -> str:
        """The distributor's name (what a run is labelled by)."""
        return self.distributor.name

    @property
    def com_stiffness_N_per_m(self) -> np.ndarray:  # noqa: N802 - the unit's capital N
        """(3,) the CoM PD's stiffness in use (zero without the CoM PD) [N/m]."""
        return self._com_stiffness

    @property
    def solver_failures(self) -> int:
        return self.fallback.solver_failures

    @property
    def fallbacks(self) -> int:
        return self.fallback.fallbacks

    def counters(self) -> dict[str, int]:
        """What went wrong, counted: failed distributions, ticks on a fallback, relaxed
        distributions (the net wrench given way to the constraints), inaccurate ones (a
        solver stopped at its iteration or time cap, its iterate within the constraints),
        non-finite torques replaced by damping, ticks with a torque clipped."""
        return {"solver_failures": self.solver_failures, "fallbacks": self.fallbacks,
                "wrench_relaxations": self.wrench_relaxations,
                "inaccurate_solves": self.inaccurate_solves,
                "nonfinite_torques": self.nonfinite_torques,
                "torque_saturations": self.torque_layer.saturated}

    # -- helpers -------------------------------------------------------------------------
    def active_sites(self, groups: tuple[str, ...]) -> np.ndarray:
        """Indices (into ``robot.site_names``) of the contact sites of ``groups``."""
        active = self._active_cache.get(groups)
        if active is not None:
            return active
        if groups not in self._active_cache:
            try:
                idx = [np.arange(self.robot.group_slices[g].start, self.robot.group_slices[g].stop)
                       for g in groups]
            except KeyError as exc:
                raise ConfigError(f"unknown contact group {exc.args[0]!r}; groups of "
                                  f"{self.robot.spec.name}: {self.robot.groups}") from None
            active = np.concatenate(idx) if idx else np.zeros(0, int)
            active.flags.writeable = False  # one array per set, handed out every tick
            self._active_cache[groups] = active
            self._spans[id(active)] = (active, _block(active))
        return self._active_cache[groups]

    def _rows(self, values: np.ndarray, active: np.ndarray) -> np.ndarray:
        """``values[active]``: a view when the sites are consecutive (a contiguous block of
        the kinematics' arrays), else numpy's gather."""
        span = self._spans.get(id(active))  # the sets' own arrays (active_sites) are known
        block = span[1] if span is not None and span[0] is active else _block(active)
        return values[block] if block is not None else values[active]

    def contact_normals(self, groups: tuple[str, ...]) -> np.ndarray | None:
        """Per-site normals (alpha, 3) of ``groups`` from the reference, None if all +z."""
        normals = self._normals
        if not normals:
            return None
        try:
            key = (groups, tuple((g, tuple(map(float, n))) for g, n in sorted(normals.items())))
        except (TypeError, ValueError):
            key = None
        if key is None or key not in self._normals_cache:  # checked once per set of normals
            self._check_normals(normals, key)
            rows = [np.tile(np.asarray(normals.get(g, (0.0, 0.0, 1.0)), dtype=float),
                            (self.robot.group_slices[g].stop - self.robot.group_slices[g].start,
                             1)) for g in groups]
            stacked = np.vstack(rows) if rows else np.zeros((0, 3))
            up = np.allclose(stacked / np.linalg.norm(stacked, axis=1, keepdims=True),
                             (0.0, 0.0, 1.0))
            self._normals_cache[key] = None if up else stacked
        return self._normals_cache[key]

    def _check_normals(self, normals: dict, key: tuple | None) -> None:
        """A ``ConfigError`` unless ``normals`` maps contact groups of the robot to finite,
        non-zero 3-vectors (``key``: their float tuples, None if they were not numbers)."""
        if key is None or any(len(n) != 3 or not all(map(math.isfinite, n))
                              or not any(n) for _, n in key[1]):
            raise ConfigError(f"BalanceReference.contact_normals must map contact groups to "
                              f"finite, non-zero 3-vectors (world frame), got {normals!r}")
        unknown = sorted(set(normals) - set(self.robot.group_slices))
        if unknown:
            raise ConfigError(f"BalanceReference.contact_normals names {unknown}, not contact "
                              f"groups of {self.robot.spec.name!r}: "
                              f"{', '.join(self.robot.group_slices)}")

    def support_polygon(self, groups: tuple[str, ...],
                        points: np.ndarray) -> tuple[SupportPolygon, SupportPolygon]:
        """(support polygon of the active points, the same shrunk by the ZMP margin), cached
        per contact set and refreshed every ``POLYGON_REFRESH_TICKS``."""
        return self._polygons.get(groups, points)

    def com_integral_force(self, state: RobotState, reference: BalanceReference) -> np.ndarray:
        """f_I = K_I integral(c_ref - c) dt [N] (``ControllerConfig.com_integral_gain_N_per_ms``),
        per axis within +-``COM_INTEGRAL_LIMIT_G`` m g; call once per tick."""
        dt = 0.0 if self._com_integral_time is None else state.time_s - self._com_integral_time
        self._com_integral_time = state.time_s
        limit = COM_INTEGRAL_LIMIT_G * self.robot.mass_kg * GRAVITY_MPS2
        ki = self._com_ki
        self._com_error_integral += (reference.com_position - self.kin.com) * dt
        bound = np.divide(limit, ki, out=np.full(3, np.inf), where=ki > 0)
        np.clip(self._com_error_integral, -bound, bound, out=self._com_error_integral)
        return ki * self._com_error_integral

    # -- the tick ------------------------------------------------------------------------
    def compute(self, state: RobotState, reference: BalanceReference,
                update_kinematics: bool = True) -> np.ndarray:
        """Joint torques (n_joints,) [N m] for the measured state; never NaN. The states'
        times must not go back (a new run: a new controller).

        ``update_kinematics=False`` reuses ``self.kin`` as already updated at this state (by
        an upper layer such as SWC, which answers a non-finite state itself with
        :meth:`nonfinite_state_torques`)."""
        start = time.perf_counter()
        self.reference = reference  # what this tick was asked (an upper layer's, e.g. SWC's)
        t, flags = time_and_flags(state)
        if t < self._last_time_s:
            self._refuse_time_going_back(t)
        self._last_time_s = t
        if flags and flags.keys() != self._group_names:
            self._check_flag_names(flags)
        if update_kinematics and self.state_is_nonfinite(state):  # else the upper layer's check
            return self.nonfinite_state_torques(state, start)
        if update_kinematics:
            self.kin.update(state.q, state.v)
        try:
            schedule = self.scheduler.update(state, reference.support_groups)
            self._normals = reference.contact_normals
            force, moment, tau_a = self._desired_wrench(state, reference)      # steps 2-3
            active, forces, distribution, zmp, truncated = self._contact_forces(
                schedule, force, moment, state, tau_a)                          # steps 4-5
            tau = self.torque_layer.torques(self._rows(self.kin.site_jacobians, active),
                                            self.kin.com_jacobian,
                                            forces, state.v[6:], tau_a)        # step 6
        except QPForceError:  # already says what is wrong
            raise
        except (AttributeError, TypeError, KeyError, IndexError, ValueError,
                ZeroDivisionError):
            refuse_bad_state(state)
            _refuse_bad_reference(reference, self.robot.groups)  # a clearer error, if it is
            raise
        if not all_finite(tau):
            _refuse_bad_reference(reference, self.robot.groups)  # the request's, if it is
            self.nonfinite_torques += 1
            tau = self._damping_torques(state.v)
        self.output = ControlOutput(tau, force, moment, zmp, truncated, forces, active,
                                    distribution.status, distribution.solve_time_s,
                                    time.perf_counter() - start, self.kin.update_time_s)
        return tau

    def state_is_nonfinite(self, state: RobotState) -> bool:
        """Whether ``state`` is of the robot's shapes (q (nq,), v (nv,) float arrays) with a
        non-finite entry: a sensor's NaN, answered by :meth:`nonfinite_state_torques`; a
        state of other shapes or types is refused by the tick's own checks."""
        q, v = state.q, state.v
        try:  # the tick's common case first: finite arrays (one compiled pass each)
            if all_finite(q) and all_finite(v):
                return False
        except Exception:  # noqa: BLE001 - not arrays the compiled pass takes: refused later
            return False
        return (isinstance(q, np.ndarray) and isinstance(v, np.ndarray)
                and q.shape == (self.robot.nq,) and v.shape == (self.robot.nv,)
                and q.dtype.kind == "f" and v.dtype.kind == "f")

    def nonfinite_state_torques(self, state: RobotState, start_s: float | None = None
                                ) -> np.ndarray:
        """The torques for a state with a non-finite entry (a sensor's NaN): the joints'
        damping alone, -D q' on the finite velocities, within the motors' limits. Nothing is
        computed from the state (the CoM integral, the support's debouncing and an upper
        layer's integrators keep their values); counted in ``nonfinite_torques``, said once
        as a warning. The output has no desired wrench or ZMP (NaN), no contact forces and
        the status ``FALLBACK``."""
        self.nonfinite_torques += 1
        if not self._warned_nonfinite_state:
            self._warned_nonfinite_state = True
            bad = [name for name, x in (("q", state.q), ("v", state.v)) if not all_finite(x)]
            warnings.warn(f"RobotState at {state.time_s:g} s has non-finite entries in "
                          f"{' and '.join(bad)} (a sensor's NaN or inf): the torques are the "
                          f"joints' damping alone, -D q', until the state is finite again; "
                          f"each such tick is counted in nonfinite_torques (said once)",
                          stacklevel=3)
        tau = self._damping_torques(state.v)
        nan3 = np.full(3, np.nan)
        now = time.perf_counter()
        self.output = ControlOutput(tau, nan3, nan3.copy(), np.full(2, np.nan), False,
                                    np.zeros((0, 3)), _NO_SITES, DistributionStatus.FALLBACK,
                                    0.0, now - (now if start_s is None else start_s), 0.0)
        return tau

    def _damping_torques(self, v: np.ndarray) -> np.ndarray:
        """The joints' damping alone, -D q' (n_joints,) [N m], a non-finite velocity taken as
        0, within the motors' limits: what a tick answers when it cannot compute more."""
        tau = -self.robot.damping_Nms * np.nan_to_num(v[6:], nan=0.0, posinf=0.0, neginf=0.0)
        np.clip(tau, -self._torque_limits, self._torque_limits, out=tau)
        return tau

    def _refuse_time_going_back(self, time_s: float) -> None:
        """An ``InvalidProblemError`` for a tick earlier than the last one (a controller
        reused for a new run): its CoM integral would integrate a negative dt, the support
        blend and the contact debouncing would wait for the old run's times."""
        raise InvalidProblemError(
            f"RobotState.time_s went back from {self._last_time_s!r} s to {time_s!r} s: a "
            f"controller's ticks must come in time order (its CoM integral, support blend and "
            f"contact debouncing run on the time); build a new controller for a new run")

    def _check_flag_names(self, flags: dict) -> None:
        """A ``ConfigError`` for contact flags that name no contact group of the robot (a
        misspelt group would be read as no flag at all)."""
        unknown = sorted(str(g) for g in flags if g not in self._group_names)
        if unknown:
            raise ConfigError(f"RobotState.contact_flags names {unknown}, not contact groups "
                              f"of {self.robot.spec.name!r}: {sorted(self._group_names)}")

    def _desired_wrench(self, state: RobotState, reference: BalanceReference
                        ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(F (eqs. 13, 15, 23) [N], the moment about the CoM (eqs. 19-20 and the base
        attitude) [N m], tau_a (eq. 24 and the floating points' torques) [N m]): the
        attitude errors (pinocchio's log3) and the floating points here, the rest in one
        compiled call (:func:`~qpforce.control.gaf.desired_wrench_into`)."""
        kin = self.kin
        terms = self._wrench_terms
        base_error = orientation_error(kin.base_rotation, reference.base_rotation) \
            if terms & WRENCH_BASE else _ZERO3
        torso_error = orientation_error(kin.torso_rotation, reference.torso_rotation) \
            if terms & WRENCH_TORSO else _ZERO3
        f_integral = self.com_integral_force(state, reference) if self._com_ki is not None \
            else EMPTY
        floating = _NO_FLOATING
        if reference.floating_points:
            self.floating = floating = floating_terms(kin, self.robot, reference.floating_points,
                                                      state.v)
            terms |= WRENCH_FLOATING
        force, moment, tau_a = np.empty(3), np.empty(3), np.empty(self.robot.n_joints)
        references = (reference.com_position, reference.com_velocity,
                      reference.com_acceleration, reference.torso_angular_velocity)
        for attempt in (0, 1):
            try:
                desired_wrench_into(
                    terms, self._wrench_gains, kin.com, kin.com_velocity,
                    kin.base_angular_velocity, kin.torso_angular_velocity, *references,
                    base_error, torso_error, kin.torso_angular_jacobian, self._torso_v_indices,
                    f_integral, floating.force_sum, floating.moment_about_com,
                    floating.torques, self.robot.mass_kg, self._min_fz, force, moment, tau_a)
                break
            except (TypeError, ValueError):
                if attempt:
                    raise
                # a reference of lists or integers (a user's scenario): as float vectors
                references = _float_vectors(references)
        return force, moment, tau_a

    def _contact_forces(self, schedule: SupportSchedule, force: np.ndarray,
                        moment: np.ndarray, state: RobotState, tau_a: np.ndarray):
        """(active sites, their forces (alpha, 3) [N, world], the Distribution, the desired
        ZMP, truncated?): the ZMP truncated to the support (footnote 2), F_xy with it (F kept
        with the CoM on the contact plane or within ``zmp.MIN_LEVER_ARM_M`` of it), then the
        distribution, blended with the previous support's while it changes."""
        groups, previous = schedule.groups, schedule.previous
        active = self.active_sites(groups)
        if not len(active):
            distribution = Distribution(np.zeros((0, 3)))
            return active, distribution.forces_in_world, distribution, np.full(2, np.nan), False
        kin = self.kin
        points = self._rows(kin.site_positions, active)  # a view for consecutive sites
        # while blending, keep the ZMP in the support both sets share
        shared = groups if previous is None else tuple(g for g in groups if g in previous)
        shared = shared or groups
        hull, polygon = self.support_polygon(
            shared, points if shared is groups else kin.site_positions[self.active_sites(shared)])
        ground, coplanar = contact_plane(points)
        # the CoM on the contact plane or within MIN_LEVER_ARM_M of it (a robot down on its
        # supports): no F_xy within friction moves the ZMP, the ZMP is projected with F kept
        # (its moment the one through that ZMP), never inf or many times F_z
        asked = force if self._fits_asked_wrench else None
        zmp, force, truncated = truncate_to_support(kin.com, force, moment, polygon, ground,
                                                    keep_force_on_plane=True)
        if shared != groups:
            hull = SupportPolygon.from_points(points)
        torque_terms = self._torque_terms(active, state.v[6:], tau_a) \
            if self._needs_torque_map else None
        # the ZMP is in the shrunk polygon, inside ``hull`` when both come from one set
        distribution = self._distribute(groups, points, force, moment, zmp, hull, torque_terms,
                                        ground_height_m=ground, coplanar=coplanar,
                                        zmp_inside_support=shared is groups,
                                        asked_force=asked)
        forces = distribution.forces_in_world
        if previous is not None:
            active, forces, distribution = self._blend(
                previous, active, forces, distribution, force, moment, zmp, schedule.fraction,
                state, tau_a, asked)
        return active, forces, distribution, zmp, truncated

    def _blend(self, previous: tuple[str, ...], active: np.ndarray, forces: np.ndarray,
               distribution: Distribution, force: np.ndarray, moment: np.ndarray,
               zmp: np.ndarray, fraction: float, state: RobotState, tau_a: np.ndarray,
               asked_force: np.ndarray | None = None):
        """(1 - s) * distribution on the previous set + s * the new one, per site."""
        prev_active = self.active_sites(previous)
        prev_points = self.kin.site_positions[prev_active]
        torque_terms = self._torque_terms(prev_active, state.v[6:], tau_a) \
            if self._needs_torque_map else None
        prev_hull = SupportPolygon.from_points(prev_points)
        # the ZMP was kept in the support both sets share; with none shared (a single to
        # single exchange) it lies in the new set's polygon: the old set gets its own nearest
        prev = self._distribute(previous, prev_points, force, moment, prev_hull.project(zmp),
                                prev_hull, torque_terms, remember=False,
                                zmp_inside_support=True, asked_force=asked_force)
        union, new_rows, old_rows = self._union(prev_active, active)
        blended = np.zeros((len(union), 3))
        blended[new_rows] += fraction * forces
        blended[old_rows] += (1.0 - fraction) * prev.forces_in_world
        info = Distribution(blended, distribution.status,
                            distribution.solve_time_s + prev.solve_time_s)
        return union, blended, info

    def _union(self, prev_active: np.ndarray, active: np.ndarray
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(the sites of both sets, sorted; the rows of ``active`` and of ``prev_active`` in
        it), computed once per pair of the controller's own active-set arrays."""
        key = (id(prev_active), id(active))
        entry = self._unions.get(key)
        if entry is None or entry[0] is not prev_active or entry[1] is not active:
            union = np.union1d(prev_active, active)
            union.flags.writeable = False  # handed out as the tick's active sites
            entry = (prev_active, active, union, np.searchsorted(union, active),
                     np.searchsorted(union, prev_active))
            if self._spans.get(id(prev_active), (None,))[0] is prev_active \
                    and self._spans.get(id(active), (None,))[0] is active:
                self._unions[key] = entry  # both arrays live as long as the controller
        return entry[2], entry[3], entry[4]

    def _torque_terms(self, active: np.ndarray, joint_velocities: np.ndarray,
                      tau_a: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The torque layer's affine map tau = offset + map @ f for the active points
        (map = -J_S^T over the joint columns, offset = -D q' + tau_a) and the limits."""
        jac = self._rows(self.kin.site_jacobians, active)[:, :, 6:] \
            - self.kin.com_jacobian[None, :, 6:]
        tmap = -jac.reshape(3 * len(active), -1).T
        offset = -self.robot.damping_Nms * joint_velocities + tau_a
        return tmap, offset, self._torque_limits

    def _as_distribution(self, result) -> Distribution | None:
        """A user's distributor's answer as a :class:`Distribution` of float forces, or None
        (said once) when it is not one: e.g. a bare array, float32 or integer forces, a
        solve time that is not a number."""
        if not isinstance(result, Distribution):
            self._warn_distributor_once(f"returned {type(result).__name__}, not a "
                                        f"qpforce.Distribution")
            return None
        try:
            forces = np.asarray(result.forces_in_world)
        except (TypeError, ValueError):  # ragged lists
            forces = np.empty(0, dtype=object)
        if forces.dtype.kind not in "iuf":
            self._warn_distributor_once(f"returned forces that are not real numbers (dtype "
                                        f"{forces.dtype})")
            return None
        forces = forces.astype(np.float64)
        time_s = result.solve_time_s
        if isinstance(time_s, bool) or not isinstance(time_s, (int, float, np.number)):
            time_s = math.nan
        return Distribution(forces, result.status, float(time_s), result.info)

    def _warn_distributor_once(self, what: str) -> None:
        """One warning per controller for a distributor whose answer cannot be used (each
        such tick is a counted failure, replaced by the fallback)."""
        if not self._distributor_warned:
            self._distributor_warned = True
            warnings.warn(f"distributor {getattr(self.distributor, 'name', self.distributor)!r} "
                          f"{what}; its ticks are counted as solver failures and replaced by "
                          f"the fallback (the counters' solver_failures)", stacklevel=4)

    def _distribute(self, groups: tuple[str, ...], points: np.ndarray, force: np.ndarray,
                    moment: np.ndarray, zmp: np.ndarray, hull: SupportPolygon,
                    torque_terms: tuple | None = None, remember: bool = True,
                    ground_height_m: float | None = None, coplanar: bool | None = None,
                    zmp_inside_support: bool = False,
                    asked_force: np.ndarray | None = None) -> Distribution:
        """The distributor's forces for the truncated request (``force``, the ``zmp`` in
        ``hull``, ``moment``'s yaw bounded by the sole's torsion), or, with ``asked_force``
        (a distributor whose ``zmp_truncation`` is "fit"), for the wrench as the GAF asked
        it: ``asked_force`` and ``moment`` about the CoM, the same bounded yaw; a failure's
        fallback is the truncated request's either way."""
        yaw = bound_yaw_moment(moment[2], points, zmp, force[2], self._mu,
                               self.config.yaw_torsion_fraction)
        normals = self.contact_normals(groups)
        problem = ContactProblem.unchecked(
            points, self.kin.com, force, np.array([0.0, 0.0, yaw]), zmp,
            self._mu, self.config.min_point_normal_force_N, support=hull,
            torque_terms=torque_terms, normals_in_world=normals,
            ground_height_m=ground_height_m, zmp_inside_support=zmp_inside_support,
            coplanar=coplanar)
        asked = problem if asked_force is None else ContactProblem.unchecked(
            points, self.kin.com, asked_force, np.array([moment[0], moment[1], yaw]), None,
            self._mu, self.config.min_point_normal_force_N, support=hull,
            torque_terms=torque_terms, normals_in_world=normals,
            ground_height_m=ground_height_m, coplanar=coplanar)
        start = time.perf_counter()
        try:
            result = self.distributor.distribute(asked)
        except (QPForceError, np.linalg.LinAlgError):  # refused, or a factorization failed
            return self._fall_back(groups, problem, force, moment)
        except Exception as exc:  # noqa: BLE001 - a distributor's bug: counted, said once
            self._warn_distributor_once(f"raised {exc!r}")
            return self._fall_back(groups, problem, force, moment)
        if type(result) is not Distribution or type(result.forces_in_world) is not np.ndarray \
                or result.forces_in_world.dtype != np.float64 \
                or type(result.solve_time_s) is not float:
            result = self._as_distribution(result)
            if result is None:
                return self._fall_back(groups, problem, force, moment)
        if result.solve_time_s == 0.0:  # not timed by the distributor (a user's): the call's
            result = replace(result, solve_time_s=time.perf_counter() - start)  # not its own
        if result.forces_in_world.shape != (len(points), 3):
            self._warn_distributor_once(f"returned forces of shape "
                                        f"{result.forces_in_world.shape} for {len(points)} "
                                        f"contact points, not ({len(points)}, 3)")
            return self._fall_back(groups, problem, force, moment)
        if not self.fallback.usable(result):
            if result.status in USABLE and all_finite(points) and all_finite(force) \
                    and all_finite(moment):  # NaN forces claimed a success from a finite ask
                self._warn_distributor_once(f"returned non-finite forces with status "
                                            f"{result.status.value}")
            return self._fall_back(groups, problem, force, moment)
        if remember:
            self.fallback.remember(groups, result.forces_in_world)
            self.wrench_relaxations += result.status == DistributionStatus.RELAXED
            self.inaccurate_solves += result.status == DistributionStatus.INACCURATE
        return result

    def _fall_back(self, groups: tuple[str, ...], problem: ContactProblem, force: np.ndarray,
                   moment: np.ndarray) -> Distribution:
        """The fallback's forces for a failed distribution; a ``ConfigError`` instead when a
        non-finite request came from the caller's reference (a NaN or inf reference is the
        caller's bug, to be said at once, not bridged for the fallback's 20 ticks like a
        sensor's NaN or a solver's failure)."""
        if not (all_finite(force) and all_finite(moment)):
            _refuse_bad_reference(self.reference, self.robot.groups)  # raises if it is that
        return self.fallback.replace(groups, problem)

