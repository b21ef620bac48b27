"""``qpforce robot init URDF``: a first robot description drafted from a URDF, for review.

At the URDF's zero posture: the base is the root link (below a massless frame that a fixed
joint holds away from it, a ``base_footprint``: :func:`base_link_of`); the feet are the
lowest body (the lowest collision geometry) and the lowest on another branch of the tree;
forward is where a knee's flexion does not swing its foot (the knee: the middle one of the
leg's hinges along the line between the feet, its range one-sided; a root link facing
another way than +x gets ``forward_axis`` and the rest is read from the turned model); left
is the foot at +y; each sole's corners are the corners of that body's geometry within 5 mm
of its bottom, 5 mm inside, boxed in the foot's own horizontal axes; each leg's sagittal
joints are the hinges between the pelvis (the deepest body both legs hang from) and the foot
whose axes lie along the world y axis (hip pitch, knee, ankle pitch, in that order); the
torso is the first body above the pelvis where the chain that is not a leg branches (arms,
head), its joints the hinges on the way. The nominal CoM height is the one with the knees
bent 0.95 rad, as Model I's.
"""

from __future__ import annotations

import json
from pathlib import Path

import mujoco
import numpy as np

from ..errors import ConfigError, ModelError
from ..paths import directory_problem
from .geometry import geom_points_in_world, sole_yaw_rad, turned_xy
from .urdf_assets import prepare_urdf, read_urdf, require_one_root, root_links

SOLE_BAND_M = 0.005
INSET_M = 0.005
DRAFT_COMPILER = {"boundmass": 1e-4, "boundinertia": 1e-8}
"""MuJoCo's lower bounds on a moving body's mass and inertia: published URDFs have links of
zero mass (sensor frames, iCub's hip links), which MuJoCo refuses."""


def _compiled(urdf: Path, cache: Path, forward_axis: str = "+x", base: str | None = None
              ) -> tuple[mujoco.MjModel, mujoco.MjData]:
    from .description import repair_inertias

    prepared, meshdir = prepare_urdf(urdf, cache, forward_axis=forward_axis, base=base)
    try:
        spec = mujoco.MjSpec.from_file(str(prepared))
    except ValueError as exc:  # MuJoCo's URDF import: "XML Error: ..." with the element
        reason = " ".join(str(exc).split())[:200] or "unreadable"
        raise ModelError(f"{urdf.name}: MuJoCo could not read it ({reason})") from None
    spec.compiler.fusestatic = False
    spec.compiler.discardvisual = True
    spec.compiler.balanceinertia = True
    for key, value in DRAFT_COMPILER.items():
        setattr(spec.compiler, key, value)
    spec.meshdir = str(meshdir)
    repair_inertias(spec, urdf.name)
    try:
        model = spec.compile()
    except Exception as exc:  # noqa: BLE001 - the compiler's message says what
        raise ModelError(f"{urdf.name}: MuJoCo could not compile it: {exc}") from None
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    return model, data


def _body_points(model, data, body: int) -> np.ndarray:
    """World points of a body's collision geometry (mesh vertices, primitive boxes)."""
    out = [geom_points_in_world(model, data, g) for g in range(model.ngeom)
           if model.geom_bodyid[g] == body
           and (model.geom_contype[g] or model.geom_conaffinity[g])]
    return np.vstack(out) if out else np.zeros((0, 3))


def _path_to_root(model, body: int) -> list[int]:
    out = []
    while body > 0:
        out.append(body)
        body = model.body_parentid[body]
    return out[::-1]


def _hinges(model, data, bodies: list[int]) -> list[tuple[str, np.ndarray]]:
    """(name, world axis) of the hinge joints of ``bodies``, in order."""
    out = []
    for b in bodies:
        for j in range(model.body_jntadr[b], model.body_jntadr[b] + model.body_jntnum[b]):
            if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE:
                out.append((model.joint(j).name, data.xaxis[j].copy()))
    return out


