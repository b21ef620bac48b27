"""Scenario ``reach``: continuous reaching with a leg while balancing on the other
(Sec. V-B, Figs. 9-10).

Timeline: stand; move the CoM over the stance sole's centre (``shift_s``); switch to single
support (the controller blends the forces over its ``transition_s``); lift the swing foot
(``lift_s``); then its target follows 0.2 Hz sinusoids in x, y and z (eq. 14, paper gains
1000 / 10). The CoM height is not controlled, only damped (K_PC = 0 vertically, K_DC = 500
kept); the horizontal CoM is regulated to the stance sole's centre (100, 50).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import ClassVar

import numpy as np
import pinocchio as pin

from ..control.balance import BOTH_FEET, BalanceReference, ControllerConfig
from ..control.floating import FloatingPointTarget
from ..control.gains import PDGains
from ..control.settings import known_fields
from ..errors import ConfigError
from ..robots.posture import standing_configuration
from ..robots.scaling import scaled, sole_y_m
from ..robots.spec import RobotModel
from .base import Scenario, ramped_sine, smoothstep, validate_config

MODEL1_DOUBLE_SUPPORT_FRACTION = 0.7
MODEL1_LIFT_HEIGHT_M = 0.06
MODEL1_AMPLITUDE_M = (0.10, 0.05, 0.03)


@known_fields
@dataclass(frozen=True)
class ReachConfig:
    """Reach references (sinusoid amplitudes about the lifted swing-foot position).

    Attributes:
        stance, swing: contact groups.
        com_height_m: standing CoM height [m]; None: the robot's nominal standing height
            (``nominal_com_height_m`` of its description: 0.80 m for Model I).
        shift_start_s, shift_s: the CoM moves to the stance sole centre over this [s].
        double_support_fraction: in double support the CoM goes only this fraction of the
            way to the stance sole centre (0.7: 3.9 cm of 5.5), where the closed form still
            loads every corner (its admissible ZMP region is the inner half of each sole);
            the rest of the way is made in single support, over ``shift_s`` again. None:
            0.7, but on a robot whose soles are narrow for its stance (G1, iCub) that point
            would lie at or past the stance sole's inner edge; it is then moved in to
            ``double_support_min_depth`` of the sole's width inside that edge. A fraction
            given is used as it is.
        double_support_min_depth: see above, in [0, 0.5] (0.25: the middle of the sole's
            inner half).
        hold_s: wait this long after the shift before switching to single support, so the
            soft horizontal CoM loop (omega_n = 1.15 rad/s) has arrived (docs/design.md,
            support switches) [s].
        lift_s: the swing foot rises to ``lift_height_m`` over this after the switch [s].
        lift_height_m: None: 6 cm on Model I, scaled to the robot's legs
            (:mod:`qpforce.robots.scaling`).
        amplitude_m: (x, y, z) amplitudes of the swing-foot target [m]; y (>= 0) moves outward.
            None: (10, 5, 3) cm on Model I, scaled to the robot's legs.
        frequency_hz: 0.2 Hz in the paper.
        ramp_s: the sinusoids ramp in over this [s].
        swing_gains: eq. 14 PD (paper: 1000 N/m, 10 N s/m).
        compensate_swing_force: add the swing PD force to the GAF (eq. 15). Off by default:
            the swing foot's force is internal, and compensating it moved the CoM with the
            leg (horizontal CoM RMS 19 / 14 mm with it, 6 / 6 mm without; swing RMS 1-3 mm
            either way). The moment compensation (eq. 20 generalised) stays on.
        duration_s: default duration [s].
    """

    stance: str = "left_foot"
    swing: str = "right_foot"
    com_height_m: float | None = None
    shift_start_s: float = 0.3
    shift_s: float = 2.0
    double_support_fraction: float | None = None
    double_support_min_depth: float = 0.25
    hold_s: float = 1.0
    lift_s: float = 1.0
    lift_height_m: float | None = None
    amplitude_m: tuple[float, float, float] | None = None
    frequency_hz: float = 0.2
    ramp_s: float = 1.0
    swing_gains: tuple[float, float] = (1000.0, 10.0)
    compensate_swing_force: bool = False
    duration_s: float = 15.0

    NONNEGATIVE: ClassVar[tuple[str, ...]] = ("shift_start_s", "shift_s", "hold_s", "lift_s",
                                              "frequency_hz", "lift_height_m", "ramp_s")

    def __post_init__(self) -> None:
        validate_config(self)
        PDGains.checked(self.swing_gains, "ReachConfig.swing_gains")
        if self.double_support_fraction is not None \
                and not 0.0 <= self.double_support_fraction <= 1.0:
            raise ConfigError(f"ReachConfig.double_support_fraction must be in [0, 1] (the "
                              f"share of the way to the stance sole's centre made in double "
                              f"support), got {self.double_support_fraction!r}")
        if self.stance == self.swing:
            raise ConfigError(f"ReachConfig.stance and swing must be two different feet, got "
                              f"{self.stance!r} for both (e.g. stance='left_foot', "
                              f"swing='right_foot')")
        if self.amplitude_m is not None:
            try:
                amplitude = np.asarray(self.amplitude_m, dtype=float)
            except (TypeError, ValueError):
                amplitude = None
            if amplitude is None or amplitude.shape != (3,) or not np.isfinite(amplitude).all():
                raise ConfigError(f"ReachConfig.amplitude_m must be 3 finite numbers, the "
                                  f"(x, y, z) amplitudes of the swing foot's target [m], e.g. "
                                  f"(0.1, 0.05, 0.03); None: Model I's scaled to the robot; "
                                  f"got {self.amplitude_m!r}")
            if amplitude[1] < 0:  # 1 - cos: 0..2 a_y, outward only when a_y >= 0
                raise ConfigError(f"ReachConfig.amplitude_m's y must be >= 0: the swing foot "
                                  f"moves 0..2 y outward, away from the stance foot, and a "
                                  f"negative y would swing it inward, {-2 * amplitude[1]:g} m "
                                  f"toward and through the stance foot; got "
                                  f"{self.amplitude_m!r} (x and z may be negative: a sine's "
                                  f"phase)")
        if self.frequency_hz == 0:
            raise ConfigError("ReachConfig.frequency_hz must be > 0 (the swing foot's "
                              "sinusoids, 0.2 Hz in the paper; amplitude_m=(0, 0, 0) holds "
                              "the lifted foot still), got 0")
        if not 0.0 <= self.double_support_min_depth <= 0.5:
            raise ConfigError(f"ReachConfig.double_support_min_depth must be in [0, 0.5] (a "
                              f"fraction of the sole's width inside its inner edge; 0.5 is "
                              f"the sole's centre), got {self.double_support_min_depth!r}")


class ReachScenario(Scenario):
    name = "reach"
    steps = False

    def __init__(self, **config):
        amplitude = config.get("amplitude_m")
        if isinstance(amplitude, (list, np.ndarray)):  # a tuple, as the frozen config holds
            config["amplitude_m"] = tuple(amplitude)  # (anything else: ReachConfig says)
        self.config = ReachConfig(**config)
        self.lift_height_m = MODEL1_LIFT_HEIGHT_M
        self.amplitude_m = MODEL1_AMPLITUDE_M
        self.com_height_m = self.config.com_height_m
        self._double_support_fraction = MODEL1_DOUBLE_SUPPORT_FRACTION \
            if self.config.double_support_fraction is None \
            else self.config.double_support_fraction
        self.default_duration_s = self.config.duration_s
        self._stance_centre: np.ndarray | None = None
        self._swing_start: np.ndarray | None = None

    @property
    def switch_time_s(self) -> float:
        return self.config.shift_start_s + self.config.shift_s + self.config.hold_s

    @property
    def lift_start_s(self) -> float:
        return self.switch_time_s + self.config.shift_s

    @property
    def reach_start_s(self) -> float:
        return self.lift_start_s + self.config.lift_s

    def initial_state(self, robot: RobotModel) -> tuple[np.ndarray, np.ndarray]:
        for role in ("stance", "swing"):
            group = getattr(self.config, role)
            if group not in robot.foot_groups:
                raise ConfigError(f"ReachConfig.{role} must be one of {robot.spec.name}'s feet "
                                  f"{list(robot.foot_groups)}, got {group!r}")
        height = robot.spec.nominal_com_height_m if self.config.com_height_m is None \
            else self.config.com_height_m
        self.com_height_m = height
        q = standing_configuration(robot, height)
        data = robot.model.createData()
        pin.framesForwardKinematics(robot.model, data, q)
        self._com0 = pin.centerOfMass(robot.model, data, q).copy()
        self._stance_centre = robot.group_centre(data, self.config.stance)
        self._swing_start = robot.group_centre(data, self.config.swing)
        self._outward = np.sign(self._swing_start[1] - self._stance_centre[1]) or -1.0
        c = self.config
        self.lift_height_m = scaled(c.lift_height_m, MODEL1_LIFT_HEIGHT_M, robot)
        self.amplitude_m = tuple(c.amplitude_m) if c.amplitude_m is not None else tuple(
            scaled(None, a, robot) for a in MODEL1_AMPLITUDE_M)
        below = abs(self.amplitude_m[2]) - self.lift_height_m
        if below > 0:  # the sole would be driven into the floor it was lifted from
            raise ConfigError(f"the reach's swing-foot target would go {100 * below:.1f} cm "
                              f"into the floor: it is lifted {self.lift_height_m:g} m "
                              f"(lift_height_m) and swings +-{abs(self.amplitude_m[2]):g} m "
                              f"vertically (amplitude_m's z); give |z| <= lift_height_m")
        self._check_within_reach(robot, data)
        # the CoM's double-support goal: the fraction of the way, but inside the stance sole
        self._double_support_fraction = MODEL1_DOUBLE_SUPPORT_FRACTION \
            if c.double_support_fraction is None else c.double_support_fraction
        if c.double_support_fraction is None:
            sole_y = sole_y_m(robot, data, c.stance)
            inner = sole_y.min() if self._outward < 0 else sole_y.max()  # facing the swing
            deepest = inner - self._outward * c.double_support_min_depth * np.ptp(sole_y)
            start_y, goal_y = self._com0[1], self._stance_centre[1]
            mid_y = start_y + self._double_support_fraction * (goal_y - start_y)
            if self._outward * (mid_y - deepest) > 0:  # short of that depth into the sole
                self._double_support_fraction = (deepest - start_y) / (goal_y - start_y)
        return q, np.zeros(robot.nv)

    def _check_within_reach(self, robot: RobotModel, data) -> None:
        """A ConfigError when a corner of the swing target's box (x +-a_x, y 0..2 a_y
        outward, z +-a_z about the lifted foot) lies farther from the swing leg's hip pitch
        axis than the straight leg (:attr:`RobotModel.leg_length_m`): the hip taken where it
        stands, moved with the CoM onto the stance foot (the pelvis follows the CoM)."""
        chain = robot.spec.sagittal_chains[self.config.swing]
        hip = data.oMi[robot.model.getJointId(chain[0])].translation.copy()
        hip[:2] += self._stance_centre[:2] - self._com0[:2]
        lifted = self._swing_start + np.array([0.0, 0.0, self.lift_height_m])

        def farthest(amplitude) -> float:
            ax, ay, az = (abs(a) for a in amplitude)
            corners = np.array([lifted + (x, self._outward * y, z) for x in (-ax, ax)
                                for y in (0.0, 2 * ay) for z in (-az, az)])
            return float(np.linalg.norm(corners - hip, axis=1).max())

        distance = farthest(self.amplitude_m)
        if distance > robot.leg_length_m:
            default = tuple(round(scaled(None, a, robot), 4) for a in MODEL1_AMPLITUDE_M)
            raise ConfigError(
                f"the reach's swing-foot target comes {distance:.3f} m from the swing hip, "
                f"beyond {robot.spec.name}'s straight leg ({robot.leg_length_m:.3f} m, hip "
                f"pitch axis to sole): amplitude_m {tuple(self.amplitude_m)} with "
                f"lift_height_m {self.lift_height_m:g} m; give smaller amplitudes (the "
                f"default {default} comes {farthest(default):.3f} m from it)")

    def describe(self) -> dict:
        """The settings, the robot-scaled ones as used (after :meth:`initial_state`)."""
        return {**super().describe(), "lift_height_m": self.lift_height_m,
                "com_height_m": self.com_height_m,
                "amplitude_m": list(self.amplitude_m),
                "double_support_fraction": self._double_support_fraction}

    def swing_target(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """Swing-foot centre reference (position, velocity) [m, m/s]."""
        c = self.config
        lift, dlift, _ = smoothstep(t, self.lift_start_s, c.lift_s)
        pos = self._swing_start.copy()
        vel = np.zeros(3)
        pos[2] += self.lift_height_m * lift
        vel[2] += self.lift_height_m * dlift
        ax, ay, az = self.amplitude_m
        ramp = smoothstep(t, self.reach_start_s, c.ramp_s)  # x's, y's and z's envelope
        x, dx, _ = ramped_sine(t, ax, c.frequency_hz, self.reach_start_s, c.ramp_s, ramp)
        # y: outward, 1 - cos keeps it from crossing toward the stance foot
        yc, dyc, _ = ramped_sine(t + 0.25 / c.frequency_hz, ay, c.frequency_hz,
                                 self.reach_start_s + 0.25 / c.frequency_hz, c.ramp_s)
        e, de, _ = ramp
        y, dy = self._outward * (ay * e - yc), self._outward * (ay * de - dyc)
        z, dz, _ = ramped_sine(t, az, c.frequency_hz, self.reach_start_s, c.ramp_s, ramp)
        pos += (x, y, z)
        vel += (dx, dy, dz)
        return pos, vel

    def reference(self, time_s: float) -> BalanceReference:
        c = self.config
        start = self._com0.copy()
        goal = np.array([self._stance_centre[0], self._stance_centre[1], self._com0[2]])
        mid = start + np.array([1.0, self._double_support_fraction, 1.0]) * (goal - start)
        s1, ds1, _ = smoothstep(time_s, c.shift_start_s, c.shift_s)
        s2, ds2, _ = smoothstep(time_s, self.switch_time_s, c.shift_s)
        com = start + s1 * (mid - start) + s2 * (goal - mid)
        com_vel = ds1 * (mid - start) + ds2 * (goal - mid)
        if time_s < self.switch_time_s:
            return BalanceReference(com_position=com, com_velocity=com_vel,
                                    support_groups=BOTH_FEET)
        pos, vel = self.swing_target(time_s)
        kp, kd = c.swing_gains
        target = FloatingPointTarget(c.swing, pos, vel, gains=PDGains(kp, kd),
                                     rotation=np.eye(3),
                                     compensate_force=c.compensate_swing_force)
        return BalanceReference(com_position=com, com_velocity=com_vel,
                                support_groups=(c.stance,), floating_points=(target,))

    def controller_config(self, base: ControllerConfig) -> ControllerConfig:
        g = base.gains
        kp, kd = g.com.kp_vector, g.com.kd_vector
        kp[2] = 0.0  # CoM height only damped (Sec. V-B)
        gains = replace(g, com=PDGains(tuple(kp), tuple(kd)))
        return replace(base, gains=gains)
