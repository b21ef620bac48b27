"""Attitude PD terms: torso (eq. 24), base heading (eq. 19) and base roll/pitch (extension).

Orientation errors are rotation vectors in the world frame, e = log(R R_ref^T), so that a
moment m = -K_P e - K_D (omega - omega_ref) (world frame, N m) turns R toward R_ref.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from numba import njit


def orientation_error(rotation: np.ndarray, rotation_ref: np.ndarray) -> np.ndarray:
    """World-frame rotation vector of R R_ref^T [rad] (R itself when R_ref is the shared
    identity, :data:`IDENTITY`: the product would return R's entries unchanged)."""
    if rotation_ref is IDENTITY:
        return pin.log3(rotation)
    if isinstance(rotation, np.ndarray) and isinstance(rotation_ref, np.ndarray) \
            and rotation.dtype == np.float64 and rotation_ref.dtype == np.float64:
        return pin.log3(relative_rotation(rotation, rotation_ref))
    # a user's lists or integers: numpy's product of them as floats
    return pin.log3(np.asarray(rotation, dtype=float) @ np.asarray(rotation_ref, dtype=float).T)


@njit(cache=True)
def relative_rotation(rotation: np.ndarray, rotation_ref: np.ndarray) -> np.ndarray:
    """R R_ref^T (3, 3): numpy's ``rotation @ rotation_ref.T`` (the same BLAS product, so the
    same bits) without its per-call cost."""
    return rotation @ rotation_ref.T


IDENTITY = np.eye(3)
"""The identity rotation, read-only and shared (the references' default attitude)."""
IDENTITY.flags.writeable = False


def rotation_rpy(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """R = Rz(yaw) Ry(pitch) Rx(roll)."""
    return pin.rpy.rpyToMatrix(roll, pitch, yaw)


def rpy_of(rotation: np.ndarray) -> np.ndarray:
    """(roll, pitch, yaw) [rad] of R = Rz Ry Rx."""
    return pin.rpy.matrixToRpy(rotation)


def rpy_of_rotations(rotations: np.ndarray) -> np.ndarray:
    """(roll, pitch, yaw) (n, 3) [rad] of rotations (n, 3, 3), R = Rz Ry Rx, pitch in
    [-pi/2, pi/2]: :func:`rpy_of` for many at once (an analysis helper, not the loop's)."""
    r = np.asarray(rotations, dtype=float)
    return np.stack([np.arctan2(r[:, 2, 1], r[:, 2, 2]),
                     np.arctan2(-r[:, 2, 0], np.hypot(r[:, 0, 0], r[:, 1, 0])),
                     np.arctan2(r[:, 1, 0], r[:, 0, 0])], axis=1)


def rotation_angles(rotations: np.ndarray) -> np.ndarray:
    """Rotation angles |log(R)| (n,) [rad] of rotations (n, 3, 3), in [0, pi]: the norm of
    :func:`orientation_error` for many at once, theta = atan2(|vee(R - R^T)| / 2,
    (tr R - 1) / 2), accurate near 0 and pi."""
    r = np.asarray(rotations, dtype=float)
    vee = np.stack([r[:, 2, 1] - r[:, 1, 2], r[:, 0, 2] - r[:, 2, 0],
                    r[:, 1, 0] - r[:, 0, 1]], axis=1)
    cos = 0.5 * (np.trace(r, axis1=1, axis2=2) - 1.0)
    return np.arctan2(0.5 * np.linalg.norm(vee, axis=1), cos)


def attitude_pd_moment(rotation: np.ndarray, angular_velocity: np.ndarray,
                       rotation_ref: np.ndarray, angular_velocity_ref: np.ndarray,
                       kp: np.ndarray, kd: np.ndarray) -> np.ndarray:
    """m = -K_P log(R R_ref^T) - K_D (omega - omega_ref) [N m], world frame."""
    return pd_moment(-kp, orientation_error(rotation, rotation_ref), kd,
                     angular_velocity - angular_velocity_ref)


@njit(cache=True)
def pd_moment(neg_kp: np.ndarray, error: np.ndarray, kd: np.ndarray,
              rate: np.ndarray) -> np.ndarray:
    """(-K_P) e - K_D rate [N m]: :func:`attitude_pd_moment`'s law with -K_P given negated
    (per-tick callers hold it so) and the rate error given (omega itself for omega_ref = 0)."""
    return neg_kp * error - kd * rate


def yaw_of(rotation: np.ndarray) -> float:
    """Heading e_3 [rad]: the yaw of the body x axis projected on the ground."""
    return float(np.arctan2(rotation[1, 0], rotation[0, 0]))