def base_link_of(urdf: Path) -> str:
    """The link to float: the root link, or, when the root is a massless frame away from
    its only child that a fixed joint holds (a ``base_footprint`` on the floor below the
    pelvis), that child, and so on down. The floating base there put the robot's pushes at
    the floor and its posture's base below the soles once the knees bent."""
    root = read_urdf(urdf).getroot()  # one root link: read_urdf refuses others
    joints = root.findall("joint")
    link = root_links(root)[0]
    while True:
        mass = link.find("inertial/mass")
        below = [j for j in joints if j.find("parent").get("link") == link.get("name")]
        origin = below[0].find("origin") if len(below) == 1 else None
        offset = origin is not None and any(float(v) for v in origin.get("xyz", "0 0 0").split())
        if (mass is not None and float(mass.get("value", "0")) > 0) or not offset \
                or below[0].get("type") != "fixed":
            return link.get("name")
        name = below[0].find("child").get("link")
        link = next(e for e in root.findall("link") if e.get("name") == name)


def _joints_without_effort(urdf: Path) -> list[str]:
    """The URDF's moving joints whose <limit> gives no positive effort."""
    from .description import _urdf_efforts

    efforts = _urdf_efforts(urdf)
    return [j.get("name", "") for j in read_urdf(urdf).getroot().iter("joint")
            if j.get("type") in ("revolute", "continuous", "prismatic")
            and efforts.get(j.get("name", ""), 0.0) <= 0]


def _feet(model, data, name: str) -> tuple[int, int]:
    """The two feet: the lowest body, then the lowest on another branch of the tree (a
    shank or an ankle link just above a foot is on the foot's own chain); of the bodies on
    a foot's chain as low as it, the one with the largest footprint (:func:`_sole_body`)."""
    lows = {}
    for b in range(1, model.nbody):
        points = _body_points(model, data, b)
        if len(points):
            lows[b] = float(points[:, 2].min())
    if len(lows) < 2:
        raise ModelError(f"{name}: collision geometry on {len(lows)} link(s) "
                         f"({', '.join(model.body(b).name for b in lows) or 'none'}): too few "
                         f"to find the feet from; write the [feet.left_foot] and "
                         f"[feet.right_foot] tables by hand (docs/robots.md)")
    first = _sole_body(model, data, lows, min(lows, key=lambda b: (
        lows[b], -len(_path_to_root(model, b)))))
    chain = set(_path_to_root(model, first))
    others = {b: z for b, z in lows.items()
              if b not in chain and first not in _path_to_root(model, b)}
    if not others:
        raise ModelError(f"{name}: found one lowest body ({model.body(first).name}), not "
                         f"two feet on two branches of the tree (the feet need collision "
                         f"geometry); write the [feet.left_foot] and [feet.right_foot] tables "
                         f"by hand (docs/robots.md)")
    second = _sole_body(model, data, others, min(others, key=lambda b: (
        others[b], -len(_path_to_root(model, b)))))
    if others[second] > lows[first] + 0.02:
        raise ModelError(f"{name}: the lowest bodies on two branches, "
                         f"{model.body(first).name} and {model.body(second).name}, are "
                         f"{others[second] - lows[first]:.3f} m apart in height: not two feet "
                         f"on the floor at the zero posture; write the [feet.left_foot] and "
                         f"[feet.right_foot] tables by hand (docs/robots.md)")
    return first, second


def _footprint_m2(model, data, body: int) -> float:
    """The area [m^2] of the box around a body's collision points within the sole band of
    its bottom."""
    points = _body_points(model, data, body)
    sole = points[points[:, 2] < points[:, 2].min() + SOLE_BAND_M]
    return float(np.prod(np.ptp(sole[:, :2], axis=0)))


def _sole_body(model, data, lows: dict[int, float], lowest: int) -> int:
    """Of the bodies on ``lowest``'s chain (its ancestors and descendants) whose geometry
    reaches within the sole band of its bottom, the one with the largest footprint: the
    foot, not a toe link hinged to its front nor an ankle link as low as the foot."""
    chain = set(_path_to_root(model, lowest))
    near = [b for b, z in lows.items() if z < lows[lowest] + SOLE_BAND_M
            and (b in chain or lowest in _path_to_root(model, b))]
    return max(near, key=lambda b: (_footprint_m2(model, data, b), b == lowest))


