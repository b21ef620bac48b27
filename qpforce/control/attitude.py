"""Attitude PD terms: torso (eq. 24), base heading (eq. 19) and base roll/pitch (extension).

Orientation errors are rotation vectors in the world frame, e = log(R R_ref^T), so that a
moment m = -K_P e - K_D (omega - omega_ref) (world frame, N m) turns R toward R_ref.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin


def orientation_error(rotation: np.ndarray, rotation_ref: np.ndarray) -> np.ndarray:
    """World-frame rotation vector of R R_ref^T [rad]."""
    return pin.log3(rotation @ rotation_ref.T)


def rotation_rpy(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """R = Rz(yaw) Ry(pitch) Rx(roll)."""
    return pin.rpy.rpyToMatrix(roll, pitch, yaw)


def rpy_of(rotation: np.ndarray) -> np.ndarray:
    """(roll, pitch, yaw) [rad] of R = Rz Ry Rx."""
    return pin.rpy.matrixToRpy(rotation)


def attitude_pd_moment(rotation: np.ndarray, angular_velocity: np.ndarray,
                       rotation_ref: np.ndarray, angular_velocity_ref: np.ndarray,
                       kp: np.ndarray, kd: np.ndarray) -> np.ndarray:
    """m = -K_P log(R R_ref^T) - K_D (omega - omega_ref) [N m], world frame."""
    return -kp * orientation_error(rotation, rotation_ref) - kd * (
        angular_velocity - angular_velocity_ref)


def yaw_of(rotation: np.ndarray) -> float:
    """Heading e_3 [rad]: the yaw of the body x axis projected on the ground."""
    return float(np.arctan2(rotation[1, 0], rotation[0, 0]))
