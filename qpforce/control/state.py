"""Robot state as the controller sees it, and the MuJoCo <-> pinocchio conversion.

The controller never touches MuJoCo: it receives a :class:`RobotState` in pinocchio's
convention, which a real robot's state estimator could produce as well.

Conventions (docs/design.md):
- MuJoCo ``qpos`` = [p_base (world, m), quat (w, x, y, z), joints (rad)];
  pinocchio ``q`` = [p_base, quat (x, y, z, w), joints].
- MuJoCo ``qvel`` = [v_base in world (m/s), omega_base in base frame (rad/s), joints];
  pinocchio ``v`` = [v_base in base frame, omega_base in base frame, joints], so
  ``v[0:3] = R^T qvel[0:3]``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..checks import is_real
from ..errors import InvalidProblemError


@dataclass(slots=True)
class RobotState:
    """Measured state of a floating-base robot in pinocchio's convention.

    Attributes:
        q: configuration (nq,), free-flyer first, quaternion xyzw.
        v: generalized velocity (nv,), base twist in the base frame.
        time_s: time [s].
        contact_flags: per contact group name (e.g. ``"left_foot"``), whether the robot's
            own sensors report contact; a real robot would get these from force sensors.
    """

    q: np.ndarray
    v: np.ndarray
    time_s: float = 0.0
    contact_flags: dict[str, bool] = field(default_factory=dict)


def time_and_flags(state) -> tuple[float, dict]:
    """``(state.time_s, state.contact_flags)`` of a controller's state, checked cheaply
    every tick (a float that is finite, a dict); :func:`refuse_bad_state` names what is wrong
    with anything else (a numpy float passes there)."""
    try:
        t, flags = state.time_s, state.contact_flags
    except AttributeError:  # not a RobotState
        refuse_bad_state(state)
        raise
    if not (type(t) is float and t - t == 0.0) or type(flags) is not dict:
        refuse_bad_state(state)  # NaN, inf, not a float; flags that are not a dict
    for flag in flags.values():
        if flag is not True and flag is not False:
            refuse_bad_state(state)  # a numpy bool or a 0/1 passes there
            break
    return t, flags


def refuse_bad_state(state) -> None:
    """An :class:`~qpforce.errors.InvalidProblemError` naming what is wrong with a state a
    controller was given: not a :class:`RobotState`, a time that is not a finite number,
    contact flags that are not a dict of group names to True/False (a numpy bool or a 0/1
    int is one). Returns if it finds nothing (q and v are
    :class:`~qpforce.control.kinematics.Kinematics`'s to check)."""
    if not isinstance(state, RobotState):
        raise InvalidProblemError(f"a controller's state must be a qpforce.RobotState(q, v, "
                                  f"time_s, contact_flags), got {type(state).__name__}: "
                                  f"{state!r:.80}")
    t = state.time_s
    if not (is_real(t) and math.isfinite(t)):
        raise InvalidProblemError(f"RobotState.time_s must be a finite number of seconds (the "
                                  f"controller's clock: its blends, debouncing and integrals "
                                  f"run on it), got {t!r}")
    flags = state.contact_flags
    if not isinstance(flags, dict):
        raise InvalidProblemError(f"RobotState.contact_flags must be a dict of contact group "
                                  f"-> True/False, e.g. {{'left_foot': True}} ({{}}: no flags), "
                                  f"got {flags!r:.80}")
    for group, flag in flags.items():
        if not (isinstance(flag, (bool, np.bool_)) or (type(flag) is int and flag in (0, 1))):
            raise InvalidProblemError(
                f"RobotState.contact_flags[{group!r}] must be True or False (whether the "
                f"group touches), got {flag!r:.40} ({type(flag).__name__}; a string such as "
                f"'False' would read as contact)")


def quat_wxyz_to_rotation(quat_wxyz: np.ndarray) -> np.ndarray:
    """Rotation matrix (3, 3) of a unit quaternion given as (w, x, y, z)."""
    w, x, y, z = quat_wxyz.tolist() if isinstance(quat_wxyz, np.ndarray) else quat_wxyz
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def mujoco_to_pinocchio(
    qpos: np.ndarray, qvel: np.ndarray, out_q: np.ndarray | None = None,
    out_v: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Convert MuJoCo (qpos, qvel) of a free-floating robot to pinocchio (q, v).

    ``out_q``/``out_v`` may be preallocated arrays to fill (no allocation in the loop).
    """
    order = _QUAT_ORDER.get(qpos.shape[0])
    if order is None:  # [p, (w, x, y, z), joints] -> [p, (x, y, z, w), joints]
        order = _QUAT_ORDER[qpos.shape[0]] = np.r_[0:3, 4:7, 3, 7:qpos.shape[0]]
    if out_q is None:
        q = qpos[order]
    else:
        q = out_q
        np.take(qpos, order, out=q)
    v = qvel.copy() if out_v is None else out_v
    if out_v is not None:
        v[3:] = qvel[3:]
    # v[0:3] = R^T qvel[0:3] with R = quat_wxyz_to_rotation(qpos[3:7]), in Python floats:
    # the same products and sums in the same order as numpy's 3 x 3 product
    w, x, y, z = qpos[3:7].tolist()
    a, b, c = qvel[0:3].tolist()
    v[0:3] = [(1 - 2 * (y * y + z * z)) * a + (2 * (x * y + w * z)) * b
              + (2 * (x * z - w * y)) * c,
              (2 * (x * y - w * z)) * a + (1 - 2 * (x * x + z * z)) * b
              + (2 * (y * z + w * x)) * c,
              (2 * (x * z + w * y)) * a + (2 * (y * z - w * x)) * b
              + (1 - 2 * (x * x + y * y)) * c]
    return q, v


_QUAT_ORDER: dict[int, np.ndarray] = {}
"""Per configuration size, MuJoCo's qpos indices in pinocchio's order."""


def pinocchio_to_mujoco(q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Inverse of :func:`mujoco_to_pinocchio`."""
    qpos = np.empty(q.shape[0])
    qvel = np.empty(v.shape[0])
    qpos[0:3] = q[0:3]
    qpos[3] = q[6]
    qpos[4:7] = q[3:6]
    qpos[7:] = q[7:]
    rotation = quat_wxyz_to_rotation(qpos[3:7])
    qvel[0:3] = rotation @ v[0:3]
    qvel[3:] = v[3:]
    return qpos, qvel