def _pelvis(model, feet: tuple[int, int]) -> int:
    """The deepest body both legs hang from."""
    left, right = (_path_to_root(model, f) for f in feet)
    common = [a for a, b in zip(left, right, strict=False) if a == b]
    if not common:
        raise ModelError("the two feet share no body above them")
    return common[-1]


def forward_axis_of(model, data, feet: tuple[int, int], pelvis: int) -> str | None:
    """The root frame's axis that points forward ("+x", "-x", "+y", "-y"), from the knee:
    of the leg's hinges along the lateral axis (the line between the feet), hip pitch, knee
    and ankle pitch in that order, the second to last; its range is one-sided (flexion), and
    flexion swings the foot backward. None when that hinge has no range at least 0.2 rad
    more one side than the other (the draft then says forward was not found)."""
    lateral = data.xpos[feet[0]] - data.xpos[feet[1]]
    lateral[2] = 0.0
    lateral /= np.linalg.norm(lateral)
    path = _path_to_root(model, feet[0])
    hinges = [j for b in path[path.index(pelvis) + 1:]
              for j in range(model.body_jntadr[b], model.body_jntadr[b] + model.body_jntnum[b])
              if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE
              and abs(float(data.xaxis[j] @ lateral)) > 0.9]
    if len(hinges) < 2:
        return None
    knee = hinges[-2]
    lo, hi = model.jnt_range[knee]
    if not model.jnt_limited[knee] or abs(abs(hi) - abs(lo)) < 0.2:
        return None
    flexion = 1.0 if abs(hi) > abs(lo) else -1.0
    shank = data.xpos[feet[0]] - data.xanchor[knee]
    backward = flexion * np.cross(data.xaxis[knee], shank)
    backward[2] = 0.0
    forward = -backward / max(np.linalg.norm(backward), 1e-12)
    axes = {"+x": (1, 0), "-x": (-1, 0), "+y": (0, 1), "-y": (0, -1)}
    return max(axes, key=lambda a: axes[a][0] * forward[0] + axes[a][1] * forward[1])


