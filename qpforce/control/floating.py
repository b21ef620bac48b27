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


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2],
                     a[0] * b[1] - a[1] * b[0]])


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
        inv = 1.0 / (sl.stop - sl.start)
        position = kin.site_positions[sl].sum(axis=0) * inv
        jacobian = kin.site_jacobians[sl].sum(axis=0) * inv  # (3, nv), of the centroid
        velocity = jacobian @ v
        gains = target.gains or PAPER_FLOATING_GAINS
        f = (gains.neg_kp_per_axis * (position - target.position)
             - gains.kd_per_axis * (velocity - target.velocity))
        if target.feedforward_force is not None:
            f = f + target.feedforward_force
        tau += (jacobian[:, 6:] - kin.com_jacobian[:, 6:]).T @ f
        if target.compensate_force:
            force_sum += f
        if target.compensate_moment:
            moment += _cross(position - kin.com, f)
        if target.rotation is not None:
            rotation, omega, ang_jac = kin.group_frame(target.group, v)
            orientation = target.orientation_gains
            # omega_ref = 0: the rate error is omega itself
            m = pd_moment(orientation.neg_kp_per_axis,
                          orientation_error(rotation, target.rotation),
                          orientation.kd_per_axis, omega)
            tau += ang_jac[:, 6:].T @ m
            if target.compensate_moment:
                moment += m
        forces[target.group] = f
        positions[target.group] = position
    return FloatingTerms(force_sum, moment, tau, forces, positions)
