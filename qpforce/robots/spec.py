"""Robot description the controller needs beyond the MJCF: contact sites, key bodies, damping.

A :class:`RobotSpec` names things; :class:`RobotModel` is the controller's own model of the
robot (pinocchio, from the same MJCF the plant loads), with index maps and actuator limits.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin

from ..checks import is_real
from ..errors import ModelError
from ..solvers.support import convex_hull_indices


def models_dir() -> Path:
    """The folder of the MJCF models shipped with qpforce (package data)."""
    return Path(__file__).parent / "models"


def corner_plane_normal(corners: np.ndarray) -> np.ndarray | None:
    """The unit normal (3,) of the plane through contact corners (k, 3) [m, in any one frame:
    their body's, the world] (the least-squares plane), or None for fewer than three corners
    or ones that coincide or lie on a line (a contact surface without an area)."""
    if len(corners) < 3:
        return None
    _, singular, vt = np.linalg.svd(corners - corners.mean(axis=0))
    if not singular[1] > 1e-9:  # a line (or a point), not a plane
        return None
    return vt[2] / np.linalg.norm(vt[2])


@dataclass(frozen=True)
class RobotSpec:
    """What qpforce needs to know about a humanoid besides its MJCF.

    Attributes:
        name: registry name.
        mjcf_path: absolute path to the MJCF file.
        base_body: floating-base body (the pelvis).
        torso_body: body whose world attitude eq. 24 controls (the HAT / trunk).
        torso_joints: joints that carry the torso PD torque (eq. 24).
        contact_groups: contact group (limb) name -> sites at its contact points (sole corners).
        contact_bodies: contact group name -> the body whose geoms touch the ground.
        sagittal_chains: foot contact group -> (hip pitch, knee, ankle pitch) joints, used
            only to build the nominal standing posture; its keys are the *feet* (the groups
            that stand on the floor), every other contact group (a hand) is placed by its
            scenario.
        joint_damping_Nms: joint-name prefix -> damping d [N m s/rad] of eq. 12; the first
            matching prefix wins, ``"*"`` is the default.
        nominal_com_height_m: CoM height of the default standing posture [m].
        corners_unchecked: contact groups whose corners ``robot check`` does not compare
            with the body's collision geometry (a description's ``check_corners = false``).
        gain_preset: the gain preset (``qpforce.control.gains.GAIN_PRESETS``) runs use
            unless given others: "paper" (tuned for Model I), "stiff" for a robot whose
            soles are small for its stance (a description's ``gains`` key).
    """

    name: str
    mjcf_path: Path
    base_body: str
    torso_body: str
    torso_joints: tuple[str, ...]
    contact_groups: dict[str, tuple[str, ...]]
    contact_bodies: dict[str, str]
    sagittal_chains: dict[str, tuple[str, str, str]]
    joint_damping_Nms: dict[str, float] = field(default_factory=lambda: {"*": 2.0})
    nominal_com_height_m: float = 0.80
    corners_unchecked: tuple[str, ...] = ()
    gain_preset: str = "paper"


class RobotModel:
    """The controller's model: a pinocchio model built from the spec's MJCF, plus index maps.

    Attributes:
        spec: the :class:`RobotSpec`.
        model: ``pinocchio.Model`` (free-flyer root, joints in MJCF order).
        mass_kg: total mass [kg].
        joint_names: actuated joint names in velocity order (v[6:]).
        torque_limits_Nm: |tau| bound per joint (nv - 6,), from the MJCF motors' ctrlrange.
        damping_Nms: joint damping D (nv - 6,) of eq. 12.
        site_names: all contact sites, group after group; ``group_slices`` index them.
    """

    def __init__(self, spec: RobotSpec):
        self.spec = spec
        path = Path(spec.mjcf_path)
        if not path.is_file():
            raise ModelError(f"MJCF file of robot {spec.name!r} not found: {path}")
        try:
            self.model = pin.buildModelFromMJCF(str(path))
        except (ValueError, RuntimeError) as exc:  # pinocchio's parser: "... message: WHY"
            reason = " ".join(str(exc).split("message:")[-1].split())[:200] or "unreadable"
            raise ModelError(f"robot {spec.name!r}: its MJCF {path} is not a model pinocchio "
                             f"can read ({reason}); mjcf_path must be a MuJoCo XML model (a "
                             f"description's URDF is converted: qpforce.robots."
                             f"load_description)") from None
        if self.model.joints[1].shortname() != "JointModelFreeFlyer":
            raise ModelError(
                f"robot {spec.name!r}: the first joint must be a free joint (floating base), "
                f"got {self.model.joints[1].shortname()}"
            )
        # MuJoCo's free joint is the body's world pose (its qpos), whatever the body's ``pos``
        # and ``quat`` say; pinocchio's MJCF parser before 4.0 also put them in the joint's
        # placement, which offsets every frame by the initial pose.
        self.model.jointPlacements[1] = pin.SE3.Identity()
        self.mass_kg = float(sum(inertia.mass for inertia in self.model.inertias))
        self.nq, self.nv = self.model.nq, self.model.nv
        self.n_joints = self.nv - 6
        self.joint_names: list[str] = [self.model.names[i] for i in range(2, self.model.njoints)]
        if any(self.model.joints[i].nv != 1 for i in range(2, self.model.njoints)):
            raise ModelError(f"robot {spec.name!r}: only 1-DOF joints after the free joint")
        self._frame_ids: dict[str, int] = {}
        self.site_names: list[str] = []
        self.group_slices: dict[str, slice] = {}
        for group, sites in spec.contact_groups.items():
            start = len(self.site_names)
            for site in sites:
                self.frame_id(site)
                self.site_names.append(site)
            self.group_slices[group] = slice(start, len(self.site_names))
        unknown = set(spec.sagittal_chains) - set(spec.contact_groups)
        if unknown or set(spec.contact_bodies) != set(spec.contact_groups):
            raise ModelError(
                f"robot {spec.name!r}: sagittal_chains keys {sorted(unknown)} are not contact "
                f"groups, or contact_bodies does not name one body per contact group")
        bodies = list(spec.contact_bodies.values())
        shared = sorted({b for b in bodies if bodies.count(b) > 1})
        if shared:
            raise ModelError(
                f"robot {spec.name!r}: contact groups "
                f"{sorted(g for g, b in spec.contact_bodies.items() if b in shared)} name the "
                f"same body {', '.join(map(repr, shared))}; each contact group (each foot, "
                f"each hand) needs a body of its own")
        self.foot_groups: tuple[str, ...] = tuple(spec.sagittal_chains)
        self.base_joint_id = 1
        self.torso_joint_id = self.model.frames[self.frame_id(spec.torso_body)].parentJoint
        self.torso_v_indices = np.array([self.v_index(j) for j in spec.torso_joints])
        self._check_chain(f"torso joint(s) {list(spec.torso_joints)}", spec.torso_joints,
                          self.torso_joint_id, f"the torso body {spec.torso_body!r}")
        self.torque_limits_Nm = self._read_torque_limits(path)
        self.damping_Nms = np.array([self._damping_of(n) for n in self.joint_names])
        self._read_neutral_frames()

    def _read_neutral_frames(self) -> None:
        """What the model's zero posture (upright, feet flat, facing +x) says of its frames.

        ``frame_offsets``: joint id -> R0^T for the torso's and each contact group's joint
        whose frame is not aligned with the world there (iCub's feet have z down), so that
        R R0^T is the body's attitude relative to upright (identity at the zero posture);
        absent where R0 = I, which then needs no product. ``sagittal_signs``: group ->
        the sign of each sagittal joint's axis along world +y (a knee that flexes
        with a negative angle has -1). ``leg_length_m``: see below.
        """
        data = self.model.createData()
        q = pin.neutral(self.model)
        pin.computeJointJacobians(self.model, data, q)
        joints = {self.torso_joint_id} | {
            self.model.frames[self.frame_id(self.site_names[sl.start])].parentJoint
            for sl in self.group_slices.values()}
        self.frame_offsets: dict[int, np.ndarray] = {
            j: data.oMi[j].rotation.T.copy() for j in sorted(joints)
            if np.max(np.abs(data.oMi[j].rotation - np.eye(3))) > 1e-9}
        pin.updateFramePlacements(self.model, data)
        self.neutral_site_positions: np.ndarray = np.array(
            [data.oMf[self.frame_id(site)].translation for site in self.site_names]
        ).reshape(len(self.site_names), 3)
        """The contact sites at the zero posture (n_sites, 3) [m, world], in ``site_names``'s
        order: the reference a group's attitude is fitted against (``foot_rpy`` in the log)."""
        self.sagittal_signs: dict[str, tuple[float, float, float]] = {}
        legs = []
        for group, chain in self.spec.sagittal_chains.items():
            signs = []
            for name in chain:
                joint = self.model.getJointId(name) if self.model.existJointName(name) else 0
                if joint == 0:
                    raise ModelError(f"robot {self.spec.name!r}: sagittal joint {name!r} of "
                                     f"{group} is not a joint of the model")
                jac = pin.getJointJacobian(self.model, data, joint,
                                           pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
                axis = jac[3:, self.v_index(name)]  # the joint's own axis, world frame
                if abs(axis[1]) < 0.5:
                    raise ModelError(
                        f"robot {self.spec.name!r}: sagittal joint {name!r} of {group} turns "
                        f"about {np.round(axis, 2).tolist()} at the zero posture, not about "
                        f"the lateral axis y: list the hip pitch, knee and ankle pitch")
                signs.append(1.0 if axis[1] > 0 else -1.0)
            self.sagittal_signs[group] = tuple(signs)  # type: ignore[assignment]
            foot = self.model.frames[self.frame_id(self.site_names[
                self.group_slices[group].start])].parentJoint
            self._check_chain(f"the sagittal joints of {group}", chain, foot,
                              f"its contact body {self.spec.contact_bodies[group]!r}")
            down = sorted(chain, key=lambda n: self.model.getJointId(n))  # base to foot
            if list(chain) != down:  # the posture bent the hip as the ankle: no stance
                raise ModelError(f"robot {self.spec.name!r}: the sagittal joints of {group} "
                                 f"must be the hip pitch, knee and ankle pitch in that order "
                                 f"(from the base down), got {list(chain)}; give {down}")
            corners = np.array([data.oMf[self.frame_id(site)].translation
                                for site in self.spec.contact_groups[group]])
            if len(convex_hull_indices(corners[:, :2], tol=1e-8)) < 3:
                raise ModelError(
                    f"robot {self.spec.name!r}: the contact sites of {group} "
                    f"({', '.join(self.spec.contact_groups[group])}) span no area at the zero "
                    f"posture (they coincide or lie on a line): a sole needs at least 3 "
                    f"corners around its footprint, e.g. its 4 corners")
            sole_z = float(corners[:, 2].min())
            legs.append(float(data.oMi[self.model.getJointId(chain[0])].translation[2] - sole_z))
        for group, sites in self.spec.contact_groups.items():  # the hands: in any orientation
            points = np.array([data.oMf[self.frame_id(site)].translation for site in sites])
            if group not in self.spec.sagittal_chains and corner_plane_normal(points) is None:
                raise ModelError(
                    f"robot {self.spec.name!r}: the contact sites of {group} "
                    f"({', '.join(sites) or 'none'}) span no area (fewer than 3, or they "
                    f"coincide or lie on a line): a contact surface needs at least 3 corners "
                    f"around it, e.g. its 4 corners (a point or a line cannot hold the body "
                    f"from turning about it)")
        self.leg_length_m = float(np.mean(legs)) if legs else float("nan")
        """Hip pitch axis to sole, straight legs (the zero posture) [m]: the length the
        scenarios' default amplitudes scale with (:mod:`qpforce.robots.scaling`)."""

    def _check_chain(self, what: str, names, joint_id: int, end: str) -> None:
        """A ``ModelError`` unless the joints ``names`` are distinct and each lies on the chain
        from the base to the joint ``joint_id`` (``end`` names the body it moves): a joint of
        another branch (the other leg's knee as a waist joint) would be driven by the wrong
        PD."""
        repeated = sorted({n for n in names if list(names).count(n) > 1})
        if repeated:
            raise ModelError(f"robot {self.spec.name!r}: {what} list {', '.join(repeated)} "
                             f"more than once; give each once")
        chain = [self.model.names[j] for j in self.model.supports[joint_id]
                 if j > self.base_joint_id]
        off = [n for n in names if n not in chain]
        if off:
            raise ModelError(f"robot {self.spec.name!r}: {what}: {', '.join(off)} not on the "
                             f"chain from the base to {end}, whose joints are {chain}")

    def frame_id(self, name: str) -> int:
        """pinocchio frame id of a site or body (a body's frame before a joint's of the same
        name: URDFs may name a joint as its child link, which made pinocchio's look-up by
        name raise "Several frames match"); a clear error if it is missing."""
        if name not in self._frame_ids:
            if not self.model.existFrame(name):
                raise ModelError(
                    f"robot {self.spec.name!r} has no site or body named {name!r}; "
                    f"contact sites must exist in {self.spec.mjcf_path.name}"
                )
            kinds = (pin.FrameType.BODY, pin.FrameType.OP_FRAME, pin.FrameType.FIXED_JOINT,
                     pin.FrameType.JOINT, pin.FrameType.SENSOR)
            kind = next(k for k in kinds if self.model.existFrame(name, k))
            self._frame_ids[name] = self.model.getFrameId(name, kind)
        return self._frame_ids[name]

    def v_index(self, joint_name: str) -> int:
        """Index of a 1-DOF joint in the generalized velocity v (free flyer = 0..5)."""
        if not self.model.existJointName(joint_name):
            raise ModelError(f"robot {self.spec.name!r} has no joint {joint_name!r}")
        return self.model.joints[self.model.getJointId(joint_name)].idx_v

    def q_index(self, joint_name: str) -> int:
        """Index of a 1-DOF joint in the configuration q."""
        self.v_index(joint_name)
        return self.model.joints[self.model.getJointId(joint_name)].idx_q

    def group_centre(self, data, group: str) -> np.ndarray:
        """Centroid (3,) [m] of a contact group's sites in a pinocchio ``data`` whose frame
        placements are up to date (``framesForwardKinematics``)."""
        sites = self.site_names[self.group_slices[group]]
        return np.mean([data.oMf[self.frame_id(s)].translation for s in sites], axis=0)

    @property
    def groups(self) -> list[str]:
        return list(self.spec.contact_groups)

    def torso_axes(self, tolerance: float = 0.1) -> dict[str, bool]:
        """Whether the torso joints can turn the torso about the world's x (roll), y (pitch)
        and z (yaw) at the neutral posture: some joint's axis has a component above
        ``tolerance`` along it."""
        data = self.model.createData()
        q = pin.neutral(self.model)
        pin.computeJointJacobians(self.model, data, q)
        jac = pin.getJointJacobian(self.model, data, self.torso_joint_id,
                                   pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)[3:]
        columns = np.abs(jac[:, self.torso_v_indices]) if len(self.torso_v_indices) \
            else np.zeros((3, 0))
        reach = columns.max(axis=1) if columns.shape[1] else np.zeros(3)
        return {axis: bool(reach[i] > tolerance) for i, axis in enumerate(("roll", "pitch",
                                                                            "yaw"))}

    def _damping_of(self, joint: str) -> float:
        """d of eq. 12 for ``joint`` [N m s/rad]: the first matching prefix's, else ``"*"``'s;
        a ``ModelError`` unless it is a finite number >= 0 (a negative d feeds energy in,
        which the passivity argument rules out)."""
        table = self.spec.joint_damping_Nms
        prefix = next((p for p in table if p != "*" and joint.startswith(p)), "*")
        value = table.get(prefix, 0.0)
        if not (is_real(value) and math.isfinite(value) and value >= 0):
            raise ModelError(f"robot {self.spec.name!r}: joint_damping_Nms[{prefix!r}] (joint "
                             f"{joint!r}) must be a finite number >= 0 [N m s/rad], got "
                             f"{value!r}")
        return float(value)

    def _read_torque_limits(self, path: Path) -> np.ndarray:
        import mujoco  # reading the model description only; the controller never sees MjData

        try:
            mj_model = mujoco.MjModel.from_xml_path(str(path))
        except ValueError as exc:  # pinocchio read it, MuJoCo does not
            reason = " ".join(str(exc).split())[:200]
            raise ModelError(f"robot {self.spec.name!r}: MuJoCo cannot load its MJCF {path} "
                             f"({reason})") from None
        limits = np.full(self.n_joints, np.inf)
        for a in range(mj_model.nu):
            joint = mj_model.joint(int(mj_model.actuator_trnid[a, 0])).name
            if joint in self.joint_names and mj_model.actuator_ctrllimited[a]:
                gear = abs(mj_model.actuator_gear[a, 0])
                lo, hi = mj_model.actuator_ctrlrange[a]
                limits[self.joint_names.index(joint)] = gear * max(abs(lo), abs(hi))
        return limits
