"""``qpforce robot init URDF``: a first robot description drafted from a URDF, for review.

At the URDF's zero posture: the base is the root link; the feet are the two lowest bodies
(the lowest collision geometry), left the one at +y; each sole's corners are the corners of
that body's geometry within 5 mm of its bottom, 5 mm inside; each leg's sagittal joints are
the hinges on the path from the base to the foot whose axes lie along the world y axis (hip
pitch, knee, ankle pitch, in that order); the torso is the first body above the base where
the chain that is not a leg branches (arms, head), its joints the hinges on the way. The
nominal CoM height is the one with the knees bent 0.95 rad, as Model I's.
"""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np

from ..errors import ModelError
from .geometry import geom_points_in_world
from .urdf_assets import prepare_urdf

SOLE_BAND_M = 0.005
INSET_M = 0.005
DRAFT_COMPILER = {"boundmass": 1e-4, "boundinertia": 1e-8}
"""MuJoCo's lower bounds on a moving body's mass and inertia: published URDFs have links of
zero mass (sensor frames, iCub's hip links), which MuJoCo refuses."""


def _compiled(urdf: Path, cache: Path) -> tuple[mujoco.MjModel, mujoco.MjData]:
    from .description import repair_inertias

    prepared, meshdir = prepare_urdf(urdf, cache)
    spec = mujoco.MjSpec.from_file(str(prepared))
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


def draft_description(urdf: str | Path, cache: Path | None = None) -> str:
    """The TOML text of a draft description of ``urdf`` (see the module docstring)."""
    from .description import _cache_dir

    urdf = Path(urdf).resolve()
    if not urdf.is_file() or urdf.suffix != ".urdf":
        raise ModelError(f"robot init needs a .urdf file, got {urdf}")
    model, data = _compiled(urdf, cache or _cache_dir())
    roots = [b for b in range(1, model.nbody) if model.body_parentid[b] == 0]
    if len(roots) != 1:
        raise ModelError(f"{urdf.name}: expected one root link, found {len(roots)}")
    base = roots[0]
    lows = {}
    for b in range(1, model.nbody):
        points = _body_points(model, data, b)
        if len(points):
            lows[b] = float(points[:, 2].min())
    if len(lows) < 2:
        raise ModelError(f"{urdf.name}: no collision geometry to find the feet from")
    floor = min(lows.values())
    candidates = [b for b, z in lows.items() if z < floor + 0.02]
    left = max(candidates, key=lambda b: data.xpos[b][1])
    right = min(candidates, key=lambda b: data.xpos[b][1])
    if left == right:
        raise ModelError(f"{urdf.name}: found one lowest body ({model.body(left).name}), not "
                         f"two feet")
    feet, leg_bodies = {}, set()
    for group, body in (("left_foot", left), ("right_foot", right)):
        points = _body_points(model, data, body)
        sole = points[points[:, 2] < points[:, 2].min() + SOLE_BAND_M]
        (x0, y0), (x1, y1) = sole[:, :2].min(axis=0) + INSET_M, sole[:, :2].max(axis=0) - INSET_M
        z = float(points[:, 2].min())
        world = np.array([[x1, y1, z], [x1, y0, z], [x0, y0, z], [x0, y1, z]])
        rotation = data.xmat[body].reshape(3, 3)
        local = (world - data.xpos[body]) @ rotation  # R^T (p - o), row-wise
        path = _path_to_root(model, body)
        leg_bodies.update(path[path.index(base) + 1:] if base in path else path)
        pitch = [name for name, axis in _hinges(model, data, path) if abs(axis[1]) > 0.9]
        if len(pitch) < 3:
            raise ModelError(f"{urdf.name}: the leg to {model.body(body).name} has "
                             f"{len(pitch)} hinges along y ({pitch}), a hip pitch, a knee and an "
                             f"ankle pitch are needed")
        feet[group] = (model.body(body).name, local, (pitch[0], pitch[-2], pitch[-1]))
    torso, torso_joints = base, []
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
             f'name = "{urdf.stem}"', f'model = "{urdf}"',
             f'base_body = "{model.body(base).name}"', f'torso_body = "{model.body(torso).name}"',
             f"torso_joints = {list(torso_joints)!r}".replace("'", '"'),
             "nominal_com_height_m = 0.0  # set below from the legs' geometry", ""]
    for group, (body, corners, chain) in feet.items():
        rows = ", ".join("[" + ", ".join(f"{v:.4f}" for v in c) + "]" for c in corners)
        lines += [f"[feet.{group}]", f'body = "{body}"', f"corners = [{rows}]",
                  f"sagittal = {list(chain)!r}".replace("'", '"'), ""]
    lines += ["[compiler]  # links of (nearly) zero mass or inertia, which MuJoCo refuses",
              *(f"{k} = {v:g}" for k, v in DRAFT_COMPILER.items()), "balanceinertia = true",
              ""]
    lines += ["[damping_Nms]", f"# the paper's d (Sec. V-A) scaled to {mass:.0f} kg",
              f'"*" = {2.0 * mass / 75.0:.2f}', ""]
    return "\n".join(lines)


def init_description(urdf: str | Path, out: str | Path) -> Path:
    """Write the draft of ``urdf`` to ``out`` with the suggested nominal height."""
    from . import load
    from .check import check_robot

    out = Path(out)
    text = draft_description(urdf)
    out.write_text(text.replace("nominal_com_height_m = 0.0", "nominal_com_height_m = 0.8"))
    suggested = check_robot(load(str(out))).suggested_nominal_com_height_m
    out.write_text(text.replace(
        "nominal_com_height_m = 0.0  # set below from the legs' geometry",
        f"nominal_com_height_m = {suggested:.3f}  # the knees bent 0.95 rad; review"))
    return out
