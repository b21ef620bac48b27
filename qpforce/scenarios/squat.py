"""Scenario ``squat``: balanced squatting with torso swinging (Sec. V-B, Figs. 6-7).

x_ref = y_ref = 0 (the origin is the centre of the feet, at the ankles), z_ref a sinusoid,
torso pitch reference a sinusoid; amplitudes ramp in over ``ramp_s`` after ``start_s``.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, replace
from typing import ClassVar

import numpy as np

from ..control.attitude import rotation_rpy
from ..control.balance import BOTH_FEET, BalanceReference, ControllerConfig
from ..control.gaf import GRAVITY_MPS2
from ..control.settings import known_fields
from ..errors import ConfigError, QPForceError
from ..robots.posture import standing_configuration
from ..robots.scaling import MODEL1_NOMINAL_COM_HEIGHT_M, scaled
from ..robots.spec import RobotModel
from .base import Scenario, ramped_sine, refuse_still_sine, smoothstep, validate_config

MODEL1_BELOW_NOMINAL_M = 0.01
"""The squat's mean CoM height below the nominal standing height, on Model I [m]."""
MODEL1_SQUAT_AMPLITUDE_M = 0.04
TORSO_MAX_ANGULAR_ACCELERATION_RADPS2 = 100.0
"""The torso pitch reference's largest angular acceleration amplitude, A (2 pi f)^2
[rad/s^2], that the squat takes without a warning. The reaction moment I a of the upper
body (its inertia I about the torso's pitch joint) must be carried by the soles; beyond
a = M g l / I (M the robot's mass, l half the sole's length) it alone takes the ZMP past
the toes or the heel. That bound is 6 rad/s^2 on Model I, 8 on Model II, 41 on TALOS, 46
on G1, 79 on iCub and 84 on Romeo: above 100 rad/s^2 no shipped robot could keep its soles
flat. The paper's 0.2 rad at 0.5 Hz asks 2 rad/s^2."""


@known_fields
@dataclass(frozen=True)
class SquatConfig:
    """Squat references (defaults: CoM height 0.79 m +- 4 cm (8 cm peak to peak) at 0.5 Hz,
    torso pitch +-0.2 rad at 0.5 Hz, the 2 s swing period of Fig. 6's "torso swinging for
    1-3 sec").

    Attributes:
        com_height_m: mean CoM height [m]; the robot starts standing at this height. None:
            1 cm (Model I's, scaled: :mod:`qpforce.robots.scaling`) below the robot's
            nominal standing height (0.79 m for Model I, 0.75 m for Model II), so that the
            knees are bent alike on every robot.
        squat_amplitude_m: half of the peak-to-peak CoM height motion [m]; None: 4 cm on
            Model I, scaled to the robot's legs (2.7 cm on iCub).
        squat_frequency_hz: [Hz]; below the control rate's Nyquist frequency (500 Hz at the
            1 ms tick) and, with the amplitude, asking a downward CoM acceleration
            A (2 pi f)^2 [m/s^2] below g (refused when the robot is known, at
            :meth:`SquatScenario.initial_state`: the feet cannot pull on the floor).
        torso_pitch_amplitude_rad: [rad], below pi/2 in magnitude.
        torso_frequency_hz: [Hz]; below the Nyquist frequency; with the amplitude, an
            angular acceleration amplitude A (2 pi f)^2 [rad/s^2] above
            :data:`TORSO_MAX_ANGULAR_ACCELERATION_RADPS2` (100 rad/s^2) is warned of.
        start_s: the motion starts after standing still this long [s].
        ramp_s: the amplitudes ramp in over this time [s].
        com_feedforward: add m c''_ref to the GAF (paper: off).
        duration_s: default duration [s].
    """

    com_height_m: float | None = None
    squat_amplitude_m: float | None = None
    squat_frequency_hz: float = 0.5
    torso_pitch_amplitude_rad: float = 0.2
    torso_frequency_hz: float = 0.5
    start_s: float = 0.5
    ramp_s: float = 1.0
    com_feedforward: bool = False
    duration_s: float = 10.0

    NONNEGATIVE: ClassVar[tuple[str, ...]] = ("squat_frequency_hz", "torso_frequency_hz",
                                              "start_s", "ramp_s")

    def __post_init__(self) -> None:
        validate_config(self)
        refuse_still_sine(self, "squat_frequency_hz", "squat_amplitude_m", "0.5 Hz")
        refuse_still_sine(self, "torso_frequency_hz", "torso_pitch_amplitude_rad", "0.5 Hz")
        if not abs(self.torso_pitch_amplitude_rad) < 0.5 * math.pi:
            raise ConfigError(f"SquatConfig.torso_pitch_amplitude_rad must be below pi/2 in "
                              f"magnitude (the torso horizontal) [rad]; the paper swings "
                              f"0.2 rad; got {self.torso_pitch_amplitude_rad!r}")


