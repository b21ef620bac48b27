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
    return _place(robot, x[0], x[1])
