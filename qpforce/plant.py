"""The simulated robot: a MuJoCo plant with torque motors, pushes and contact sensing.

The plant loads the same MJCF as the controller's model and may differ from it on purpose
(``mass_scale`` scales every body's mass and inertia, ``mu`` the ground friction). It
exposes only what a real robot would: a :class:`RobotState`, contact flags, and for analysis
the measured contact forces and ZMP.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from .errors import ConfigError
from .robots.spec import RobotModel
from .state import RobotState, mujoco_to_pinocchio, pinocchio_to_mujoco


@dataclass(frozen=True)
class Push:
    """An external force on a body: ``force_N`` (world, N) from ``start_s`` for ``duration_s``."""

    start_s: float
    force_N: tuple[float, float, float]
    duration_s: float
    body: str = "pelvis"

    def active(self, time_s: float) -> bool:
        return self.start_s <= time_s < self.start_s + self.duration_s

    @classmethod
    def parse(cls, text: str, body: str = "pelvis") -> Push:
        """``T:FX,FY,FZ:DUR`` (s, N, s), e.g. ``2.0:150,0,0:0.2``."""
        try:
            t, f, d = text.split(":")
            fx, fy, fz = (float(x) for x in f.split(","))
            push = cls(float(t), (fx, fy, fz), float(d), body)
        except ValueError:
            raise ConfigError(
                f"bad push {text!r}; expected T:FX,FY,FZ:DUR, e.g. 2.0:150,0,0:0.2") from None
        if push.duration_s <= 0 or push.start_s < 0 or not np.all(np.isfinite(push.force_N)):
            raise ConfigError(f"bad push {text!r}: start >= 0, duration > 0, finite force")
        return push


class MujocoPlant:
    """MuJoCo simulation of a :class:`RobotModel`'s MJCF at its own time step."""

    def __init__(self, robot: RobotModel, mass_scale: float = 1.0, mu: float | None = None):
        if not np.isfinite(mass_scale) or mass_scale <= 0:
            raise ConfigError(f"mass_scale must be > 0, got {mass_scale}")
        self.robot = robot
        self.model = mujoco.MjModel.from_xml_path(str(robot.spec.mjcf_path))
        self.model.opt.enableflags |= int(mujoco.mjtEnableBit.mjENBL_ENERGY)
        if mass_scale != 1.0:
            self.model.body_mass[1:] *= mass_scale
            self.model.body_inertia[1:] *= mass_scale
        if mu is not None:
            if not np.isfinite(mu) or mu < 0:
                raise ConfigError(f"mu must be >= 0, got {mu}")
            self.model.geom_friction[:, 0] = mu
        self.data = mujoco.MjData(self.model)
        self.dt = float(self.model.opt.timestep)
        self._floor = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_GEOM, "floor")
        # actuator k drives joint robot.joint_names[k]: build the ctrl permutation
        act_joint = [self.model.joint(int(self.model.actuator_trnid[a, 0])).name
                     for a in range(self.model.nu)]
        missing = set(robot.joint_names) - set(act_joint)
        if missing:
            raise ConfigError(f"joints without a motor in the MJCF: {sorted(missing)}")
        self._ctrl_index = np.array([robot.joint_names.index(j) for j in act_joint])
        self._gear = self.model.actuator_gear[:, 0].copy()
        body_of_group = {g: mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, b)
                         for g, b in robot.spec.contact_bodies.items()}
        self._group_of_body = {b: g for g, b in body_of_group.items()}
        self.groups = list(body_of_group)
        self._q = np.empty(self.model.nq)
        self._v = np.empty(self.model.nv)
        self._force6 = np.zeros(6)
        self._pushes: list[Push] = []
        self._push_bodies: dict[str, int] = {}

    # -- state ---------------------------------------------------------------------------
    def reset(self, q: np.ndarray, v: np.ndarray | None = None) -> None:
        """Set the state from pinocchio (q, v)."""
        qpos, qvel = pinocchio_to_mujoco(q, np.zeros(self.model.nv) if v is None else v)
        mujoco.mj_resetData(self.model, self.data)
        self.data.qpos[:] = qpos
        self.data.qvel[:] = qvel
        mujoco.mj_forward(self.model, self.data)

    @property
    def time_s(self) -> float:
        return float(self.data.time)

    def state(self) -> RobotState:
        """The measured state (pinocchio convention) with per-foot contact flags."""
        q, v = mujoco_to_pinocchio(self.data.qpos, self.data.qvel)
        flags = dict.fromkeys(self.groups, False)
        for i in range(self.data.ncon):
            c = self.data.contact[i]
            for geom in (c.geom1, c.geom2):
                group = self._group_of_body.get(int(self.model.geom_bodyid[geom]))
                if group is not None:
                    flags[group] = True
        return RobotState(q, v, self.time_s, flags)

    # -- actuation -----------------------------------------------------------------------
    def add_pushes(self, pushes: list[Push]) -> None:
        for p in pushes:
            if p.body not in self._push_bodies:
                bid = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, p.body)
                if bid < 0:
                    raise ConfigError(f"push body {p.body!r} is not in the model")
                self._push_bodies[p.body] = bid
        self._pushes.extend(pushes)

    def push_force(self, time_s: float) -> tuple[int, np.ndarray]:
        """(body id, force) of the pushes active at ``time_s`` (summed; one body assumed)."""
        total, body = np.zeros(3), -1
        for p in self._pushes:
            if p.active(time_s):
                total += p.force_N
                body = self._push_bodies[p.body]
        return body, total

    def step(self, torques_Nm: np.ndarray) -> None:
        """Apply joint torques (robot joint order) and pushes, advance one time step."""
        self.data.ctrl[:] = torques_Nm[self._ctrl_index] / self._gear
        self.data.xfrc_applied[:] = 0.0
        body, force = self.push_force(self.time_s)
        if body >= 0:
            self.data.xfrc_applied[body, :3] = force
        mujoco.mj_step(self.model, self.data)

    # -- measurements for analysis -------------------------------------------------------
    def contact_measurements(self) -> tuple[dict[str, np.ndarray], np.ndarray, float, bool]:
        """Per-group total ground force on the robot (world, N), the measured ZMP (x, y),
        the total normal force [N], and whether a non-foot body touches the floor."""
        per_group = {g: np.zeros(3) for g in self.groups}
        moment_xy = np.zeros(2)
        normal_total = 0.0
        other = False
        for i in range(self.data.ncon):
            c = self.data.contact[i]
            if self._floor not in (c.geom1, c.geom2):
                continue
            robot_geom = c.geom2 if c.geom1 == self._floor else c.geom1
            group = self._group_of_body.get(int(self.model.geom_bodyid[robot_geom]))
            mujoco.mj_contactForce(self.model, self.data, i, self._force6)
            frame = c.frame.reshape(3, 3)
            force_world = frame.T @ self._force6[:3]  # force of geom1 on geom2
            if c.geom1 != self._floor:
                force_world = -force_world
            if group is None:
                other = True
                continue
            per_group[group] += force_world
            moment_xy += force_world[2] * c.pos[:2]
            normal_total += force_world[2]
        zmp = moment_xy / normal_total if normal_total > 1e-6 else np.full(2, np.nan)
        return per_group, zmp, normal_total, other

    def kinetic_energy(self) -> float:
        """K = 1/2 qvel^T M qvel [J] (MuJoCo's own computation, armature included)."""
        return float(self.data.energy[1])

    def push_power(self, time_s: float) -> float:
        """v . f of the active push at the pushed body's CoM [W]."""
        body, force = self.push_force(time_s)
        if body < 0:
            return 0.0
        vel = np.zeros(6)
        mujoco.mj_objectVelocity(self.model, self.data, mujoco.mjtObj.mjOBJ_BODY, body, vel, 0)
        return float(vel[3:] @ force)

    def com(self) -> np.ndarray:
        """Whole-robot CoM (world) from MuJoCo [m]."""
        return self.data.subtree_com[1].copy()