def draft_description(urdf: str | Path, cache: Path | None = None) -> str:
    """The TOML text of a draft description of ``urdf`` (see the module docstring)."""
    from .description import _cache_dir

    urdf = Path(urdf).resolve()
    if urdf.suffix != ".urdf":
        raise ModelError(f"robot init needs a .urdf file, got {urdf}" + (
            f" (a xacro file: expand it first, e.g. xacro {urdf.name} > robot.urdf)"
            if urdf.suffix == ".xacro" else ""))
    if not urdf.is_file():
        raise ModelError(f"URDF file not found: {urdf}")
    cache = cache or _cache_dir()
    floating = base_link_of(urdf)
    model, data = _compiled(urdf, cache, base=floating)
    # read_urdf refused a second root link; a root link 'world' (MuJoCo's world body)
    # holding two trees is caught on the bodies MuJoCo made of it
    roots = [b for b in range(1, model.nbody) if model.body_parentid[b] == 0]
    require_one_root(urdf.name, [model.body(b).name for b in roots])
    base = roots[0]
    feet_pair = _feet(model, data, urdf.name)
    found = forward_axis_of(model, data, feet_pair, _pelvis(model, feet_pair))
    forward = found or "+x"
    if forward != "+x":  # turned to face +x: the frames below are then qpforce's
        model, data = _compiled(urdf, cache, forward, base=floating)
        feet_pair = _feet(model, data, urdf.name)
    pelvis = _pelvis(model, feet_pair)
    left, right = sorted(feet_pair, key=lambda b: -data.xpos[b][1])
    feet, leg_bodies = {}, set()
    for group, body in (("left_foot", left), ("right_foot", right)):
        points = _body_points(model, data, body)
        # the sole boxed in the foot's own horizontal axes (a foot turned toes-out at the
        # zero posture: the world's axes boxed it with corners centimetres off the sole)
        yaw = sole_yaw_rad(data.xmat[body].reshape(3, 3))
        flat = turned_xy(points[:, :2], -yaw)
        sole = flat[points[:, 2] < points[:, 2].min() + SOLE_BAND_M]
        span, extent = np.ptp(sole, axis=0), np.ptp(flat, axis=0)
        if np.any(span < 0.5 * extent):  # a tilted foot's edge (the first corners crossed)
            raise ModelError(
                f"{urdf.name}: the sole of {model.body(body).name} is not flat at the zero "
                f"posture: within {SOLE_BAND_M * 1e3:g} mm of its bottom its collision "
                f"geometry spans {span[0]:.3f} x {span[1]:.3f} m of the foot's "
                f"{extent[0]:.3f} x {extent[1]:.3f} m (x by y), too little for a sole; "
                f"qpforce needs the URDF's zero posture upright with the feet flat (docs/"
                f"robots.md), else write the [feet.left_foot] and [feet.right_foot] tables "
                f"by hand")
        if np.any(span <= 2 * INSET_M + 0.01):
            raise ModelError(
                f"{urdf.name}: the sole of {model.body(body).name} spans {span[0]:.3f} x "
                f"{span[1]:.3f} m (x by y): too small for corners {INSET_M * 1e3:g} mm inside "
                f"its edges at least 1 cm apart (the contact spheres' 5 mm radius); write the "
                f"[feet.left_foot] and [feet.right_foot] tables by hand, with a smaller "
                f"contact_radius_m")
        (x0, y0), (x1, y1) = sole.min(axis=0) + INSET_M, sole.max(axis=0) - INSET_M
        z = float(points[:, 2].min())
        box = turned_xy(np.array([[x1, y1], [x1, y0], [x0, y0], [x0, y1]]), yaw)
        world = np.column_stack([box, np.full(4, z)])
        rotation = data.xmat[body].reshape(3, 3)
        local = (world - data.xpos[body]) @ rotation  # R^T (p - o), row-wise
        path = _path_to_root(model, body)
        leg_bodies.update(path[path.index(pelvis) + 1:])
        pitch = [name for name, axis in _hinges(model, data, path[path.index(pelvis) + 1:])
                 if abs(axis[1]) > 0.9]
        if len(pitch) < 3:
            raise ModelError(f"{urdf.name}: the leg to {model.body(body).name} has "
                             f"{len(pitch)} hinges along y ({pitch}), a hip pitch, a knee and an "
                             f"ankle pitch are needed (the feet are the lowest links with "
                             f"<collision> geometry: a foot with <visual> geometry only is not "
                             f"seen; give it a <collision>, or write the [feet.left_foot] and "
                             f"[feet.right_foot] tables by hand)")
        feet[group] = (model.body(body).name, local, (pitch[0], pitch[-2], pitch[-1]))
    torso, torso_joints = pelvis, []
    while True:  # up the chain that is not a leg, to where it branches
        children = [b for b in range(1, model.nbody)
                    if model.body_parentid[b] == torso and b not in leg_bodies]
        heavy = [b for b in children
                 if model.body_subtreemass[b] > 0.05 * model.body_subtreemass[base]]
        if len(heavy) != 1:
            break
        torso = heavy[0]
        torso_joints += [name for name, _ in _hinges(model, data, [torso])]
    mass = float(model.body_subtreemass[base])
    lines = [f"# drafted by qpforce robot init from {urdf.name}: review every key, then run",
             "# qpforce robot check on this file (it suggests nominal_com_height_m)",
             f"name = {_toml(urdf.stem.lstrip('.') or 'robot')}", f"model = {_toml(str(urdf))}",
             f"base_body = {_toml(model.body(base).name)}",
             f"torso_body = {_toml(model.body(torso).name)}",
             f"torso_joints = {_toml(list(torso_joints))}",
             "nominal_com_height_m = 0.0  # set below from the legs' geometry"]
    if forward != "+x":
        lines.append(f'forward_axis = "{forward}"  # the root link\'s axis that points '
                     f"forward (from the knees' flexion)")
    elif found is None:
        lines.append('# forward_axis = "+x"  # not found: the knees\' ranges are symmetric; '
                     "check which way the robot faces")
    lines.append("")
    for group, (body, corners, chain) in feet.items():
        rows = ", ".join("[" + ", ".join(f"{v:.4f}" for v in c) + "]" for c in corners)
        lines += [f"[feet.{group}]", f"body = {_toml(body)}", f"corners = [{rows}]",
                  f"sagittal = {_toml(list(chain))}", ""]
    lines += ["[compiler]  # links of (nearly) zero mass or inertia, which MuJoCo refuses",
              *(f"{k} = {v:g}" for k, v in DRAFT_COMPILER.items()), "balanceinertia = true",
              ""]
    lines += ["[damping_Nms]", f"# the paper's d (Sec. V-A) scaled to {mass:.0f} kg",
              f'"*" = {2.0 * mass / 75.0:.2f}', ""]
    missing = _joints_without_effort(urdf)
    if missing:
        from .description import _urdf_efforts

        given = [v for v in _urdf_efforts(urdf).values() if v > 0]
        bound = min(given or [10.0])
        lines += [f"[torque_limits_Nm]  # the URDF gives these joints no effort limit: the "
                  f"smallest it gives ({bound:g} N m), review" if given else
                  f"[torque_limits_Nm]  # the URDF gives no joint an effort limit: {bound:g} "
                  f"N m is a placeholder; give the motors' limits",
                  *(f"{_toml(name)} = {bound:g}" for name in missing), ""]
    return "\n".join(lines)


