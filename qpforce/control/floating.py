"""Floating points: swing feet and hands driven by interaction forces (Sec. III-D).

For a floating point r_F (the centroid of a contact group's sites, e.g. the swing sole's
centre) the interaction force of eq. 14 is

    f_F = -K_PF (r_F - r_F_ref) - K_DF (r_F' - r_F'_ref)      (paper: K_PF = 1000, K_DF = 10)

realised by tau_F = J_F^T f_F with J_F = d(r_F - c)/dq (joint columns, as J_S in eq. 12). In
generalized forces that is f_F on the foot, -f_F at the CoM and the pure moment -(r_F - c) x f_F
on the base. The ground takes both reactions: F <- F + f_F (eq. 15) and a desired moment about
the CoM (r_F - c) x f_F, whose yaw part is eq. 20 (the paper takes it about the ZMP; about the
CoM the base sees no residual moment). An optional orientation PD for the floating body
(the paper omits it, "page limit") works the same way with the body's angular Jacobian.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numba import njit

from ..errors import ConfigError
from ..solvers.vectors import EMPTY, vector3
from .attitude import orientation_error, pd_moment
from .gains import PDGains

PAPER_FLOATING_GAINS = PDGains(kp=1000.0, kd=10.0)
FOOT_ORIENTATION_GAINS = PDGains(kp=60.0, kd=2.0)


@dataclass(slots=True)
class FloatingPointTarget:
    """Where a floating point should be (world frame, m and m/s).

    Attributes:
        group: contact group whose sites' centroid is the floating point (e.g. "right_foot").
        position, velocity: reference r_F_ref, r_F'_ref.
        gains: PD of eq. 14 (None: the paper's 1000 N/m, 10 N s/m).
        rotation: reference attitude of the group's body (None: no orientation control).
        orientation_gains: PD on that attitude [N m/rad, N m s/rad].
        feedforward_force: added to f_F (e.g. a desired interaction force) [N].
        compensate_force: add f_F to the GAF (eq. 15). Right for a force exchanged with the
            environment (the ground must supply it); for a free swing limb f_F is internal
            and compensating it drives the CoM along with the limb (measured in the reach:
            CoM RMS 19 mm with, 6 mm without), so swing targets may switch it off.
        compensate_moment: add (r_F - c) x f_F (and the orientation PD's moment) to the
            desired contact moment (eq. 20 generalised). For a fast swing the moment is large
            (hundreds of N m in walking: the ZMP would move by decimetres) and, being internal,
            better left to the base attitude feedback.
    """

    group: str
    position: np.ndarray
    velocity: np.ndarray = field(default_factory=lambda: np.zeros(3))
    gains: PDGains | None = None
    rotation: np.ndarray | None = None
    orientation_gains: PDGains = FOOT_ORIENTATION_GAINS
    feedforward_force: np.ndarray | None = None
    compensate_force: bool = True
    compensate_moment: bool = True


@dataclass
class FloatingTerms:
    """What the floating points add to the GAF, the desired moment and the torques."""

    force_sum: np.ndarray  # sum f_F [N], added to F (eq. 15)
    moment_about_com: np.ndarray  # moment the ground must add [N m] (eq. 20 generalised)
    torques: np.ndarray  # tau_F over the joints [N m]
    forces: dict[str, np.ndarray]  # f_F per group [N]
    positions: dict[str, np.ndarray]  # r_F per group [m]


@njit(cache=True)
def floating_point_into(site_positions: np.ndarray, site_jacobians: np.ndarray, start: int,
                        stop: int, v: np.ndarray, com: np.ndarray, com_jacobian: np.ndarray,
                        target_position: np.ndarray, target_velocity: np.ndarray,
                        neg_kp: np.ndarray, kd: np.ndarray, feedforward: np.ndarray,
                        compensate_force: bool, compensate_moment: bool,
                        position_out: np.ndarray, force_out: np.ndarray, tau: np.ndarray,
                        force_sum: np.ndarray, moment: np.ndarray) -> None:
    """Eq. 14 for the floating point r_F, the centroid of sites ``start:stop``: r_F into
    ``position_out`` [m], f_F = -K_P (r_F - r_ref) - K_D (r_F' - r_ref') (+ the feed-forward
    if not empty) into ``force_out`` [N]; adds J_F^T f_F (joint columns, J_F = d(r_F - c)/dq)
    to ``tau``, f_F to ``force_sum`` (eq. 15) and (r_F - c) x f_F to ``moment`` (eq. 20) as
    asked. numpy's operations in numpy's order (the row sums one row after the other, the
    Jacobian products through BLAS), so the same bits."""
    inv = 1.0 / (stop - start)
    position = site_positions[start].copy()
    jacobian = site_jacobians[start].copy()
    for r in range(start + 1, stop):
        position += site_positions[r]
        jacobian += site_jacobians[r]
    position = position * inv
    jacobian = jacobian * inv
    velocity = np.dot(jacobian, v)
    f = neg_kp * (position - target_position) - kd * (velocity - target_velocity)
    if feedforward.shape[0]:
        f = f + feedforward
    tau += np.dot((jacobian[:, 6:] - com_jacobian[:, 6:]).T, f)
    if compensate_force:
        force_sum += f
    if compensate_moment:
        a = position - com
        moment += np.array([a[1] * f[2] - a[2] * f[1], a[2] * f[0] - a[0] * f[2],
                            a[0] * f[1] - a[1] * f[0]])
    position_out[:] = position
    force_out[:] = f


@njit(cache=True)
def floating_orientation_into(neg_kp: np.ndarray, error: np.ndarray, kd: np.ndarray,
                              v: np.ndarray, angular_jacobian: np.ndarray,
                              compensate_moment: bool, tau: np.ndarray,
                              moment: np.ndarray) -> None:
    """The floating body's orientation PD m = -K_P e - K_D omega, omega = J_w v: adds J_w^T m
    (joint columns) to ``tau`` and m to ``moment`` if asked (numpy's operations, so the same
    bits)."""
    m = pd_moment(neg_kp, error, kd, np.dot(np.ascontiguousarray(angular_jacobian), v))
    # the columns copied as numpy's row-major block, transposed: BLAS takes numpy's path
    tau += np.dot(np.ascontiguousarray(angular_jacobian[:, 6:]).T, m)
    if compensate_moment:
        moment += m


def _vectors(target: FloatingPointTarget) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A target's position, velocity and feed-forward (empty: none) as float 3-vectors (a
    user's lists or integers converted); a ``ConfigError`` for anything else."""
    def checked(name: str) -> np.ndarray:
        value = getattr(target, name)
        if isinstance(value, np.ndarray) and value.dtype == np.float64 and value.shape == (3,):
            return value  # vector3's own test, before its message is built
        return vector3(value, f"FloatingPointTarget.{name} of {target.group!r}", ConfigError)

    feedforward = EMPTY if target.feedforward_force is None else checked("feedforward_force")
    return checked("position"), checked("velocity"), feedforward


def _switches(target: FloatingPointTarget) -> tuple[bool, bool]:
    """A target's ``compensate_force`` and ``compensate_moment`` as bools (numpy's too); a
    ``ConfigError`` for anything else (a string such as "no" would read as True)."""
    values = []
    for name in ("compensate_force", "compensate_moment"):
        value = getattr(target, name)
        if not isinstance(value, (bool, np.bool_)):
            raise ConfigError(f"FloatingPointTarget.{name} of {target.group!r} must be True or "
                              f"False, got {value!r}")
        values.append(bool(value))
    return values[0], values[1]


def floating_terms(kin, robot, targets: tuple[FloatingPointTarget, ...], v: np.ndarray
                   ) -> FloatingTerms:
    """Eqs. 14, 15, 20 for every target, from the controller's kinematics ``kin``."""
    force_sum = np.zeros(3)
    moment = np.zeros(3)
    tau = np.zeros(robot.n_joints)
    forces: dict[str, np.ndarray] = {}
    positions: dict[str, np.ndarray] = {}
    for target in targets:
        sl = robot.group_slices[target.group]
        gains = target.gains or PAPER_FLOATING_GAINS
        f, position = np.empty(3), np.empty(3)
        target_position, target_velocity, feedforward = _vectors(target)
        compensate_force, compensate_moment = target.compensate_force, target.compensate_moment
        if type(compensate_force) is not bool or type(compensate_moment) is not bool:
            compensate_force, compensate_moment = _switches(target)
        floating_point_into(kin.site_positions, kin.site_jacobians, sl.start, sl.stop, v, kin.com,
                            kin.com_jacobian, target_position, target_velocity,
                            gains.neg_kp_per_axis, gains.kd_per_axis, feedforward,
                            compensate_force, compensate_moment, position, f, tau,
                            force_sum, moment)
        if target.rotation is not None:
            rotation, ang_jac = kin.group_attitude(target.group)
            orientation = target.orientation_gains
            # omega_ref = 0: the rate error is omega itself
            floating_orientation_into(orientation.neg_kp_per_axis,
                                      orientation_error(rotation, target.rotation),
                                      orientation.kd_per_axis, v, ang_jac,
                                      compensate_moment, tau, moment)
        forces[target.group] = f
        positions[target.group] = position
    if len(forces) != len(targets):
        _refuse_repeated_groups(targets)
    return FloatingTerms(force_sum, moment, tau, forces, positions)


def _refuse_repeated_groups(targets: tuple[FloatingPointTarget, ...]) -> None:
    """A ``ConfigError`` for floating points that drive one contact group twice (both PDs'
    torques would be applied, one force kept and logged)."""
    from ..checks import refuse_repeats

    refuse_repeats("BalanceReference.floating_points", tuple(t.group for t in targets),
                   " (two PDs on one floating point: both torques applied, one force logged)")
