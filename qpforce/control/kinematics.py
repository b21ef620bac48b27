"""CoM and contact-point kinematics with pinocchio (the controller's model).

Computes, into preallocated arrays, everything the torque layer and the GAF need:
- the CoM c, its velocity and its Jacobian J_C (3, nv), world frame [m, m/s];
- each contact site's position p_j and linear Jacobian J_pj (3, nv), world-aligned
  (pinocchio LOCAL_WORLD_ALIGNED), so that J_Sj = J_pj - J_C = d(p_j - c)/dq (Sec. III-C);
- base and torso rotations (world) and angular velocities (world) and the torso's angular
  Jacobian (for eq. 24).
"""

from __future__ import annotations

import math
import time

import numpy as np
import pinocchio as pin

from ..errors import ConfigError, InvalidProblemError
from ..robots.spec import RobotModel

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


QUATERNION_NORM_TOLERANCE = 1e-9
"""|q_xyzw|^2 - 1 beyond which the base quaternion is normalized (a state from MuJoCo or from
a rotation matrix is within 1e-15) [-]."""
QUATERNION_NORM_LIMIT = 0.01
"""|q_xyzw|^2 - 1 beyond which the base quaternion is refused as no rotation [-]."""


def _with_unit_quaternion(q: np.ndarray, norm2: float) -> np.ndarray:
    """A copy of ``q`` with its base quaternion (q[3:7], xyzw) normalized; an
    :class:`InvalidProblemError` when it is too far from unit norm to be a rotation
    (pinocchio would read a scaled one as a rotation scaled by |q|^2)."""
    if not abs(norm2 - 1.0) <= QUATERNION_NORM_LIMIT:
        raise InvalidProblemError(
            f"the state's base orientation q[3:7] must be a unit quaternion (x, y, z, w), got "
            f"{np.asarray(q[3:7]).tolist()} of norm {math.sqrt(max(norm2, 0.0)):.6g}: "
            f"normalize it (a rotation's quaternion has norm 1; the identity is (0, 0, 0, 1))")
    unit = np.array(q, dtype=float)
    unit[3:7] /= math.sqrt(norm2)
    return unit


class Kinematics:
    """A pinocchio workspace for one robot; call :meth:`update` once per control tick."""

    def __init__(self, robot: RobotModel):
        if not isinstance(robot, RobotModel):
            raise ConfigError(f"Kinematics is built from a RobotModel, e.g. "
                              f"qpforce.robots.load('model1'), got {robot!r:.80}")
        self.robot = robot
        self.model = robot.model
        self.data = self.model.createData()
        n_sites = len(robot.site_names)
        nv = self.model.nv
        self._site_ids = [robot.frame_id(s) for s in robot.site_names]
        self._torso_joint = robot.torso_joint_id
        self._frame_offsets = robot.frame_offsets
        self._torso_offset = robot.frame_offsets.get(robot.torso_joint_id)
        self._group_joint = {
            g: self.model.frames[robot.frame_id(robot.site_names[sl.start])].parentJoint
            for g, sl in robot.group_slices.items()}
        self.com = np.zeros(3)
        self.com_velocity = np.zeros(3)
        self.com_jacobian = np.zeros((3, nv))
        self.site_positions = np.zeros((n_sites, 3))
        self.site_jacobians = np.zeros((n_sites, 3, nv))
        self.base_rotation = np.eye(3)
        self.base_angular_velocity = np.zeros(3)
        self.torso_rotation = np.eye(3)
        self.torso_angular_velocity = np.zeros(3)
        self.torso_angular_jacobian = np.zeros((3, nv))
        self.update_time_s = 0.0
        """Wall time of the last :meth:`update` [s] (what pinocchio costs inside a tick)."""

    def update(self, q: np.ndarray, v: np.ndarray) -> None:
        """Forward kinematics, CoM, Jacobians at (q, v) [pinocchio convention]."""
        start = time.perf_counter()
        model, data = self.model, self.data
        try:
            qx, qy, qz, qw = q[3:7].tolist()
        except (TypeError, ValueError, AttributeError, IndexError):
            raise self._state_error(q, v) from None
        norm2 = qx * qx + qy * qy + qz * qz + qw * qw
        if abs(norm2 - 1.0) > QUATERNION_NORM_TOLERANCE:  # NaN: a sensor's, counted later
            q = _with_unit_quaternion(q, norm2)
        # also the forward kinematics and the joint Jacobians data.J (world frame)
        try:
            self.com_jacobian[:] = pin.jacobianCenterOfMass(model, data, q, False)
            self.com[:] = data.com[0]
            np.dot(self.com_jacobian, v, out=self.com_velocity)
        except (TypeError, ValueError):  # pinocchio's and numpy's messages name neither
            raise self._state_error(q, v) from None
        pin.updateFramePlacements(model, data)
        for k, fid in enumerate(self._site_ids):
            self.site_positions[k] = data.oMf[fid].translation
            self.site_jacobians[k] = pin.getFrameJacobian(model, data, fid, _LWA)[:3]
        self.base_rotation[:] = data.oMi[1].rotation
        np.dot(self.base_rotation, v[3:6], out=self.base_angular_velocity)
        self.torso_rotation[:] = data.oMi[self._torso_joint].rotation
        if self._torso_offset is not None:  # a torso frame not upright at the zero posture
            self.torso_rotation[:] = self.torso_rotation @ self._torso_offset
        self.torso_angular_jacobian[:] = pin.getJointJacobian(
            model, data, self._torso_joint, _LWA
        )[3:]
        np.dot(self.torso_angular_jacobian, v, out=self.torso_angular_velocity)
        self.update_time_s = time.perf_counter() - start

    def _state_error(self, q, v) -> InvalidProblemError:
        """What a state of the wrong shape or kind is told."""
        kinds = [type(x).__name__ for x in (q, v) if not isinstance(x, np.ndarray)]
        got = f"got {' and '.join(kinds)}: give numpy arrays (np.asarray(q, dtype=float))" \
            if kinds else f"got shapes {np.shape(q)} and {np.shape(v)}"
        return InvalidProblemError(
            f"the state must be q of {self.model.nq} and v of {self.model.nv} numbers as "
            f"numpy arrays (pinocchio's convention: the free flyer's position and xyzw "
            f"quaternion, then the joints), {got}")

    def group_frame(self, group: str, v: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(rotation, angular velocity (world), angular Jacobian (3, nv)) of the body that
        carries ``group``'s contact sites (valid after :meth:`update`)."""
        rotation, jac = self.group_attitude(group)
        return rotation, jac @ v, jac

    def group_attitude(self, group: str) -> tuple[np.ndarray, np.ndarray]:
        """(rotation (world), angular Jacobian (3, nv), world-aligned) of the body that
        carries ``group``'s contact sites: :meth:`group_frame` without the velocity."""
        joint = self._group_joint[group]
        jac = pin.getJointJacobian(self.model, self.data, joint, _LWA)[3:]
        rotation = self.data.oMi[joint].rotation.copy()
        if joint in self._frame_offsets:  # relative to the body's attitude when flat
            rotation = rotation @ self._frame_offsets[joint]
        return rotation, jac

    def site_velocities(self, v: np.ndarray) -> np.ndarray:
        """Linear velocities (n_sites, 3) of the contact sites, world frame [m/s]."""
        return self.site_jacobians @ v