class SquatScenario(Scenario):
    name = "squat"
    steps = False

    def __init__(self, **config):
        self.config = SquatConfig(**config)
        self.default_duration_s = self.config.duration_s
        self.com_height_m = MODEL1_NOMINAL_COM_HEIGHT_M - MODEL1_BELOW_NOMINAL_M \
            if self.config.com_height_m is None else self.config.com_height_m
        self.squat_amplitude_m = MODEL1_SQUAT_AMPLITUDE_M \
            if self.config.squat_amplitude_m is None else self.config.squat_amplitude_m

    def initial_state(self, robot: RobotModel) -> tuple[np.ndarray, np.ndarray]:
        if self.config.com_height_m is None:
            self.com_height_m = robot.spec.nominal_com_height_m - scaled(
                None, MODEL1_BELOW_NOMINAL_M, robot)
        self.squat_amplitude_m = scaled(self.config.squat_amplitude_m,
                                        MODEL1_SQUAT_AMPLITUDE_M, robot)
        if self.config.torso_pitch_amplitude_rad and not robot.torso_axes()["pitch"]:
            warnings.warn(f"robot {robot.spec.name!r}: its torso joints "
                          f"{list(robot.spec.torso_joints)} cannot pitch the torso; the squat's "
                          f"torso pitch reference is dropped", stacklevel=2)
            self.config = replace(self.config, torso_pitch_amplitude_rad=0.0)
        q = standing_configuration(robot, self.com_height_m)
        for extreme in (-1.0, 1.0):  # the squat's lowest and highest points must be standable
            height = self.com_height_m + extreme * abs(self.squat_amplitude_m)
            try:
                standing_configuration(robot, height)
            except QPForceError as exc:
                raise ConfigError(f"the squat's amplitude {self.squat_amplitude_m:g} m about "
                                  f"{self.com_height_m:.3f} m takes the CoM to {height:.3f} m: "
                                  f"{exc}") from None
        w = 2 * math.pi * self.config.squat_frequency_hz  # below Nyquist: the config's
        if abs(self.squat_amplitude_m) * w * w >= GRAVITY_MPS2:  # the peak c''_z
            top_hz = math.sqrt(GRAVITY_MPS2 / abs(self.squat_amplitude_m)) / (2 * math.pi)
            raise ConfigError(f"the squat's {self.squat_amplitude_m:g} m at "
                              f"{self.config.squat_frequency_hz:g} Hz asks the CoM to accelerate "
                              f"downward at {abs(self.squat_amplitude_m) * w * w:.1f} m/s^2, "
                              f"faster than it falls ({GRAVITY_MPS2} m/s^2): the feet would have "
                              f"to pull on the floor; give a frequency below {top_hz:.2f} Hz "
                              f"for this amplitude, or a smaller amplitude")
        self._warn_if_the_torso_swing_is_unphysical()
        return q, np.zeros(robot.nv)

    def _warn_if_the_torso_swing_is_unphysical(self) -> None:
        """A warning when the torso pitch reference's angular acceleration amplitude
        A (2 pi f)^2 [rad/s^2] exceeds :data:`TORSO_MAX_ANGULAR_ACCELERATION_RADPS2`."""
        amplitude_rad = abs(self.config.torso_pitch_amplitude_rad)
        w = 2 * math.pi * self.config.torso_frequency_hz
        if amplitude_rad * w * w > TORSO_MAX_ANGULAR_ACCELERATION_RADPS2:
            top_hz = math.sqrt(TORSO_MAX_ANGULAR_ACCELERATION_RADPS2 / amplitude_rad) \
                / (2 * math.pi)
            warnings.warn(f"the squat's torso pitch of {amplitude_rad:g} rad at "
                          f"{self.config.torso_frequency_hz:g} Hz asks an angular acceleration "
                          f"of {amplitude_rad * w * w:.3g} rad/s^2, beyond "
                          f"{TORSO_MAX_ANGULAR_ACCELERATION_RADPS2:g} rad/s^2, whose reaction "
                          f"moment no shipped robot's soles can carry: the torso will not "
                          f"follow it; give a frequency below {top_hz:.2f} Hz for this "
                          f"amplitude, or a smaller amplitude (the paper: 0.2 rad at 0.5 Hz)",
                          stacklevel=3)

    def describe(self) -> dict:
        """The settings, the robot-scaled ones as used (after :meth:`initial_state`)."""
        return {**super().describe(), "squat_amplitude_m": self.squat_amplitude_m,
                "com_height_m": self.com_height_m}

    def reference(self, time_s: float) -> BalanceReference:
        c = self.config
        ramp = smoothstep(time_s, c.start_s, c.ramp_s)  # both sines' envelope
        z, dz, ddz = ramped_sine(time_s, self.squat_amplitude_m, c.squat_frequency_hz,
                                 c.start_s, c.ramp_s, ramp)
        pitch, dpitch, _ = ramped_sine(time_s, c.torso_pitch_amplitude_rad,
                                       c.torso_frequency_hz, c.start_s, c.ramp_s, ramp)
        return BalanceReference(
            com_position=np.array([0.0, 0.0, self.com_height_m + z]),
            com_velocity=np.array([0.0, 0.0, dz]),
            com_acceleration=np.array([0.0, 0.0, ddz]),
            torso_rotation=rotation_rpy(0.0, pitch, 0.0),
            torso_angular_velocity=np.array([0.0, dpitch, 0.0]),
            support_groups=BOTH_FEET,
        )

    def controller_config(self, base: ControllerConfig) -> ControllerConfig:
        return replace(base, com_feedforward=base.com_feedforward or self.config.com_feedforward)
