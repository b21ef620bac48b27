"""The paper's ground (Sec. V-A): unilateral spring-dampers at the sole corners.

The paper's simulator (SD/FAST) models the ground as "unilateral virtual springs and dampers
attached to each corner of the sole". :class:`CornerSpringGround` holds the parameters and
:class:`CornerSpringContact` is the per-plant workspace that computes, every physics step,
the force on each corner point p (a contact site, world frame, floor z = 0):

    normal:      f_z = max(0, k_n d - b_n p'_z)          d = -p_z > 0 (penetration), else 0
    tangential:  f_xy = -k_t (p_xy - a_xy) - b_t p'_xy   a: the corner's touchdown point

f_z is never negative (a corner lifts off without pulling). The anchor a is set where the
corner first penetrates and forgotten when it leaves the floor, so without a friction bound
the corner does not slip at all; with ``mu`` the tangential force is limited to mu f_z and
the anchor slides with the corner (Coulomb slip). Forces are applied with ``mj_applyFT`` to
the foot body at the corner point, between ``mj_step1`` and ``mj_step2``; MuJoCo's own
contacts of the feet are switched off (every other body still collides with the floor).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from ..checks import is_integer, is_real
from ..control.settings import known_fields
from ..errors import ConfigError


@known_fields
@dataclass(frozen=True)
class CornerSpringGround:
    """Spring-damper corner contact (the paper's SD/FAST ground).

    Attributes:
        stiffness_N_per_m: k_n per corner. 1e5 N/m: the 75 kg Model I standing on 8 corners
            sinks 0.9 mm, on one foot 1.8 mm (MuJoCo's contact here: 0.04 mm).
        damping_Ns_per_m: b_n per corner. 1e3 N s/m: the 3 kg foot and ankle links landing
            on one corner are damped near critically (zeta 0.9), the body's share of
            about 19 kg per corner is under-damped (zeta 0.4) as a compliant sole is.
        tangential_stiffness_N_per_m, tangential_damping_Ns_per_m: k_t, b_t of the anchored
            horizontal spring-damper per corner (the same as the normal ones by default).
        mu: Coulomb bound |f_xy| <= mu f_z, or None for no slip (the paper gives none).
        substeps: physics steps per control tick, at least. The forces are explicit in
            MuJoCo's integrator (only joint damping is implicit), and the stiff corner springs
            on a foot's small inertia need a 0.5 ms step to stay stable: 2 at 1 kHz control
            for Model I's 2 kg feet; a lighter foot takes more (:meth:`stable_substeps`).
    """

    stiffness_N_per_m: float = 1.0e5
    damping_Ns_per_m: float = 1.0e3
    tangential_stiffness_N_per_m: float = 1.0e5
    tangential_damping_Ns_per_m: float = 1.0e3
    mu: float | None = None
    substeps: int = 2

    def __post_init__(self) -> None:
        for name in ("stiffness_N_per_m", "tangential_stiffness_N_per_m"):
            value = getattr(self, name)
            if not (is_real(value) and np.isfinite(value) and value > 0):
                raise ConfigError(f"CornerSpringGround.{name} must be a finite number > 0, "
                                  f"got {value!r}")
        for name in ("damping_Ns_per_m", "tangential_damping_Ns_per_m"):
            value = getattr(self, name)
            if not (is_real(value) and np.isfinite(value) and value >= 0):
                raise ConfigError(f"CornerSpringGround.{name} must be a finite number >= 0, "
                                  f"got {value!r}")
        if self.mu is not None and not (is_real(self.mu) and np.isfinite(self.mu)
                                        and self.mu >= 0):
            raise ConfigError(f"CornerSpringGround.mu must be >= 0 or None (no slip), "
                              f"got {self.mu!r}")
        if not (is_integer(self.substeps) and self.substeps >= 1):
            raise ConfigError(f"CornerSpringGround.substeps must be an integer >= 1, "
                              f"got {self.substeps!r}")


    def stable_substeps(self, tick_s: float, corners: int, foot_mass_kg: float) -> int:
        """Physics steps per tick of ``tick_s`` [s] that keep the corners' explicit damping
        stable on a foot of ``foot_mass_kg`` [kg] standing on ``corners`` corners: the
        damping's step n_c b h / m at most 1 (explicit Euler diverges beyond 2), with
        b the larger of the normal and tangential damping and h = tick_s / substeps; never
        fewer than :attr:`substeps`. Model I's feet (2 kg, 4 corners, 1 ms): 2; the G1's
        0.61 kg feet: 7 (at 2 their forces chattered between 0 and twice the weight)."""
        damping = max(self.damping_Ns_per_m, self.tangential_damping_Ns_per_m)
        needed = math.ceil(corners * damping * tick_s / foot_mass_kg - 1e-9)
        return max(self.substeps, needed)


class CornerSpringContact:
    """Workspace of :class:`CornerSpringGround` for one MuJoCo model.

    ``site_ids`` are the corner sites (MuJoCo ids), ``site_bodies`` their bodies. After
    :meth:`apply`, ``forces_in_world`` (n, 3) [N] holds each corner's force on the robot and
    ``in_contact`` (n,) which corners penetrate.
    """

    def __init__(self, ground: CornerSpringGround, model: mujoco.MjModel,
                 site_ids: np.ndarray):
        self.ground = ground
        self.site_ids = np.asarray(site_ids, dtype=int)
        self.site_bodies = model.site_bodyid[self.site_ids].copy()
        n = len(self.site_ids)
        self.forces_in_world = np.zeros((n, 3))
        self.in_contact = np.zeros(n, dtype=bool)
        self.anchors_xy = np.zeros((n, 2))
        self._velocity6 = np.zeros(6)
        self._velocities = np.zeros((n, 3))
        self._zero3 = np.zeros(3)

    def reset(self) -> None:
        self.forces_in_world[:] = 0.0
        self.in_contact[:] = False

    def corner_forces(self, positions: np.ndarray, velocities: np.ndarray) -> np.ndarray:
        """The force law (module docstring) for corners at ``positions`` moving at
        ``velocities`` (n, 3, world) [m, m/s]; updates the anchors and ``in_contact``."""
        g = self.ground
        depth = -positions[:, 2]
        touching = depth > 0.0
        new = touching & ~self.in_contact
        self.anchors_xy[new] = positions[new, :2]
        self.in_contact[:] = touching
        f = self.forces_in_world
        f[:] = 0.0
        if not touching.any():
            return f
        fz = g.stiffness_N_per_m * depth - g.damping_Ns_per_m * velocities[:, 2]
        fz = np.where(touching, np.maximum(fz, 0.0), 0.0)
        stretch = positions[:, :2] - self.anchors_xy
        ft = -g.tangential_stiffness_N_per_m * stretch \
            - g.tangential_damping_Ns_per_m * velocities[:, :2]
        ft[~touching] = 0.0
        if g.mu is not None:
            limit = g.mu * fz
            norm = np.linalg.norm(ft, axis=1)
            slip = norm > limit
            if slip.any():
                scale = np.where(norm[slip] > 0.0, limit[slip] / np.maximum(norm[slip], 1e-12),
                                 0.0)
                ft[slip] *= scale[:, None]
                # the anchor slides so that the spring alone carries the limited force
                self.anchors_xy[slip] = positions[slip, :2] \
                    + ft[slip] / g.tangential_stiffness_N_per_m
        f[:, :2] = ft
        f[:, 2] = fz
        return f

    def apply(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        """Compute the corner forces at the state of ``mj_step1`` and write them into
        ``data.qfrc_applied`` (which this workspace owns)."""
        positions = data.site_xpos[self.site_ids]
        v6 = self._velocity6
        for i, sid in enumerate(self.site_ids):
            # object-centred, world-oriented (rot, lin) velocity of the site
            mujoco.mj_objectVelocity(model, data, mujoco.mjtObj.mjOBJ_SITE, int(sid), v6, 0)
            self._velocities[i] = v6[3:]
        forces = self.corner_forces(positions, self._velocities)
        data.qfrc_applied[:] = 0.0
        for i in np.nonzero(self.in_contact)[0]:
            mujoco.mj_applyFT(model, data, forces[i], self._zero3, positions[i],
                              int(self.site_bodies[i]), data.qfrc_applied)
