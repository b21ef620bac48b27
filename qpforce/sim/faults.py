"""Faults between the plant and the controller: what a real robot's sensing and actuation add.

A :class:`Faults` describes them (all off by default); a :class:`FaultInjector` applies them
every control tick, from its own seeded random generator, so a run is reproducible:

- **latency**: the controller is given the state measured ``latency_ticks`` ticks ago and its
  torques are applied at once (the measurement-to-torque delay of a robot's bus, estimator
  and drivers, 1 tick = the plant's time step, 1 ms for the shipped robots);
- **sensor noise** (white, Gaussian, independent per tick and axis): joint positions [rad]
  and velocities [rad/s], the base attitude [rad] (a rotation of the measured base by a
  random rotation vector), the base's angular [rad/s] and linear [m/s] velocity;
- **actuation**: white torque noise [N m] and a first-order lag of bandwidth
  ``actuator_bandwidth_hz`` between the commanded and the applied torque;
- **contact flags**: a flag that is True reads False with ``contact_dropout_probability`` per
  tick and group, a False one True with ``false_contact_probability``.

The log keeps the plant's true state (:func:`qpforce.sim.loop.simulate` records it with a
kinematics of its own when faults are on); the controller sees only what it is given.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import asdict, dataclass, fields

import numpy as np
import pinocchio as pin

from ..checks import is_integer, is_real
from ..control.settings import known_fields
from ..control.state import RobotState
from ..errors import ConfigError


@known_fields
@dataclass(frozen=True)
class Faults:
    """What the controller's sensing and the actuators add to a perfect plant (0: none).

    Attributes:
        latency_ticks: the controller sees the state of this many ticks ago.
        joint_position_noise_rad, joint_velocity_noise_radps: encoder noise (std).
        base_attitude_noise_rad: std of each component of the base attitude error
            (a rotation vector, base frame).
        base_angular_velocity_noise_radps, base_linear_velocity_noise_mps: base twist noise.
        torque_noise_Nm: std of the noise added to every applied joint torque.
        actuator_bandwidth_hz: first-order lag of the applied torques (None: none).
        contact_dropout_probability, false_contact_probability: per tick and group.
        seed: of the noise and the contact-flag faults.
    """

    latency_ticks: int = 0
    joint_position_noise_rad: float = 0.0
    joint_velocity_noise_radps: float = 0.0
    base_attitude_noise_rad: float = 0.0
    base_angular_velocity_noise_radps: float = 0.0
    base_linear_velocity_noise_mps: float = 0.0
    torque_noise_Nm: float = 0.0
    actuator_bandwidth_hz: float | None = None
    contact_dropout_probability: float = 0.0
    false_contact_probability: float = 0.0
    seed: int = 0

    def __post_init__(self) -> None:
        if not is_integer(self.latency_ticks) or self.latency_ticks < 0:
            raise ConfigError(f"latency_ticks must be an integer >= 0 (control ticks), got "
                              f"{self.latency_ticks!r}")
        if not is_integer(self.seed) or self.seed < 0:
            raise ConfigError(f"seed must be an integer >= 0, got {self.seed!r}")
        object.__setattr__(self, "latency_ticks", int(self.latency_ticks))  # numpy's: Python's
        object.__setattr__(self, "seed", int(self.seed))
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name in ("latency_ticks", "seed") or (
                    f.name == "actuator_bandwidth_hz" and value is None):
                continue
            if f.name == "actuator_bandwidth_hz":
                if not is_real(value) or not math.isfinite(value) or value <= 0:
                    raise ConfigError(f"actuator_bandwidth_hz must be a finite number > 0 "
                                      f"[Hz] (None: no lag), got {value!r}")
            elif not is_real(value) or not math.isfinite(value) or value < 0:
                raise ConfigError(f"fault {f.name} must be a finite number >= 0, got {value!r}")
            object.__setattr__(self, f.name, float(value))
        for name in ("contact_dropout_probability", "false_contact_probability"):
            if getattr(self, name) > 1:
                raise ConfigError(f"{name} must be in [0, 1], got {getattr(self, name)!r}")

    @classmethod
    def from_settings(cls, settings: dict) -> Faults:
        """From ``KEY=VALUE`` settings (the CLI's ``--fault``); unknown keys list the valid."""
        valid = [f.name for f in fields(cls)]
        if not isinstance(settings, dict):
            raise ConfigError(f"Faults.from_settings takes a dict of fault settings, e.g. "
                              f"{{'latency_ticks': 5}}, got {settings!r:.60}; faults: "
                              f"{', '.join(valid)}")
        unknown = sorted(set(settings) - set(valid))
        if unknown:
            raise ConfigError(f"unknown fault {unknown[0]!r}; faults: {', '.join(valid)}")
        faults = cls(**settings)
        if "seed" in settings and not faults.random:
            raise ConfigError(f"seed={settings['seed']!r} seeds the noises and the contact-flag "
                              f"faults, and none is given: alone it changes nothing; give one "
                              f"too (e.g. joint_position_noise_rad=0.001), or drop seed")
        return faults

    @property
    def active(self) -> bool:
        """True when any fault is on."""
        return any(getattr(self, f.name) not in (0, 0.0, None)
                   for f in fields(self) if f.name != "seed")

    @property
    def random(self) -> bool:
        """True when a fault drawn from the seeded generator is on (a noise or a contact-flag
        fault): what ``seed`` changes."""
        return any(getattr(self, f.name) for f in fields(self)
                   if f.name.endswith(("_noise_rad", "_noise_radps", "_noise_mps", "_noise_Nm",
                                       "_probability")))

    def describe(self) -> dict:
        """The settings as plain values (metrics.json)."""
        return asdict(self)


def latency_s(faults: Faults | None, robot) -> float:
    """The injected latency in seconds on ``robot``'s plant (ticks x the MJCF's time step);
    what a controller that knows its latency is told (``ControllerConfig.latency_s``)."""
    if faults is None or not faults.latency_ticks:
        return 0.0
    import mujoco

    timestep = mujoco.MjModel.from_xml_path(str(robot.spec.mjcf_path)).opt.timestep
    return faults.latency_ticks * float(timestep)


class FaultInjector:
    """Applies :class:`Faults` every tick: :meth:`sense` on the measured state before the
    controller, :meth:`actuate` on its torques before the plant (stateful, one per run)."""

    def __init__(self, faults: Faults, n_joints: int, dt_s: float):
        self.faults = faults
        self.rng = np.random.default_rng(faults.seed)
        self._delayed: deque[RobotState] = deque(maxlen=faults.latency_ticks + 1)
        self._applied: np.ndarray | None = None
        bandwidth = faults.actuator_bandwidth_hz
        self._lag = 1.0 if bandwidth is None else 1.0 - math.exp(-2.0 * math.pi * bandwidth * dt_s)
        self.n_joints = n_joints
        self.dropouts = 0
        self.false_contacts = 0

    def sense(self, state: RobotState) -> RobotState:
        """What the controller is given for the measured ``state`` (the state of
        ``latency_ticks`` ticks ago while the run is younger than that: the first)."""
        self._delayed.append(state)
        measured = self._delayed[0]
        f = self.faults
        q, v = measured.q.copy(), measured.v.copy()
        if f.base_attitude_noise_rad:
            quat = pin.Quaternion(q[6], q[3], q[4], q[5])  # (w, x, y, z); q holds x, y, z, w
            noisy = quat.toRotationMatrix() @ pin.exp3(
                self.rng.normal(0.0, f.base_attitude_noise_rad, 3))
            q[3:7] = pin.Quaternion(noisy).coeffs()
        if f.joint_position_noise_rad:
            q[7:] += self.rng.normal(0.0, f.joint_position_noise_rad, len(q) - 7)
        if f.base_linear_velocity_noise_mps:
            v[0:3] += self.rng.normal(0.0, f.base_linear_velocity_noise_mps, 3)
        if f.base_angular_velocity_noise_radps:
            v[3:6] += self.rng.normal(0.0, f.base_angular_velocity_noise_radps, 3)
        if f.joint_velocity_noise_radps:
            v[6:] += self.rng.normal(0.0, f.joint_velocity_noise_radps, len(v) - 6)
        return RobotState(q, v, measured.time_s, self._contact_flags(measured.contact_flags))

    def _contact_flags(self, flags: dict[str, bool]) -> dict[str, bool]:
        f = self.faults
        if not (f.contact_dropout_probability or f.false_contact_probability):
            return dict(flags)
        out = {}
        for group, flag in flags.items():
            if flag and self.rng.random() < f.contact_dropout_probability:
                flag = False
                self.dropouts += 1
            elif not flag and self.rng.random() < f.false_contact_probability:
                flag = True
                self.false_contacts += 1
            out[group] = flag
        return out

    def actuate(self, torques_Nm: np.ndarray) -> np.ndarray:
        """The torques the motors apply for the commanded ``torques_Nm`` [N m]."""
        f = self.faults
        tau = np.asarray(torques_Nm, dtype=float)
        if self._applied is None:
            self._applied = tau.copy()
        else:
            self._applied += self._lag * (tau - self._applied)
        out = self._applied.copy()
        if f.torque_noise_Nm:
            out += self.rng.normal(0.0, f.torque_noise_Nm, len(out))
        return out

    def counters(self) -> dict[str, int]:
        """Contact-flag faults injected."""
        return {"contact_dropouts": self.dropouts, "false_contacts": self.false_contacts}
