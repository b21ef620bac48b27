"""Scenario ``table-lean``: Model II leaning with both hands on a table (multi-contact,
Fig. 4(b)-style contact set: feet and hands all contact points, alpha = 16).

The robot stands, its arms placed by inverse kinematics so that each hand's flat end face
rests level on a table in front of it (the table is added to the plant's scene at the
hands' height). The support set is both feet and both hands from the start; the CoM
reference then sways forward and back toward the table (x sinusoid), so the hands take a
varying share of the weight. The distributor decides that share (``pinv``: the minimum-norm
wrench forces, the generalisation of eq. 10 to non-coplanar points; the QPs: the same,
corrected by each contact's friction cone).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import ClassVar

import numpy as np
import pinocchio as pin

from ..control.balance import BalanceReference, ControllerConfig
from ..control.gains import STIFF_GAINS, PDGains
from ..control.settings import known_fields
from ..errors import ConfigError
from ..robots.posture import standing_configuration
from ..robots.scaling import scaled
from ..robots.spec import RobotModel
from .base import Scenario, ramped_sine, refuse_still_sine, smoothstep, validate_config

HANDS = ("left_hand", "right_hand")
MODEL2_SIZES_M = {"hand_forward_m": 0.36, "table_height_m": 0.92, "lean_m": 0.10,
                  "sway_amplitude_m": 0.03, "table_margin_m": 0.06}
"""The table-lean's lengths on Model II [m] (its legs are Model I's)."""
LEAN_START_S = 0.2
"""The CoM's lean toward the table starts at this time [s] and ends at ``start_s``."""


@known_fields
@dataclass(frozen=True)
class TableLeanConfig:
    """Table and sway settings (Model II's reach: shoulders about 1.28 m high).

    Attributes:
        hand_forward_m: hands' contact-face centres this far in front of the feet centre [m].
        table_height_m: table top height [m] (where the hand faces rest).
        lean_m: mean CoM shift toward the table from its initial position [m], over
            [0.2 s, ``start_s``] (``LEAN_START_S``); the hands' share of the weight grows
            with it.
        sway_amplitude_m, sway_frequency_hz: CoM x sinusoid about the lean [m, Hz].
        start_s, ramp_s: the sway starts after this long (>= 0.2 s, when the lean starts)
            and ramps in over ``ramp_s`` [s].
        table_margin_m: the table's near edge (toward the robot) is this far behind the
            hands' rear contact corners: the hands rest that far in from it [m], >= 0, the
            edge kept in front of the feet's toes.
        com_feedforward: add m c''_ref to the GAF (on: the sway is above the bandwidth of the
            paper's horizontal CoM gains, sqrt(100 / 75) rad/s = 0.18 Hz).
        stiff_horizontal_gains: use the ``stiff`` preset's horizontal CoM gains (900, 500):
            with the paper's (100, 50) the CoM lags 4 cm behind the lean (measured: CoM x
            RMS 40 mm instead of 9 mm with the QP distributors).
        duration_s: default duration [s].

    The lengths left None take Model I's and Model II's values (:data:`MODEL2_SIZES_M`)
    scaled to the robot's legs (:mod:`qpforce.robots.scaling`).
    """

    hand_forward_m: float | None = None
    table_height_m: float | None = None
    lean_m: float | None = None
    sway_amplitude_m: float | None = None
    sway_frequency_hz: float = 0.25
    start_s: float = 2.0
    ramp_s: float = 1.0
    table_margin_m: float | None = None
    com_feedforward: bool = True
    stiff_horizontal_gains: bool = True
    duration_s: float = 10.0

    NONNEGATIVE: ClassVar[tuple[str, ...]] = ("sway_frequency_hz", "start_s", "ramp_s")

    def __post_init__(self) -> None:
        validate_config(self)
        refuse_still_sine(self, "sway_frequency_hz", "sway_amplitude_m", "0.25 Hz")
        if self.start_s < LEAN_START_S:
            raise ConfigError(f"TableLeanConfig.start_s must be >= {LEAN_START_S:g} s: the lean "
                              f"goes from {LEAN_START_S:g} s to start_s, then the sway starts "
                              f"(2 s by default), got {self.start_s!r}")
        if any(v is not None and v <= 0 for v in (self.table_height_m, self.hand_forward_m)):
            raise ConfigError("table_height_m and hand_forward_m must be > 0")


