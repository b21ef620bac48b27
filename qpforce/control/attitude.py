"""Attitude PD terms: torso (eq. 24), base heading (eq. 19) and base roll/pitch (extension).

Orientation errors are rotation vectors in the world frame, e = log(R R_ref^T), so that a
moment m = -K_P e - K_D (omega - omega_ref) (world frame, N m) turns R toward R_ref.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from numba import njit


def orientation_error(rotation: np.ndarray, rotation_ref: np.ndarray) -> np.ndarray:
    """World-frame rotation vector log(R R_ref^T) [rad] (log(R) itself when R_ref is the
    shared identity, :data:`IDENTITY`: the product would return R's entries unchanged), by
    :func:`log3_into` (pinocchio's ``log3`` near pi)."""
    if isinstance(rotation, np.ndarray) and rotation.dtype == np.float64 \
            and rotation.shape == (3, 3):
        out = np.empty(3)
        if rotation_ref is IDENTITY:
            if log3_into(rotation, out):
                return out
            return pin.log3(rotation)
        if isinstance(rotation_ref, np.ndarray) and rotation_ref.dtype == np.float64 \
                and rotation_ref.shape == (3, 3):
            if relative_log3_into(rotation, rotation_ref, out):
                return out
            return pin.log3(relative_rotation(rotation, rotation_ref))
    # a user's lists or integers: numpy's product of them as floats
    reference = np.asarray(rotation_ref, dtype=float)
    if reference.shape != (3, 3) or not is_rotation(reference):
        raise ValueError("the attitude reference is not a 3 x 3 rotation matrix")
    product = np.asarray(rotation, dtype=float) @ reference.T
    return pin.log3(product)


_EPS = float(np.finfo(float).eps)
_PREC2 = _EPS ** (1.0 / 3.0)
"""pinocchio's ``TaylorSeriesExpansion<double>::precision<2>()``: eps^(1/3)."""


@njit(cache=True)
def _norm3(a: float, b: float, c: float) -> float:
    """|(a, b, c)| as Eigen's vectorised norm of a column: (a^2 + b^2) + c^2."""
    return np.sqrt(a * a + b * b + c * c)


@njit(cache=True)
def log3_into(rotation: np.ndarray, out: np.ndarray) -> bool:
    """log(R) (3,) [rad] into ``out``, pinocchio 3's ``log3`` with its operations in its order
    (R re-orthonormalised: c0 / |c0|, c1 / |c1|, c2 = c0 x c1, c0 = c1 x c2; theta = acos((tr
    - 1) / 2), its expansion sqrt(2 (1 - cos) + eps^2) near 0 and pi; log = theta / sin(theta)
    vee(R - R^T) / 2, the series 1 + n/6 + 3 n^2/40 below eps^(1/3)). Returns False, ``out``
    untouched, where pinocchio takes its singular branch (cos theta < -1 + eps^(1/3), theta
    near pi): the caller asks pinocchio then."""
    r00, r10, r20 = rotation[0, 0], rotation[1, 0], rotation[2, 0]
    r01, r11, r21 = rotation[0, 1], rotation[1, 1], rotation[2, 1]
    n0 = _norm3(r00, r10, r20)
    a0, a1, a2 = r00 / n0, r10 / n0, r20 / n0
    n1 = _norm3(r01, r11, r21)
    b0, b1, b2 = r01 / n1, r11 / n1, r21 / n1
    c0, c1, c2 = a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0
    a0, a1, a2 = b1 * c2 - b2 * c1, b2 * c0 - b0 * c2, b0 * c1 - b1 * c0
    tr = a0 + (b1 + c2)  # Eigen's unrolled sum of the diagonal: its halves first
    cos_value = (tr - 1.0) / 2.0
    if not cos_value >= -1.0 + _PREC2:
        return False
    acos_expansion = np.sqrt(2.0 * (1.0 - cos_value) + _EPS * _EPS)
    if tr <= 3.0 - _PREC2:
        theta = np.arccos(cos_value) if tr >= -1.0 + _PREC2 else np.pi - acos_expansion
    else:
        theta = acos_expansion
    w0 = 0.5 * (b2 - c1)  # vee of the re-orthonormalised matrix: columns a, b, c
    w1 = 0.5 * (c0 - a2)
    w2 = 0.5 * (a1 - b0)
    if theta >= _PREC2:
        t = theta / np.sin(theta)
    else:
        n2 = w0 * w0 + w1 * w1 + w2 * w2
        t = 1.0 + n2 / 6.0 + n2 * n2 * 3.0 / 40.0
    out[0] = t * w0
    out[1] = t * w1
    out[2] = t * w2
    return True


@njit(cache=True)
def relative_log3_into(rotation: np.ndarray, rotation_ref: np.ndarray, out: np.ndarray
                       ) -> bool:
    """log(R R_ref^T) into ``out`` (:func:`relative_rotation`, then :func:`log3_into`); a
    ``ValueError`` if R_ref is not a rotation (:func:`is_rotation`): the error of a reference
    that is none has no meaning (a 2 x identity or a reflection gave torques without one)."""
    if not is_rotation(rotation_ref):
        raise ValueError("the attitude reference is not a rotation matrix")
    return log3_into(rotation @ rotation_ref.T, out)


@njit(cache=True)
def is_rotation(matrix: np.ndarray) -> bool:
    """Whether ``matrix`` (3, 3) is a rotation: finite, M^T M = I within numpy's ``allclose``
    with atol 1e-6 (|.| <= 1e-6 + 1e-5 |I|), det > 0."""
    for i in range(3):
        for j in range(3):
            dot = matrix[0, i] * matrix[0, j] + matrix[1, i] * matrix[1, j] \
                + matrix[2, i] * matrix[2, j]
            identity = 1.0 if i == j else 0.0
            if not abs(dot - identity) <= 1e-6 + 1e-5 * identity:
                return False
    det = matrix[0, 0] * (matrix[1, 1] * matrix[2, 2] - matrix[1, 2] * matrix[2, 1]) \
        - matrix[0, 1] * (matrix[1, 0] * matrix[2, 2] - matrix[1, 2] * matrix[2, 0]) \
        + matrix[0, 2] * (matrix[1, 0] * matrix[2, 1] - matrix[1, 1] * matrix[2, 0])
    return det > 0.0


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


def fitted_rotations(reference_points: np.ndarray, points: np.ndarray) -> np.ndarray:
    """The rotations R (n, 3, 3) that best turn ``reference_points`` (k, 3) into each of
    ``points`` (n, k, 3), both about their centroids (least squares, the Kabsch/SVD fit:
    H = sum_i a_i b_i^T = U S V^T, R = V diag(1, 1, det(V U^T)) U^T, never a reflection).
    Exact for a rigid motion of k >= 3 points not on one line (coplanar is enough); NaN
    for a row of ``points`` that is not finite (a diverged state)."""
    a = np.asarray(reference_points, dtype=float)
    b = np.asarray(points, dtype=float)
    a = a - a.mean(axis=0)
    out = np.full((b.shape[0], 3, 3), np.nan)
    finite = np.isfinite(b).all(axis=(1, 2))
    b = b[finite] - b[finite].mean(axis=1, keepdims=True)
    u, _, vt = np.linalg.svd(np.einsum("ki,nkj->nij", a, b))
    v = np.swapaxes(vt, 1, 2)
    v[:, :, 2] *= np.sign(np.linalg.det(v @ np.swapaxes(u, 1, 2)))[:, None]  # no reflection
    out[finite] = v @ np.swapaxes(u, 1, 2)
    return out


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