def _toml(value: str | list[str]) -> str:
    """A string, or a list of strings, as TOML writes it: JSON's escapes are TOML's basic
    strings' (a quote or a backslash in a path or a link's name kept the draft from
    loading)."""
    return json.dumps(value, ensure_ascii=False)


def init_description(urdf: str | Path, out: str | Path, overwrite: bool = False) -> Path:
    """Write the draft of ``urdf`` to ``out`` with the suggested nominal height; returns the
    file written. ``out`` an existing directory: ``URDF_STEM.qpforce.toml`` in it; missing
    parent directories are made; a ``ConfigError`` for a file not named ``.toml`` (the URDF
    itself was overwritten) and, unless ``overwrite``, for a file that exists (a draft
    reviewed and edited by hand was replaced without a word)."""
    from . import load
    from .check import check_robot, narrow_soles

    out = Path(out)
    if out.is_dir():
        out = out / f"{Path(urdf).stem}.qpforce.toml"
    if out.suffix != ".toml":  # --out robot.urdf wrote the draft over the URDF itself
        raise ConfigError(f"robot init writes a TOML description: the output path must end "
                          f"in .toml (or be a folder), got {str(out)!r}; e.g. "
                          f"{str(out.with_suffix('.qpforce.toml'))!r}")
    if out.exists() and not overwrite:
        raise ConfigError(f"robot init: {str(out)!r} exists (a description you may have "
                          f"edited); give --force (overwrite=True) to replace it with a new "
                          f"draft, or another --out")
    problem = directory_problem(out.parent)
    if problem is not None:
        raise ConfigError(f"robot init: cannot write {str(out)!r}, its folder "
                          f"{str(out.parent)!r} cannot be a directory: {problem}; give "
                          f"another path")
    text = draft_description(urdf)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(text.replace("nominal_com_height_m = 0.0", "nominal_com_height_m = 0.8"))
    robot = load(str(out))
    report = check_robot(robot)
    suggested = report.suggested_nominal_com_height_m
    note = "the knees bent 0.95 rad; review" if report.suggested_height_stands else \
        "the knees bent 0.95 rad, where not every posture stands: see qpforce robot check"
    if narrow_soles(robot):
        text = text.replace("nominal_com_height_m = 0.0  # set below from the legs' geometry",
                            "nominal_com_height_m = 0.0  # set below from the legs' geometry\n"
                            'gains = "stiff"  # soles narrow for the stance (robot check)')
    out.write_text(text.replace(
        "nominal_com_height_m = 0.0  # set below from the legs' geometry",
        f"nominal_com_height_m = {suggested:.3f}  # {note}"))
    return out
