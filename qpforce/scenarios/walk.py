"""Walking scenarios with Symmetric Walking Control (Sec. V-C, Figs. 11-12).

``driven-walk``: balancing off (f_xu = f_yu = 0), CoM height held at 0.8 m, walking started by
a push, then the paper's pushes on the base link (0.1 s each): 1500 N from the front, 1500 N
from the back, 1000 N from the left, 1000 N from the right, 500 N from the left.
``speed-walk``: SWC plus CoM velocity feedback through f_u toward 1 m/s, with a -1500 N push
at 4-4.1 s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace
from typing import ClassVar

import numpy as np

from ..checks import is_real
from ..control.balance import BalanceController, BalanceReference, ControllerConfig
from ..control.gaf import GRAVITY_MPS2
from ..control.gains import PDGains
from ..control.settings import known_fields
from ..control.swc import SWCConfig, SymmetricWalkingController
from ..errors import ConfigError
from ..robots.posture import com_height_for_hip_fraction, standing_configuration
from ..robots.scaling import MODEL1_NOMINAL_COM_HEIGHT_M, mass_scale, scaled, stance_scale
from ..robots.spec import RobotModel
from ..sim.conditions import PlantConditions
from ..sim.plant import Push
from .base import Scenario, validate_config

MODEL1_START_PUSH_N = 375.0
SWC_LENGTHS = ("stride_m", "clearance_m", "touchdown_height_m", "max_stride_m")
"""The SWC settings that are lengths, scaled with the legs when the SWC config is unset."""

PAPER_DRIVEN_PUSHES = (
    (-1500.0, 0.0), (1500.0, 0.0), (0.0, -1000.0), (0.0, 1000.0), (0.0, -500.0))


@known_fields
@dataclass(frozen=True)
class WalkConfig:
    """Walking references and pushes.

    Attributes:
        com_height_m: held CoM height [m]; None: the gait's walking height, with the hips
            ``hip_height_fraction`` of the leg length above the soles (0.67 m on Model I),
            and under conditions that take the paper's settings (``--conditions paper``) the
            paper's height, the robot's nominal standing height (0.80 m on Model I). At the
            paper's height Model I's legs are nearly straight (hips at 0.90 of the leg
            length), so a foot reaches only 0.29 m ahead of the hip on the ground; with the
            knees bent to 2/3 the reach is 0.49 m, what the steps after a push need on a
            plant with joint ranges and torque limits (docs/walking.md).
        hip_height_fraction: the walking height's hip pitch axes above the soles over the leg
            length (:func:`~qpforce.robots.posture.com_height_for_hip_fraction`).
        start_push_N, start_push_s: the push that starts the walk (about 0.5 m/s); None:
            375 N on Model I's 75 kg, in proportion to the robot's mass.
        swc_start_s: SWC takes over from double support at this time [s].
        speed_mps: desired forward CoM speed (None: externally driven, no feedback).
        speed_gain_Ns_per_m: K_D of the CoM velocity feedback (speed-walk).
        speed_integral_gain_N_per_m: K_I of its integral term (0: proportional only). The
            proportional loop acts through the ZMP, which is truncated at the sole's edge for
            most of a 1 m/s step, so it alone leaves a steady error (0.78-0.84 m/s at the
            knee-bent height with K_D = 200-400 N s/m, 0.88-0.99 at 0.80 m); with (K_D, K_I) =
            (250, 200) the walk holds 1.01 m/s and regains it within 3 s of the paper's
            -1500 N push (docs/walking.md, the speed loop). See
            :meth:`~qpforce.control.swc.SymmetricWalkingController.speed_integral_force`.
        pushes: (start [s], fx [N], fy [N]) on the base link, 0.1 s each.
        push_offset_s: every push of ``pushes`` starts this much later [s] (the same
            sequence at another gait phase).
        swc: SWC parameters; None: :class:`SWCConfig`'s defaults with their lengths
            (stride, clearance, touchdown height, maximum stride) scaled to the robot's legs
            and the feet's lateral offset to its stance (:mod:`qpforce.robots.scaling`; the
            defaults themselves on Model I; under conditions with the paper's settings, with
            eq. 22's exchange test as printed, its unbraked descent and the torso held in the
            world frame, ``exchange="away-from-stance", landing="horizontal",
            torso="world"``). An ``swc.*`` setting (``--set swc.placement=capture-point``)
            replaces that field of these; an SWC config given is used as it is, at Model
            I's sizes.
        duration_s: default duration [s].

    The pushes (``pushes``) are forces as given, the paper's for Model I.
    """

    com_height_m: float | None = None
    hip_height_fraction: float = 2.0 / 3.0
    start_push_N: float | None = None
    start_push_s: float = 0.2
    swc_start_s: float = 0.3
    speed_mps: float | None = None
    speed_gain_Ns_per_m: float = 250.0
    speed_integral_gain_N_per_m: float = 200.0
    pushes: tuple[tuple[float, float, float], ...] = ()
    push_duration_s: float = 0.1
    push_offset_s: float = 0.0
    swc: SWCConfig | None = None
    duration_s: float = 25.0

    NONNEGATIVE: ClassVar[tuple[str, ...]] = ("start_push_s", "swc_start_s",
                                              "speed_gain_Ns_per_m",
                                              "speed_integral_gain_N_per_m", "push_duration_s")

    def __post_init__(self) -> None:
        validate_config(self)
        if self.swc is not None and not isinstance(self.swc, SWCConfig):
            raise ConfigError(f"WalkConfig.swc must be an SWCConfig (or None: the walk's "
                              f"own), got {self.swc!r}; set its fields as swc.stride_m=...")
        for push in self.pushes:
            if len(push) != 3 or not all(is_real(x) and math.isfinite(x) for x in push):
                raise ConfigError(f"WalkConfig.pushes must be (time s, fx N, fy N) triples, "
                                  f"e.g. [[5.0, -1500, 0]], got {push!r} in {self.pushes!r}")
        if self.pushes and self.push_duration_s <= 0:
            raise ConfigError(f"WalkConfig.push_duration_s must be > 0 s (each of the walk's "
                              f"pushes lasts this long; 0.1 s by default), got "
                              f"{self.push_duration_s!r}")
        starts = [t + self.push_offset_s for t, _, _ in self.pushes]
        if starts and min(starts) < 0:
            first = min(t for t, _, _ in self.pushes)
            raise ConfigError(f"the walk's push at {first:g} s starts at {min(starts):g} s with "
                              f"push_offset_s {self.push_offset_s:g} s, before the run: give "
                              f"push_offset_s >= {-first:g} s and push times >= 0")
        if not 0.0 < self.hip_height_fraction < 1.0:
            raise ConfigError(f"hip_height_fraction must be in (0, 1) (1: straight legs), got "
                              f"{self.hip_height_fraction!r}")
        loop = ("speed_gain_Ns_per_m", "speed_integral_gain_N_per_m")
        idle = self.changed(loop) if self.speed_mps is None else []
        if idle:  # the speed loop acts only with a desired speed (the speed walk's)
            raise ConfigError(f"{' and '.join(idle)} set{'s' if len(idle) == 1 else ''} the "
                              f"speed loop, which a walk without speed_mps (the driven walk: "
                              f"no speed feedback) does not have, so it would change nothing; "
                              f"give speed_mps too (e.g. speed_mps=0.5) or drop it")
        for names, needs, reason in (
                (("push_offset_s", "push_duration_s"), not self.pushes,
                 "the walk has no pushes (pushes=none) to shift or to time"),
                (("start_push_s",), self.start_push_N == 0,
                 "start_push_N=0 gives no starting push to time"),
                (("hip_height_fraction",), self.com_height_m is not None,
                 "com_height_m gives the walking height")):
            idle = self.changed(names) if needs else []
            if idle:
                raise ConfigError(f"{' and '.join(idle)} would change nothing: {reason}; "
                                  f"drop {' and '.join(idle)}")

    def changed(self, names: tuple[str, ...]) -> list[str]:
        """Those of the settings ``names`` that differ from their defaults."""
        defaults = {f.name: f.default for f in fields(self)}
        return [n for n in names if getattr(self, n) != defaults[n]]


class WalkScenario(Scenario):
    """SWC walking; ``name`` is ``driven-walk`` or ``speed-walk``."""

    def __init__(self, name: str = "driven-walk", **config):
        self.name = name
        if "pushes" in config:
            try:
                if isinstance(config["pushes"], str) or any(
                        isinstance(p, str) for p in config["pushes"] or ()):
                    raise TypeError  # not read letter by letter
                config["pushes"] = tuple(tuple(p) for p in (config["pushes"] or ()))
            except TypeError:
                raise ConfigError(f"pushes must be a list of (time s, fx N, fy N) triples, e.g. "
                                  f"[[5.0, -1500, 0]], got {config['pushes']!r} (a push as "
                                  f"'T:FX,FY,FZ:DURATION' is what the CLI's --push takes)"
                                  ) from None
        self.config = WalkConfig(**config)
        self.default_duration_s = self.config.duration_s
        self.swc = self.config.swc or SWCConfig()
        self.com_height_m = MODEL1_NOMINAL_COM_HEIGHT_M if self.config.com_height_m is None \
            else self.config.com_height_m
        self.paper_settings = False  # the paper's CoM height and SWC rules (when unset)
        self.start_push_N = MODEL1_START_PUSH_N if self.config.start_push_N is None \
            else self.config.start_push_N
        self._swc_given: tuple[str, ...] | None = None  # None: config.swc used as it is

    def given_nested(self, head: str, names: tuple[str, ...]) -> None:
        """``swc.*`` settings: those fields of ``config.swc``, the rest the walk's own."""
        if head == "swc":
            self._swc_given = names

    def _size_to(self, robot: RobotModel) -> None:
        """The unset heights, lengths and the starting push sized to ``robot``."""
        c = self.config
        if c.com_height_m is not None:
            self.com_height_m = c.com_height_m
        elif self.paper_settings:
            if c.changed(("hip_height_fraction",)):
                raise ConfigError(f"hip_height_fraction {c.hip_height_fraction:g} sets the "
                                  f"knee-bent walking height, which conditions with the "
                                  f"paper's settings (--conditions paper) replace by the "
                                  f"paper's ({robot.spec.nominal_com_height_m:g} m), so it "
                                  f"would change nothing; give com_height_m instead, or "
                                  f"realistic conditions")
            self.com_height_m = robot.spec.nominal_com_height_m
        else:
            self.com_height_m = com_height_for_hip_fraction(robot, c.hip_height_fraction)
        if c.speed_mps is not None and self.com_height_m > 0:  # (<= 0: the posture refuses it)
            self._check_walkable_speed(c.speed_mps)
        self.start_push_N = c.start_push_N if c.start_push_N is not None else \
            MODEL1_START_PUSH_N * mass_scale(robot)
        if c.swc is None or self._swc_given is not None:
            d = SWCConfig(exchange="away-from-stance", landing="horizontal", torso="world") \
                if self.paper_settings else SWCConfig()
            given = {k: getattr(c.swc, k) for k in self._swc_given or ()}
            self.swc = replace(
                d, **{k: scaled(None, getattr(d, k), robot) for k in SWC_LENGTHS},
                lateral_half_separation_m=d.lateral_half_separation_m * stance_scale(robot))
            if given:  # the swc.* settings over the walk's own
                self.swc = replace(self.swc, **given)

    def _check_walkable_speed(self, speed_mps: float) -> None:
        """A ``ConfigError`` for a speed at or beyond sqrt(g h), h the walking CoM height: the
        Froude number 1, where the stance leg's inverted pendulum would leave the ground."""
        froude_speed = math.sqrt(GRAVITY_MPS2 * self.com_height_m)
        if abs(speed_mps) >= froude_speed:
            raise ConfigError(f"speed_mps {speed_mps:g} m/s cannot be walked at a CoM height "
                              f"of {self.com_height_m:.3f} m: a walk stays below sqrt(g h) = "
                              f"{froude_speed:.2f} m/s (Froude number 1, where the stance leg's "
                              f"inverted pendulum would leave the ground)")

    def use_conditions(self, conditions: PlantConditions) -> None:
        """Under conditions that take the paper's settings, the paper's CoM height, eq. 22's
        exchange test as printed (``SWCConfig.exchange``), its unbraked descent
        (``SWCConfig.landing``) and the torso held in the world frame (``SWCConfig.torso``)."""
        self.paper_settings = conditions.paper_settings

    def initial_state(self, robot: RobotModel) -> tuple[np.ndarray, np.ndarray]:
        self._size_to(robot)
        return standing_configuration(robot, self.com_height_m), np.zeros(robot.nv)

    def describe(self) -> dict:
        """The settings, the robot-sized ones as used (after :meth:`initial_state`)."""
        from dataclasses import asdict

        return {**super().describe(), "com_height_m": self.com_height_m,
                "start_push_N": self.start_push_N, "swc": asdict(self.swc)}

    def reference(self, time_s: float) -> BalanceReference:
        c = self.config
        v = np.zeros(3)
        if c.speed_mps is not None and time_s >= c.swc_start_s:
            v[0] = c.speed_mps
        return BalanceReference(com_position=np.array([0.0, 0.0, self.com_height_m]),
                                com_velocity=v)

    def controller_config(self, base: ControllerConfig) -> ControllerConfig:
        c = self.config
        g = base.gains
        kp, kd = g.com.kp_vector, g.com.kd_vector
        kp[:2] = 0.0
        kd[:2] = 0.0 if c.speed_mps is None else c.speed_gain_Ns_per_m
        gains = replace(g, com=PDGains(tuple(kp), tuple(kd)))
        # the speed loop's integral term and the placement law's capture brake reach the GAF
        # as a desired acceleration (m c''_ref)
        return replace(base, gains=gains, transition_s=self.swc.exchange_transition_s,
                       gate_with_contact_flags=True,
                       com_feedforward=base.com_feedforward or (
                           c.speed_mps is not None and c.speed_integral_gain_N_per_m > 0)
                       or self.swc.placement_law().brakes)

    def make_controller(self, robot: RobotModel, distributor, config: ControllerConfig):
        self._size_to(robot)
        return SymmetricWalkingController(
            BalanceController(robot, distributor, config), self.swc,
            start_s=self.config.swc_start_s,
            speed_integral_gain_N_per_m=self.config.speed_integral_gain_N_per_m)

    def pushes(self) -> list[Push]:
        c = self.config
        return self.starting_pushes() + [Push(t + c.push_offset_s, (fx, fy, 0.0),
                                              c.push_duration_s) for t, fx, fy in c.pushes]

    def starting_pushes(self) -> list[Push]:
        """The push that starts the walk (``start_push_N`` at ``start_push_s``)."""
        c = self.config
        return [Push(c.start_push_s, (self.start_push_N, 0.0, 0.0), 0.1)] \
            if self.start_push_N else []


def driven_walk(**config) -> WalkScenario:
    config.setdefault("pushes", tuple((5.0 + 4.0 * i, fx, fy)
                                      for i, (fx, fy) in enumerate(PAPER_DRIVEN_PUSHES)))
    return WalkScenario("driven-walk", **config)


def speed_walk(**config) -> WalkScenario:
    config.setdefault("speed_mps", 1.0)
    config.setdefault("pushes", ((4.0, -1500.0, 0.0),))
    config.setdefault("duration_s", 12.0)
    return WalkScenario("speed-walk", **config)