def place_hands(robot: RobotModel, q: np.ndarray, targets: dict[str, np.ndarray],
                chains: dict[str, tuple[str, str, str]]) -> np.ndarray:
    """``q`` with each hand group's contact-face centre at its target and the face level.

    Newton's method (finite differences) on (shoulder pitch, elbow, wrist pitch) per arm:
    residual (centre x - target x, centre z - target z, x-component of the hand's z axis).
    """
    model, data = robot.model, robot.model.createData()
    q = q.copy()
    for group, joints in chains.items():
        idx = [robot.q_index(j) for j in joints]
        target = targets[group]
        body = robot.frame_id(robot.spec.contact_bodies[group])

        def residual(x, idx=idx, group=group, target=target, body=body):
            qq = q.copy()
            qq[idx] = x
            pin.framesForwardKinematics(model, data, qq)
            c = robot.group_centre(data, group)
            return np.array([c[0] - target[0], c[2] - target[2],
                             data.oMf[body].rotation[0, 2]])

        x = np.array([-0.6, -0.6, 1.2])
        for _ in range(60):
            r = residual(x)
            if np.max(np.abs(r)) < 1e-10:
                break
            jac = np.column_stack([(residual(x + 1e-7 * e) - r) / 1e-7 for e in np.eye(3)])
            x = x - np.linalg.lstsq(jac, r, rcond=None)[0]
        if np.max(np.abs(residual(x))) > 1e-6:
            raise ConfigError(f"{group} cannot reach the table at {target} (try a table "
                              f"closer or higher: hand_forward_m, table_height_m)")
        q[idx] = x
    return q


