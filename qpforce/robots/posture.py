"""Nominal standing posture: feet flat on z = 0, knees bent to reach a CoM height."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ..errors import ConfigError
from .spec import RobotModel


def _place(robot: RobotModel, kappa: float, lean: float) -> np.ndarray:
    """Configuration with knees at ``kappa``, legs tilted by ``lean`` about the ankles, the
    pelvis upright, the mean of the contact bodies' origins at x = y = 0 and the lowest
    contact site at z = 0."""
    model = robot.model
    data = model.createData()
    q = pin.neutral(model)
    for group, (hip, knee, ankle) in robot.spec.sagittal_chains.items():
        s_hip, s_knee, s_ankle = robot.sagittal_signs[group]  # +1: the axis along +y
        q[robot.q_index(hip)] = s_hip * (-0.5 * kappa - lean)
        q[robot.q_index(knee)] = s_knee * kappa
        q[robot.q_index(ankle)] = s_ankle * (-0.5 * kappa + lean)
    pin.framesForwardKinematics(model, data, q)
    feet = np.array([data.oMf[robot.frame_id(robot.spec.contact_bodies[g])].translation
                     for g in robot.foot_groups])
    sites_z = [data.oMf[robot.frame_id(s)].translation[2]
               for g in robot.foot_groups for s in robot.spec.contact_groups[g]]
    q[0] -= feet[:, 0].mean()
    q[1] -= feet[:, 1].mean()
    q[2] -= min(sites_z)
    return q


def standing_configuration(
    robot: RobotModel, com_height_m: float | None = None, com_x_m: float = 0.0
) -> np.ndarray:
    """Pinocchio configuration q of a symmetric stance with the CoM at (com_x_m, ~0, height).

    Solves for the knee angle and the leg lean by Newton's method with finite differences.
    Raises :class:`ConfigError` if the height is out of reach (straight legs or a deep squat).
    """
    try:
        height = robot.spec.nominal_com_height_m if com_height_m is None else float(com_height_m)
        com_x_m = float(com_x_m)
    except (TypeError, ValueError):
        raise ConfigError(f"the CoM height and x must be numbers [m], got {com_height_m!r} and "
                          f"{com_x_m!r}") from None
    unreachable = ConfigError(
        f"robot {robot.spec.name!r} cannot stand with its CoM at {height:.3f} m, x = "
        f"{com_x_m:.3f} m (try a height between the deep-squat and straight-leg heights; "
        f"nominal {robot.spec.nominal_com_height_m:.3f} m)")
    if not (np.isfinite(height) and height > 0 and np.isfinite(com_x_m)):
        raise unreachable
    model = robot.model
    data = model.createData()

    def com_of(x: np.ndarray) -> np.ndarray:
        q = _place(robot, x[0], x[1])
        c = pin.centerOfMass(model, data, q)
        return np.array([c[2] - height, c[0] - com_x_m])

    x = np.array([1.0, 0.0])
    for _ in range(50):
        r = com_of(x)
        if np.max(np.abs(r)) < 1e-9:
            break
        jac = np.empty((2, 2))
        for i in range(2):
            dx = np.zeros(2)
            dx[i] = 1e-6
            jac[:, i] = (com_of(x + dx) - r) / 1e-6
        try:
            x = x - np.linalg.solve(jac, r)
        except np.linalg.LinAlgError:  # the legs straight or folded: no direction to go
            raise unreachable from None
        x[0] = np.clip(x[0], 0.05, 2.4)
        if not np.all(np.isfinite(x)):
            raise unreachable
    if np.max(np.abs(com_of(x))) > 1e-6:
        raise unreachable
    q = _place(robot, x[0], x[1])
    if _lowest_joint_z(robot, q) < 0.0:  # a folded solution through the floor, not a stance
        raise unreachable
    return q


def _lowest_joint_z(robot: RobotModel, q: np.ndarray) -> float:
    """The lowest height of the base and the stance legs' sagittal joints (hip, knee,
    ankle) above the lowest sole corner (z = 0 in :func:`_place`'s placement) [m]: negative
    for a pose folded through the floor (at CoM heights below a deep squat the Newton solve
    can land on a leg lean that turns the pelvis below the feet)."""
    model = robot.model
    data = model.createData()
    pin.forwardKinematics(model, data, q)
    joints = [1] + [model.getJointId(j) for chain in robot.spec.sagittal_chains.values()
                    for j in chain]
    return float(min(data.oMi[j].translation[2] for j in joints))


def hip_height_fraction(robot: RobotModel, q: np.ndarray) -> float:
    """The hip pitch axes' mean height above the lowest sole corner over the leg length
    (:attr:`RobotModel.leg_length_m`): 1 with the legs straight, smaller as the knees bend."""
    model = robot.model
    data = model.createData()
    pin.framesForwardKinematics(model, data, q)
    sole_z = min(data.oMf[robot.frame_id(s)].translation[2]
                 for g in robot.foot_groups for s in robot.spec.contact_groups[g])
    hips = [data.oMi[model.getJointId(chain[0])].translation[2]
            for chain in robot.spec.sagittal_chains.values()]
    return float((np.mean(hips) - sole_z) / robot.leg_length_m)


def com_height_for_hip_fraction(robot: RobotModel, fraction: float) -> float:
    """The CoM height [m] of the :func:`standing_configuration` whose hip pitch axes stand
    ``fraction`` of the leg length above the soles (:func:`hip_height_fraction`): the
    knee-bent walking height. A bisection on the knee angle of the unleaning posture gives
    the first guess; secant steps on the height then take the stance's lean into account."""
    try:
        fraction = float(fraction)
    except (TypeError, ValueError):
        raise ConfigError(f"the hip height fraction must be a number in (0, 1), got "
                          f"{fraction!r}") from None
    if not 0.0 < fraction < 1.0:
        raise ConfigError(f"the hip height fraction must be in (0, 1) (1: straight legs), got "
                          f"{fraction!r}")
    lo, hi = 0.05, 2.4  # knee angles [rad]: nearly straight, deeply folded
    if not hip_height_fraction(robot, _place(robot, hi, 0.0)) <= fraction \
            <= hip_height_fraction(robot, _place(robot, lo, 0.0)):
        raise ConfigError(f"robot {robot.spec.name!r} cannot stand with its hips at "
                          f"{fraction:.2f} of the leg length (its knee range)")
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if hip_height_fraction(robot, _place(robot, mid, 0.0)) > fraction:
            lo = mid
        else:
            hi = mid
    data = robot.model.createData()
    h0 = float(pin.centerOfMass(robot.model, data, _place(robot, 0.5 * (lo + hi), 0.0))[2])

    def residual(height: float) -> float:
        return hip_height_fraction(robot, standing_configuration(robot, height)) - fraction

    r0 = residual(h0)
    h1 = h0 - r0 * robot.leg_length_m  # the hips move about as much as the CoM
    for _ in range(20):
        r1 = residual(h1)
        if abs(r1) < 1e-7 or r1 == r0:
            break
        h0, h1, r0 = h1, h1 - r1 * (h1 - h0) / (r1 - r0), r1
    return h1
