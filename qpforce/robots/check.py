"""``qpforce robot check``: a robot description checked against what the scenarios need.

:func:`check_robot` loads the description (its own errors are typed :class:`ModelError`
naming the key) and reports: the mass; the straight-leg CoM height and a suggested
``nominal_com_height_m`` (the knees bent as Model I's at its nominal height, 0.95 rad; no
suggestion where the scenarios' postures cannot all be stood in with it); the
joint-limit margins of the standing posture and of the squat's extremes (as the squat runs
them: 1 cm below nominal +-4 cm on Model I, scaled to the robot's legs); motors too weak to
hold those postures; which axes the torso joints can turn; the sole corners against the
foot's own collision geometry; soles narrow for the stance (the ``stiff`` gains advised);
the feet's sides (the left at +y) and legs of fewer than six joints.
Each problem names the key to change.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import mujoco
import numpy as np
import pinocchio as pin

from ..errors import ConfigError
from .description import FOOT_GROUPS
from .geometry import geom_points_in_world, sole_yaw_rad, turned_xy
from .posture import _place, standing_configuration
from .spec import RobotModel

MODEL_I_NOMINAL_KNEE_RAD = 0.95
CORNER_TOLERANCE_M = 0.01


@dataclass
class Finding:
    """One problem: ``error`` (a scenario will not run as meant) or ``warning``; the
    description ``key`` to change and what is wrong."""

    severity: str
    key: str
    message: str

    def __str__(self) -> str:
        return f"{self.severity}: {self.key}: {self.message}"


@dataclass
class RobotCheck:
    """What :func:`check_robot` found (heights in m, margins in rad).
    ``suggested_nominal_com_height_m`` is the CoM height with the knees bent as Model I's,
    a suggestion only where ``suggested_height_stands`` (every posture of the scenarios can
    be stood in with it as the nominal height)."""

    robot: str
    mass_kg: float
    straight_leg_com_height_m: float
    suggested_nominal_com_height_m: float
    nominal_com_height_m: float
    joint_margins_rad: dict[str, tuple[str, float]] = field(default_factory=dict)
    torso_axes: dict[str, bool] = field(default_factory=dict)
    findings: list[Finding] = field(default_factory=list)
    suggested_height_stands: bool = True

    @property
    def ok(self) -> bool:
        return not any(f.severity == "error" for f in self.findings)

    def format(self) -> str:
        knees = self.suggested_nominal_com_height_m
        suggestion = f"suggested {knees:.3f} m: knees at {MODEL_I_NOMINAL_KNEE_RAD} rad" \
            if self.suggested_height_stands else \
            f"the knees at {MODEL_I_NOMINAL_KNEE_RAD} rad give {knees:.3f} m, where not " \
            f"every posture can be stood in: none suggested"
        lines = [f"robot {self.robot}: {self.mass_kg:.1f} kg",
                 f"  CoM height with straight legs {self.straight_leg_com_height_m:.3f} m; "
                 f"nominal_com_height_m {self.nominal_com_height_m:.3f} m ({suggestion})"]
        for posture, (joint, margin) in self.joint_margins_rad.items():
            lines.append(f"  {posture}: smallest leg joint-limit margin {margin:+.3f} rad "
                         f"({joint})")
        axes = ", ".join(a for a, ok in self.torso_axes.items() if ok) or "none"
        lines.append(f"  torso joints turn the torso about: {axes}")
        lines += [f"  {f}" for f in self.findings] or ["  no problems found"]
        return "\n".join(lines)


def _margins(robot: RobotModel, q: np.ndarray, joints: list[str]) -> tuple[str, float]:
    """Of ``joints`` (the legs' sagittal chains, which the posture sets), the one closest to
    (or furthest past, negative) one of its limits."""
    lower, upper = robot.model.lowerPositionLimit, robot.model.upperPositionLimit
    worst = ("", np.inf)
    for name in joints:
        i = robot.q_index(name)
        if not (np.isfinite(lower[i]) and np.isfinite(upper[i])) or upper[i] - lower[i] > 1e3:
            continue
        margin = float(min(q[i] - lower[i], upper[i] - q[i]))
        if margin < worst[1]:
            worst = (name, margin)
    return worst


def _corner_findings(robot: RobotModel, q: np.ndarray,
                     posture: str = "the standing posture") -> list[Finding]:
    """Each foot's corners against the extent of the foot body's own collision geoms (the
    MJCF the plant uses; the 5 mm corner spheres excluded), at ``q`` (``posture``)."""
    from ..control.state import pinocchio_to_mujoco

    model = mujoco.MjModel.from_xml_path(str(robot.spec.mjcf_path))
    data = mujoco.MjData(model)
    data.qpos[:], data.qvel[:] = pinocchio_to_mujoco(q, np.zeros(robot.nv))
    mujoco.mj_forward(model, data)
    out = []
    for group in robot.foot_groups:
        if group in robot.spec.corners_unchecked:
            out.append(Finding("warning", f"feet.{group}.check_corners",
                               "the corners are not checked against the foot's geometry "
                               "(check_corners = false)"))
            continue
        body = robot.spec.contact_bodies[group]
        bid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, body)
        spheres = {f"{site}_geom" for site in robot.spec.contact_groups[group]}
        geoms = [g for g in range(model.ngeom) if model.geom_bodyid[g] == bid
                 and model.geom(g).name not in spheres]
        if not geoms:
            out.append(Finding("warning", f"feet.{group}.corners",
                               f"body {body!r} has no geometry of its own to check the corners "
                               f"against"))
            continue
        points = np.vstack([geom_points_in_world(model, data, g) for g in geoms])
        # in the foot's own horizontal axes: a foot turned toes-out has a world box larger
        # than its sole, which corners centimetres off the sole passed
        yaw = sole_yaw_rad(data.xmat[bid].reshape(3, 3))
        flat = turned_xy(points[:, :2], -yaw)
        (x_low, y_low), (x_high, y_high) = flat.min(axis=0), flat.max(axis=0)
        bottom = float(points[:, 2].min())
        axes = "" if yaw == 0.0 else f"in the foot's axes, turned {np.degrees(yaw):.0f} deg: "
        for site in robot.spec.contact_groups[group]:
            p = data.site_xpos[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, site)]
            px, py = turned_xy(p[None, :2], -yaw)[0]
            outside = max(x_low - px, y_low - py, px - x_high, py - y_high)
            below_sole = abs(float(p[2]) - bottom)
            if outside > CORNER_TOLERANCE_M or below_sole > CORNER_TOLERANCE_M:
                out.append(Finding(
                    "error", f"feet.{group}.corners",
                    f"corner {site} at ({p[0]:.3f}, {p[1]:.3f}, {p[2]:.3f}) m is "
                    f"{max(outside, 0.0) * 1e3:.0f} mm outside and {below_sole * 1e3:.0f} mm "
                    f"above or below the sole of {body!r} ({axes}x {x_low:.3f}..{x_high:.3f}, "
                    f"y {y_low:.3f}..{y_high:.3f}, bottom z {bottom:.3f} m at {posture})"))
    return out


def _standing_torques(robot: RobotModel, q: np.ndarray) -> np.ndarray:
    """|tau| (n_joints,) [N m] that holds the posture ``q`` still with the weight shared
    equally by the feet, each sole's share at its corners: gravity's generalized torques
    less the ground reactions' through the corners' Jacobians."""
    model, data = robot.model, robot.model.createData()
    tau = pin.computeGeneralizedGravity(model, data, q).copy()
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    share = robot.mass_kg * float(np.linalg.norm(model.gravity.linear)) / len(robot.foot_groups)
    for group in robot.foot_groups:
        sites = robot.spec.contact_groups[group]
        for site in sites:
            jac = pin.getFrameJacobian(model, data, robot.frame_id(site),
                                       pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
            tau -= jac[2] * share / len(sites)
    return np.abs(tau[6:])


def _postures(robot: RobotModel, nominal_m: float) -> tuple[tuple[str, float], ...]:
    """(posture, CoM height [m]) of what the scenarios stand in with ``nominal_m`` as
    ``nominal_com_height_m``: standing, and the squat's extremes as it runs them (1 cm below
    nominal +-4 cm on Model I, scaled to the robot's legs)."""
    from ..scenarios.squat import MODEL1_BELOW_NOMINAL_M, MODEL1_SQUAT_AMPLITUDE_M
    from .scaling import scaled

    mean = nominal_m - scaled(None, MODEL1_BELOW_NOMINAL_M, robot)
    amplitude = scaled(None, MODEL1_SQUAT_AMPLITUDE_M, robot)
    return (("standing", nominal_m), ("squat, lowest", mean - amplitude),
            ("squat, highest", mean + amplitude))


def _reachable(robot: RobotModel, nominal_m: float) -> bool:
    """Whether every posture of :func:`_postures` at ``nominal_m`` can be stood in."""
    try:
        for _, height in _postures(robot, nominal_m):
            standing_configuration(robot, height)
    except ConfigError:
        return False
    return True


MIN_MASS_KG = 0.1
"""A robot lighter than this in all is a model whose masses are missing, not a robot [kg]
(the smallest humanoids weigh kilograms)."""


def check_robot(robot: RobotModel) -> RobotCheck:
    """The checks of the module docstring for a loaded robot."""
    data = robot.model.createData()
    straight = float(pin.centerOfMass(robot.model, data, _place(robot, 0.05, 0.0))[2])
    suggested = float(pin.centerOfMass(
        robot.model, data, _place(robot, MODEL_I_NOMINAL_KNEE_RAD, 0.0))[2])
    nominal = float(robot.spec.nominal_com_height_m)
    report = RobotCheck(robot.spec.name, robot.mass_kg, straight, suggested, nominal,
                        torso_axes=robot.torso_axes(),
                        suggested_height_stands=_reachable(robot, suggested))
    standing = None
    legs = [j for chain in robot.spec.sagittal_chains.values() for j in chain]
    overload = ("", 0.0, 1.0, 0)  # the posture whose torques most exceed a limit
    hint = None  # "; try H m" once a posture fails: H stood at, never the height that failed
    for posture, height in _postures(robot, nominal):
        try:
            q = standing_configuration(robot, height)
        except ConfigError:
            if hint is None:
                hint = f"; try {suggested:.3f} m" if f"{suggested:.3f}" != f"{nominal:.3f}" \
                    and report.suggested_height_stands else ""
            report.findings.append(Finding(
                "error", "nominal_com_height_m",
                f"the {posture} posture (CoM at {height:.3f} m) cannot be reached: the legs "
                f"straighten at {straight:.3f} m{hint}"))
            continue
        standing = q if standing is None else standing
        ratio = _standing_torques(robot, q) / robot.torque_limits_Nm
        if np.max(ratio) > 1.0 and np.max(ratio) > overload[2]:
            overload = (posture, height, float(np.max(ratio)), int(np.argmax(ratio)))
        joint, margin = _margins(robot, q, legs)
        report.joint_margins_rad[posture] = (joint, margin)
        if margin < 0:
            report.findings.append(Finding(
                "error", "nominal_com_height_m",
                f"the {posture} posture (CoM at {height:.3f} m) puts {joint} {-margin:.3f} rad "
                f"past its limit: raise nominal_com_height_m (the legs straighten at "
                f"{straight:.3f} m) or squat less (squat_amplitude_m)"))
    if overload[0]:
        posture, height, ratio, j = overload
        joint, limit = robot.joint_names[j], robot.torque_limits_Nm[j]
        report.findings.append(Finding(
            "error", "torque_limits_Nm",
            f"the {posture} posture (CoM at {height:.3f} m, the weight shared by the feet) "
            f"needs {ratio * limit:.1f} N m at {joint}, {ratio:.1f} times its limit of "
            f"{limit:g} N m: the legs would fold; give the motors' limits (the URDF's "
            f"<limit effort>, or torque_limits_Nm in the description)"))
    if not robot.mass_kg >= MIN_MASS_KG:
        report.findings.append(Finding(
            "error", "model",
            f"the model weighs {robot.mass_kg:.3g} kg in all: its links' <inertial> masses are "
            f"missing or zero (MuJoCo's boundmass leaves grams), so the gravity compensation "
            f"and every force would be a toy's; give the links their masses"))
    missing = [g for g in FOOT_GROUPS if g not in robot.foot_groups]
    if missing:
        report.findings.append(Finding(
            "error", "feet",
            f"no {' or '.join(f'[feet.{g}]' for g in missing)}: the scenarios stand and step "
            f"on both feet (a one-legged description loads, for kinematics, but runs none)"))
    unmatched = [prefix for prefix in robot.spec.joint_damping_Nms if prefix != "*"
                 and not any(j.startswith(prefix) for j in robot.joint_names)]
    if unmatched:
        report.findings.append(Finding(
            "warning", "damping_Nms",
            f"the prefixes {unmatched} match no joint (the default '*' applies instead); the "
            f"joints: {', '.join(robot.joint_names)}"))
    for axis, effect in (("pitch", "the squat's torso pitch reference is dropped"),
                         ("roll", "torso roll references cannot be tracked")):
        if not report.torso_axes[axis]:
            report.findings.append(Finding(
                "warning", "torso_joints",
                f"{list(robot.spec.torso_joints)} cannot {axis} the torso: {effect}"))
    report.findings += _feet_findings(robot)
    # with no posture reached, at straight legs: corners given in mm put the legs' reach
    # 60 m up, and the corners were never compared with the foot
    report.findings += _corner_findings(robot, standing) if standing is not None else \
        _corner_findings(robot, _place(robot, 0.05, 0.0), "straight legs")
    if narrow_soles(robot) and robot.spec.gain_preset == "paper":
        report.findings.append(Finding(
            "warning", "gains",
            "the soles are narrow for the stance (narrower than the feet's half separation): "
            "with the paper's horizontal CoM gains the reach's CoM drifts off the stance "
            "sole; set gains = \"stiff\""))
    return report


MIN_LEG_JOINTS = 6
"""A foot's pose (6 numbers) against the pelvis needs six joints of its leg."""


def _feet_findings(robot: RobotModel) -> list[Finding]:
    """The feet's side and the legs' joints: ``[feet.left_foot]`` at the base's right (its
    corners' mean y below the right foot's at the zero posture, base frame) is an error, the
    tables swapped; a leg of fewer than :data:`MIN_LEG_JOINTS` joints between the base and
    the foot (no ankle roll, say) is a warning: with both soles flat the pelvis cannot move
    across without rolling, so the reach and the walks tip the soles onto their edges."""
    from .scaling import sole_y_m

    out: list[Finding] = []
    groups = [g for g in FOOT_GROUPS if g in robot.foot_groups]
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, pin.neutral(robot.model))
    if len(groups) == 2:
        left, right = (float(np.mean(sole_y_m(robot, data, g))) for g in FOOT_GROUPS)
        if left < right:
            out.append(Finding(
                "error", "feet",
                f"[feet.left_foot] is at y = {left:+.3f} m of the base, to the right of "
                f"[feet.right_foot] at y = {right:+.3f} m (zero posture): the left foot is the "
                f"one at +y (the base's left, x forward, z up); swap the two tables"))
    for group in groups:
        joint = robot.model.frames[robot.frame_id(robot.spec.contact_groups[group][0])
                                   ].parentJoint
        names = []
        while joint > 0 and robot.model.joints[joint].nv == 1:
            names.append(robot.model.names[joint])
            joint = robot.model.parents[joint]
        if len(names) < MIN_LEG_JOINTS:
            out.append(Finding(
                "warning", f"feet.{group}",
                f"its leg has {len(names)} joints between the base and the foot "
                f"({', '.join(reversed(names))}), fewer than the {MIN_LEG_JOINTS} that hold "
                f"a sole flat wherever the pelvis goes (an ankle roll missing?): a sideways "
                f"CoM shift rolls the pelvis and tips the soles onto their edges (the reach, "
                f"the walks); the squat is unaffected"))
    return out


def narrow_soles(robot: RobotModel) -> bool:
    """Whether a foot's sole is narrower (y extent of its corners, zero posture) than half
    the feet's lateral separation: the G1's (6 cm, feet 11.9 cm off the centre line) and
    iCub's (5 cm, 6.8 cm), on which the reach fell with the paper's gains; Model I's sole is
    10 cm wide, 5.5 cm off the centre line."""
    from .scaling import feet_half_separation_m, sole_y_m

    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, pin.neutral(robot.model))
    widths = [np.ptp(sole_y_m(robot, data, g)) for g in robot.foot_groups]
    return min(widths) < feet_half_separation_m(robot)