class TableLeanScenario(Scenario):
    name = "table-lean"
    steps = False
    default_robot = "model2"
    camera_azimuth_deg = 60.0  # video: from the side, the table does not hide the robot

    def __init__(self, **config):
        self.config = TableLeanConfig(**config)
        self.default_duration_s = self.config.duration_s
        self.sizes_m = {k: v if getattr(self.config, k) is None else getattr(self.config, k)
                        for k, v in MODEL2_SIZES_M.items()}
        self._com0 = np.zeros(3)
        self._hands: dict[str, np.ndarray] = {}
        self._feet: tuple[str, ...] = ("left_foot", "right_foot")

    def initial_state(self, robot: RobotModel) -> tuple[np.ndarray, np.ndarray]:
        missing = [g for g in HANDS if g not in robot.groups]
        if missing:
            raise ConfigError(f"table-lean needs hand contact groups {HANDS}; robot "
                              f"{robot.spec.name!r} has {robot.groups} (use --robot model2)")
        self.sizes_m = {k: scaled(getattr(self.config, k), v, robot)
                        for k, v in MODEL2_SIZES_M.items()}
        size = self.sizes_m
        q = standing_configuration(robot)
        self._feet = robot.foot_groups
        data = robot.model.createData()
        pin.framesForwardKinematics(robot.model, data, q)
        feet = np.mean([robot.group_centre(data, g) for g in robot.foot_groups], axis=0)
        chains, targets = {}, {}
        for group in HANDS:
            side = robot.spec.contact_bodies[group][0]  # "l" / "r"
            chains[group] = (f"{side}_shoulder_pitch", f"{side}_elbow", f"{side}_wrist_pitch")
            y = robot.group_centre(data, group)[1]
            targets[group] = np.array([feet[0] + size["hand_forward_m"], y,
                                       size["table_height_m"]])
        q = place_hands(robot, q, targets, chains)
        pin.framesForwardKinematics(robot.model, data, q)
        self._com0 = pin.centerOfMass(robot.model, data, q).copy()
        self._hands = {g: robot.group_centre(data, g) for g in HANDS}
        self._hand_rear_x = min(
            data.oMf[robot.frame_id(s)].translation[0]
            for g in HANDS for s in robot.site_names[robot.group_slices[g]])
        self._check_table_and_lean(robot, data)
        return q, np.zeros(robot.nv)

    def _check_table_and_lean(self, robot: RobotModel, data) -> None:
        """A ``ConfigError`` unless the table's near edge lies between the feet's toes and
        the hands' rear corners (``table_margin_m`` >= 0: the hands on the table; the edge in
        front of the toes: the box clear of the legs) and the CoM's lean and sway stay
        between the heels and the hands' rear corners (the support's extent along x)."""
        feet_x = [data.oMf[robot.frame_id(s)].translation[0]
                  for g in robot.foot_groups for s in robot.site_names[robot.group_slices[g]]]
        heel_x, toe_x = min(feet_x), max(feet_x)
        margin, room = self.sizes_m["table_margin_m"], self._hand_rear_x - toe_x
        forward = self.sizes_m["hand_forward_m"]
        if room <= 0:  # no margin puts the table's edge in front of the toes
            raise ConfigError(
                f"hand_forward_m {forward:g} m puts the hands' rear corners at x = "
                f"{self._hand_rear_x:.3f} m, not in front of the toes (x = {toe_x:.3f} m): "
                f"the table under the hands would stand in the legs; give hand_forward_m > "
                f"{forward - room:.3f} m")
        if not 0.0 <= margin < room:
            raise ConfigError(
                f"table_margin_m must be in [0, {room:.3f}) m: the table's "
                f"near edge lies that far behind the hands' rear corners (x = "
                f"{self._hand_rear_x:.3f} m), so below 0 the hands miss the table and beyond "
                f"it the table reaches past the toes (x = {toe_x:.3f} m) into the legs; got "
                f"{margin:g}" + (f" (its default; or give hand_forward_m > "
                                 f"{forward - room + margin:.3f} m)"
                                 if self.config.table_margin_m is None and margin > 0 else ""))
        lean, sway = self.sizes_m["lean_m"], self.sizes_m["sway_amplitude_m"]
        low, high = self._com0[0] + lean - sway, self._com0[0] + lean + sway
        if not (heel_x < low and high < self._hand_rear_x):
            raise ConfigError(
                f"lean_m {lean:g} with sway_amplitude_m {sway:g} moves the CoM over x = "
                f"{low:.3f}..{high:.3f} m, beyond the support from the heels (x = {heel_x:.3f} "
                f"m) to the hands' rear corners (x = {self._hand_rear_x:.3f} m): give a lean "
                f"within it")

    def describe(self) -> dict:
        """The settings, the robot-scaled lengths as used (after :meth:`initial_state`)."""
        return {**super().describe(), **self.sizes_m}

    def scene_editor(self):
        return self.edit_scene

    def edit_scene(self, spec) -> None:
        """Add the table (a static box whose top is at the hands' contact sites)."""
        import mujoco

        if not self._hands:
            raise ConfigError("table-lean: initial_state() must run before the scene is built")
        top = float(np.mean([h[2] for h in self._hands.values()]))
        front = self._hand_rear_x - self.sizes_m["table_margin_m"]
        depth, half_width = 0.5, 0.6
        floor = spec.geom("floor")
        body = spec.worldbody.add_body(name="table", pos=[front + depth / 2, 0.0, top / 2])
        body.add_geom(name="table_top", type=mujoco.mjtGeom.mjGEOM_BOX,
                      size=[depth / 2, half_width, top / 2], rgba=[0.55, 0.4, 0.3, 1.0],
                      friction=floor.friction, solref=floor.solref, contype=1, conaffinity=1)

    def reference(self, time_s: float) -> BalanceReference:
        c, lean_m = self.config, self.sizes_m["lean_m"]
        x, dx, ddx = ramped_sine(time_s, self.sizes_m["sway_amplitude_m"], c.sway_frequency_hz,
                                 c.start_s, c.ramp_s)
        lean, dlean, ddlean = smoothstep(time_s, LEAN_START_S, c.start_s - LEAN_START_S)
        com = self._com0 + np.array([lean_m * lean + x, 0.0, 0.0])
        return BalanceReference(
            com_position=com,
            com_velocity=np.array([lean_m * dlean + dx, 0.0, 0.0]),
            com_acceleration=np.array([lean_m * ddlean + ddx, 0.0, 0.0]),
            support_groups=(*self._feet, *HANDS))

    def controller_config(self, base: ControllerConfig) -> ControllerConfig:
        config = replace(base, com_feedforward=base.com_feedforward or self.config.com_feedforward)
        if self.config.stiff_horizontal_gains:
            kp, kd = base.gains.com.kp_vector, base.gains.com.kd_vector
            kp[:2], kd[:2] = STIFF_GAINS.com.kp_vector[:2], STIFF_GAINS.com.kd_vector[:2]
            config = replace(config, gains=replace(base.gains, com=PDGains(tuple(kp), tuple(kd))))
        return config
