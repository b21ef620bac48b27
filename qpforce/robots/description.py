"""Any humanoid from its MJCF or URDF plus a small TOML description (``--robot PATH``).

The description names what qpforce needs beyond the model file; every other setting has a
default. Example (the Unitree G1 shipped as ``qpforce/robots/descriptions/g1.toml``)::

    name = "g1"                         # a plain name (no '/' or '\\', no leading '.')
    model = "package:example-robot-data:robots/g1_description/urdf/g1_29dof_rev_1_0.urdf"
    base_body = "pelvis"                # floating base (a free joint is added if missing;
                                        # a URDF's root if fixed joints hang it from it)
    torso_body = "torso_link"           # attitude of eq. 24
    torso_joints = ["waist_yaw_joint", "waist_roll_joint", "waist_pitch_joint"]
    nominal_com_height_m = 0.60         # standing CoM height with bent knees

    [feet.left_foot]                    # [feet.left_foot] and [feet.right_foot], named so:
                                        # per foot the body touching the ground,
    body = "left_ankle_roll_link"       # its sole corners in the body frame [m] (contact
    corners = [[0.12, 0.03, -0.035], [0.12, -0.03, -0.035],     # points, counter-clockwise
               [-0.05, -0.025, -0.035], [-0.05, 0.025, -0.035]] # seen from above)
    sagittal = ["left_hip_pitch_joint", "left_knee_joint", "left_ankle_pitch_joint"]

    check_corners = true                # false: corners not compared with the foot's
                                        # collision geometry by ``robot check`` (for a
                                        # model whose meshes are known to be misplaced)
    [hands.left_hand]                   # optional, same keys but no "sagittal"
    ...
    [damping_Nms]                       # joint-name prefix -> d of eq. 12; "*" = default
    "*" = 1.0

Optional top-level keys: ``torque_limits_Nm`` (prefix -> |tau| bound, for joints whose
model gives none), ``meshdir`` (URDF meshes, default ``../meshes`` beside the URDF),
``contact_radius_m`` (0.005), ``armature`` (added where the model has none, 0.01),
``friction`` (1.0, in (0, 5] as ``--mu``), ``forward_axis`` (``"+x"``: which axis of a
URDF's root link points forward; iCub's is ``"-x"``, the model is then turned to face
+x), ``gains`` (the gain preset runs use by default: ``"paper"``, or ``"stiff"`` for soles
small for the stance, as G1's and iCub's). ``model`` is a path
relative to the description, or
``package:DISTRIBUTION:PATH`` for a file inside an installed PyPI package (found offline).
``--robot ROBOT.xml`` / ``ROBOT.urdf`` reads the description ``ROBOT.qpforce.toml`` beside it.

The model is turned into a plant MJCF with :mod:`mujoco`'s ``MjSpec``: free joint on the
base, a floor named ``floor`` (if missing), a torque motor on every joint without one
(ctrlrange = the URDF effort or ``torque_limits_Nm``), a site and a 5 mm contact sphere at
every corner (the contact body's own geoms and those of the bodies it carries stop
colliding), every other robot geom
colliding with the floor only (no self-collision, as the paper), 1 kHz implicitfast.
Controller (pinocchio) and plant (MuJoCo) then load that one generated file, written to
``$QPFORCE_CACHE`` (default ``~/.cache/qpforce``) under a hash of its inputs.
"""

from __future__ import annotations

import hashlib
import math
import os
import tomllib
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..checks import few_names, is_real
from ..errors import ModelError
from .spec import RobotSpec, corner_plane_normal
from .urdf_assets import prepare_urdf, read_urdf, require_one_root

_TOP_KEYS = {"name", "model", "base_body", "torso_body", "torso_joints", "feet", "hands",
             "nominal_com_height_m", "damping_Nms", "torque_limits_Nm", "meshdir",
             "contact_radius_m", "armature", "friction", "compiler", "forward_axis",
             "gains"}
FOOT_GROUPS = ("left_foot", "right_foot")
"""The foot tables a description must have: every scenario stands and steps on these."""
_REQUIRED = ("name", "model", "base_body", "torso_body", "torso_joints", "feet")
_GROUP_KEYS = {"body", "corners", "sagittal", "check_corners"}


@dataclass(frozen=True)
class ContactFace:
    """A contact group: the body that touches, its corner points (body frame, m)."""

    group: str
    body: str
    corners: tuple[tuple[float, float, float], ...]
    sagittal: tuple[str, str, str] | None = None
    check_corners: bool = True

    def site_names(self) -> tuple[str, ...]:
        return tuple(f"{self.group}_corner{k}" for k in range(len(self.corners)))


def description_path(path: str | Path) -> Path:
    """The TOML description for ``--robot PATH`` (the file itself, or the sidecar
    ``ROBOT.qpforce.toml`` of a model file)."""
    p = Path(path)
    if p.suffix == ".toml":
        return p
    if p.suffix in (".xml", ".urdf"):
        return p.with_suffix(".qpforce.toml")
    raise ModelError(f"--robot {path}: expected a description .toml, or an .xml/.urdf model "
                     f"with a ROBOT.qpforce.toml description beside it")


def description_digest(path: str | Path) -> str | None:
    """sha1 (hex) of the files that define the robot ``--robot PATH`` names: its description's
    bytes and its model file's (a ``package:`` model by its reference alone: the package's
    version stands for it); None when the description is missing (its run says why).
    Meshes the model names are not read."""
    desc_file = description_path(path)
    if not desc_file.is_file():
        return None
    digest = hashlib.sha1(desc_file.read_bytes())
    try:
        reference = tomllib.loads(desc_file.read_text(encoding="utf-8")).get("model")
    except (tomllib.TOMLDecodeError, UnicodeDecodeError):
        reference = None  # a description that does not load: its bytes say enough
    if reference is None and Path(path).suffix in (".xml", ".urdf"):
        reference = Path(path).name
    if isinstance(reference, str):
        digest.update(reference.encode())
        model = desc_file.parent / reference
        if not reference.startswith("package:") and model.is_file():
            digest.update(model.read_bytes())
    return digest.hexdigest()


def resolve_model(reference: str, base_dir: Path) -> Path:
    """A model path relative to ``base_dir``, or ``package:DIST:PATH`` inside an installed
    distribution (cmeel packages such as example-robot-data keep data in cmeel.prefix/share)."""
    if reference.startswith("package:"):
        try:
            _, dist, rel = reference.split(":", 2)
        except ValueError:
            raise ModelError(f"model {reference!r}: expected package:DISTRIBUTION:PATH") from None
        import importlib.metadata as md

        try:
            distribution = md.distribution(dist)
        except md.PackageNotFoundError:
            raise ModelError(f"model {reference!r} needs the PyPI package {dist!r}: "
                             f"pip install {dist} (or pip install \"qpforce[public-robots]\")"
                             ) from None
        for prefix in ("", f"cmeel.prefix/share/{dist}/"):
            candidate = Path(str(distribution.locate_file(prefix + rel)))
            if candidate.is_file():
                return candidate
        raise ModelError(f"model {reference!r}: {rel} is not in the installed {dist}")
    path = (base_dir / reference).resolve()
    if not path.is_file():
        raise ModelError(f"model file not found: {path}")
    return path


def _faces(table: dict, kind: str, need_sagittal: bool) -> list[ContactFace]:
    faces = []
    for group, entry in table.items():
        if not isinstance(entry, dict):
            raise ModelError(f"[{kind}.{group}] must be a table with body and corners")
        unknown = set(entry) - _GROUP_KEYS
        if unknown or "body" not in entry or "corners" not in entry:
            raise ModelError(f"[{kind}.{group}] needs body and corners (optional sagittal); "
                             f"unknown keys: {sorted(unknown)}")
        raw = entry["corners"]
        if isinstance(raw, list) and raw and all(  # [x, y, z] numbers, not true/false
                isinstance(c, list) and len(c) == 3 and all(map(is_real, c)) for c in raw):
            corners = np.asarray(raw, dtype=float)
        else:
            corners = np.zeros((0, 0))
        if corners.ndim != 2 or corners.shape[1] != 3 or len(corners) < 1 \
                or not np.all(np.isfinite(corners)):
            raise ModelError(f"[{kind}.{group}].corners must be a list of [x, y, z] points in "
                             f"the body frame [m], got {entry['corners']!r}")
        if corner_plane_normal(corners) is None:  # a point or a line: the body turns about it
            raise ModelError(
                f"[{kind}.{group}].corners span no area (fewer than 3, or they coincide or lie "
                f"on a line): a contact surface needs at least 3 corners around it, e.g. its 4 "
                f"corners (a point or a line cannot hold the "
                f"{'foot' if need_sagittal else 'hand'} from turning about it); got "
                f"{len(corners)}: {entry['corners']!r}")
        sagittal = entry.get("sagittal")
        if need_sagittal and (not isinstance(sagittal, list) or len(sagittal) != 3):
            raise ModelError(f"[{kind}.{group}].sagittal must list the hip pitch, knee and "
                             f"ankle pitch joints (3 names)")
        if not need_sagittal and sagittal is not None:
            raise ModelError(f"[{kind}.{group}] takes no sagittal: only the feet's joints "
                             f"build the standing posture (a hand is placed by its "
                             f"scenario); remove it")
        check = entry.get("check_corners", True)
        if not isinstance(check, bool):
            raise ModelError(f"[{kind}.{group}].check_corners must be true or false, got "
                             f"{check!r}")
        faces.append(ContactFace(group, str(entry["body"]), tuple(map(tuple, corners)),
                                 tuple(sagittal) if sagittal else None, check))
    return faces


def load_description(path: str | Path) -> RobotSpec:
    """Read a description (see the module docstring), build its plant MJCF, return the spec."""
    desc_file = description_path(path)
    if desc_file != Path(path):  # a model file given: it must exist, its sidecar beside it
        if not Path(path).is_file():
            raise ModelError(f"robot model not found: {path} (give a robot name, a "
                             f"ROBOT.toml description, or an existing .xml/.urdf model)")
        if not desc_file.is_file():
            raise ModelError(f"model {path} has no qpforce description beside it: write "
                             f"{desc_file} (its keys: docs/robots.md, qpforce.robots."
                             f"description) or pass a ROBOT.toml with --robot")
    elif not desc_file.is_file():
        raise ModelError(f"robot description not found: {desc_file} (its keys: "
                         f"docs/robots.md, qpforce.robots.description)")
    try:
        desc = tomllib.loads(desc_file.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise ModelError(f"{desc_file}: not valid TOML: {exc}") from None
    except UnicodeDecodeError as exc:
        raise ModelError(f"{desc_file}: not a TOML description: not UTF-8 text (byte "
                         f"{exc.start} is {exc.object[exc.start:exc.start + 1]!r}); TOML files "
                         f"are UTF-8 (its keys: docs/robots.md, qpforce.robots.description)"
                         ) from None
    unknown = set(desc) - _TOP_KEYS
    if unknown:
        raise ModelError(f"{desc_file}: unknown keys {sorted(unknown)}; valid keys: "
                         f"{sorted(_TOP_KEYS)}")
    if Path(path).suffix in (".xml", ".urdf") and "model" not in desc:
        desc["model"] = Path(path).name  # a sidecar description describes its model file
    missing = [k for k in _REQUIRED if k not in desc]
    if missing:
        raise ModelError(f"{desc_file}: missing required keys {missing}")
    _check_types(desc, desc_file)
    model = resolve_model(str(desc["model"]), desc_file.parent)
    feet = _faces(desc["feet"], "feet", need_sagittal=True)
    hands = _faces(desc.get("hands", {}), "hands", need_sagittal=False)
    if len(feet) < 1:
        raise ModelError(f"{desc_file}: [feet] needs at least one foot")
    odd = [f"feet.{f.group}" for f in feet if f.group not in FOOT_GROUPS]
    if odd:
        raise ModelError(f"{desc_file}: the feet must be the tables [feet.left_foot] and "
                         f"[feet.right_foot] (the scenarios stand and step on these), got "
                         f"{odd}")
    shared = sorted({f.group for f in feet} & {h.group for h in hands})
    if shared:
        raise ModelError(f"{desc_file}: {', '.join(f'[hands.{g}]' for g in shared)} has the "
                         f"name of a foot; give each contact group its own name (e.g. "
                         f"[hands.left_hand])")
    mjcf = build_plant_mjcf(model, desc, feet + hands, desc_file)
    damping = {str(k): float(v) for k, v in desc.get("damping_Nms", {"*": 2.0}).items()}
    return RobotSpec(
        name=str(desc["name"]), mjcf_path=mjcf, base_body=str(desc["base_body"]),
        torso_body=str(desc["torso_body"]), torso_joints=tuple(desc["torso_joints"]),
        contact_groups={f.group: f.site_names() for f in feet + hands},
        contact_bodies={f.group: f.body for f in feet + hands},
        sagittal_chains={f.group: f.sagittal for f in feet},  # type: ignore[misc]
        joint_damping_Nms=damping,
        nominal_com_height_m=float(desc.get("nominal_com_height_m", 0.8)),
        corners_unchecked=tuple(f.group for f in feet + hands if not f.check_corners),
        gain_preset=str(desc.get("gains", "paper")))


def _check_types(desc: dict, desc_file: Path) -> None:
    """Each top-level key of the right kind: a typed error naming the key otherwise."""
    def fail(key: str, what: str) -> None:
        raise ModelError(f"{desc_file}: {key} must be {what}, got {desc[key]!r}")

    def number(value) -> bool:
        return not isinstance(value, bool) and isinstance(value, (int, float)) \
            and np.isfinite(value)

    for key in ("name", "model", "base_body", "torso_body", "meshdir", "forward_axis"):
        if key in desc and (not isinstance(desc[key], str) or not desc[key].strip()):
            fail(key, "a non-empty string")
    name = desc.get("name")
    if isinstance(name, str) and (name.startswith(".") or any(
            c in name for c in ("/", "\\", os.sep)) or not name.isprintable()):
        fail("name", "a plain name without '/' or '\\', not starting with '.' (the plant "
                     "MJCF is written to the cache folder under it), e.g. \"my_biped\"")
    from ..control.gains import GAIN_PRESETS

    if "gains" in desc and (not isinstance(desc["gains"], str)
                            or desc["gains"] not in GAIN_PRESETS):
        fail("gains", f"a gain preset, one of {sorted(GAIN_PRESETS)}")
    joints = desc["torso_joints"]
    if not isinstance(joints, list) or not all(isinstance(j, str) and j for j in joints):
        fail("torso_joints", "a list of joint names")
    for key, low in (("nominal_com_height_m", 0.0), ("contact_radius_m", 0.0)):
        if key in desc and not (number(desc[key]) and desc[key] > low):
            fail(key, f"a finite number > {low:g}")
    if "armature" in desc and not (number(desc["armature"]) and desc["armature"] >= 0):
        fail("armature", "a finite number >= 0")
    from ..sim.variations import MAX_MUJOCO_FRICTION

    if "friction" in desc and not (number(desc["friction"])
                                   and 0 < desc["friction"] <= MAX_MUJOCO_FRICTION):
        fail("friction", f"a number in (0, {MAX_MUJOCO_FRICTION:g}] (MuJoCo's pyramidal cone "
                         f"degenerates at 0 and loses its normal stiffness beyond "
                         f"{MAX_MUJOCO_FRICTION:g}, as --mu)")
    if "compiler" in desc and not isinstance(desc["compiler"], dict):
        fail("compiler", "a table [compiler] of MuJoCo compiler options, e.g. boundmass = 0.01")
    for key in ("damping_Nms", "torque_limits_Nm"):
        table = desc.get(key, {})
        if not isinstance(table, dict) or not all(
                number(v) and v >= 0 for v in table.values()):
            fail(key, "a table of joint-name prefix = finite number >= 0")
    for key in ("feet", "hands"):
        if key in desc and not isinstance(desc[key], dict):
            fail(key, f"tables [{key}.GROUP] with body and corners")
    for kind in ("feet", "hands"):
        for group, entry in desc.get(kind, {}).items():
            if isinstance(entry, dict) and "body" in entry and (
                    not isinstance(entry["body"], str) or not entry["body"]):
                raise ModelError(f"{desc_file}: [{kind}.{group}].body must be a body name, "
                                 f"got {entry['body']!r}")
            sagittal = entry.get("sagittal") if isinstance(entry, dict) else None
            if sagittal is not None and not (isinstance(sagittal, list) and all(
                    isinstance(j, str) and j for j in sagittal)):
                raise ModelError(f"{desc_file}: [{kind}.{group}].sagittal must list joint "
                                 f"names, got {sagittal!r}")


def _set_compiler_options(spec, options: dict, desc_file: Path) -> None:
    """The description's ``[compiler]`` table onto MuJoCo's compiler (e.g.
    ``balanceinertia = true``, ``boundmass = 0.01``, ``boundinertia = 1e-5``)."""
    for key, value in options.items():
        if key.startswith("_") or not hasattr(spec.compiler, key):
            valid = sorted(k for k in dir(spec.compiler) if not k.startswith("_"))
            raise ModelError(f"{desc_file}: [compiler] {key!r} is not a MuJoCo compiler "
                             f"option; options: {', '.join(valid)}")
        current = getattr(spec.compiler, key)
        kind = {bool: "true or false", float: "a finite number", int: "an integer",
                str: "a string"}.get(type(current))
        if kind is not None and not (
                isinstance(value, bool) if isinstance(current, bool)
                else is_real(value) and math.isfinite(value) if isinstance(current, float)
                else isinstance(value, type(current)) and not isinstance(value, bool)):
            # pybind took true as 1.0 (a boundmass of 1 kg), and inf wrote a plant MJCF that
            # MuJoCo then refused to load
            raise ModelError(f"{desc_file}: [compiler] {key} must be {kind} (MuJoCo's "
                             f"{type(current).__name__}), got {value!r}")
        try:
            setattr(spec.compiler, key, value)
        except (TypeError, ValueError) as exc:
            reason = " ".join(str(exc).split("\n")[0].split())
            raise ModelError(f"{desc_file}: [compiler] {key} = {value!r}: {reason}") from None


def repair_inertias(spec, source: str) -> None:
    """Bodies whose inertia tensor is not positive definite (MuJoCo refuses them): replaced by
    the diagonal of its principal moments' magnitudes (at least 1e-6 kg m^2), with a warning
    naming them."""
    fixed = []
    for body in spec.bodies:
        full = np.asarray(body.fullinertia, dtype=float)
        if body.mass <= 0 or not np.all(np.isfinite(full)):
            continue
        ixx, iyy, izz, ixy, ixz, iyz = full
        moments, axes = np.linalg.eigh([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
        if moments.min() > 1e-8:  # MuJoCo's own test is stricter than > 0
            continue
        repaired = axes @ np.diag(np.maximum(np.abs(moments), 1e-6)) @ axes.T
        body.fullinertia = [repaired[0, 0], repaired[1, 1], repaired[2, 2], repaired[0, 1],
                            repaired[0, 2], repaired[1, 2]]
        fixed.append(body.name)
    if fixed:
        warnings.warn(f"{source}: the inertias of {', '.join(fixed)} are not positive definite; "
                      f"their principal moments' magnitudes are used", stacklevel=3)


def _unbalanced_inertias(spec) -> list[str]:
    """Bodies whose principal inertias violate the triangle inequality A + B >= C."""
    out = []
    for body in spec.bodies:
        full = np.asarray(body.fullinertia, dtype=float)
        if np.all(np.isfinite(full)):
            ixx, iyy, izz, ixy, ixz, iyz = full
            moments = np.linalg.eigvalsh([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
        else:
            moments = np.sort(np.asarray(body.inertia, dtype=float))
        if body.mass > 0 and moments[0] + moments[1] < moments[2] * (1 - 1e-9):
            out.append(body.name)
    return out


def _urdf_efforts(model: Path) -> dict[str, float]:
    if model.suffix != ".urdf":
        return {}
    root = read_urdf(model).getroot()
    efforts = {}
    for joint in root.iter("joint"):
        limit = joint.find("limit")
        if limit is not None and limit.get("effort"):
            efforts[joint.get("name", "")] = float(limit.get("effort"))
    return efforts


def _cache_dir() -> Path:
    return Path(os.environ.get("QPFORCE_CACHE", Path.home() / ".cache" / "qpforce")) / "robots"


PLANT_MJCF_VERSION = 3
"""The plant MJCF's builder version, part of the cache key: a cached MJCF of an earlier
builder is built again (2: the corner spheres on the sole's upper side, whatever way the
foot body's z axis points; 3: the geoms of the bodies a contact body carries, a toe's,
collide with nothing, as the contact body's own)."""


def _sole_up(corners: np.ndarray, body_com: np.ndarray) -> np.ndarray:
    """The unit normal of the sole's corners (the foot body's frame) on the side of the
    foot's CoM: the foot lies above its sole, so the corner spheres go there to touch the
    floor at the corners (a foot body whose z axis points down, iCub's, had them sunk 1 cm
    into the floor at the start). +z for fewer than three corners or collinear ones."""
    normal = corner_plane_normal(corners)
    if normal is None:
        normal = np.array([0.0, 0.0, 1.0])
    elif abs(normal[2]) == 1.0 or (normal[0] == 0.0 and normal[1] == 0.0):
        normal = np.array([0.0, 0.0, math.copysign(1.0, normal[2])])
    if float(normal @ (body_com - corners.mean(axis=0))) < 0.0:
        normal = -normal
    return normal


def _load_spec(model: Path, desc_file: Path):
    """MuJoCo's spec of a description's model file; a ``ModelError`` naming both files if
    MuJoCo cannot parse it."""
    import mujoco

    try:
        return mujoco.MjSpec.from_file(str(model))
    except ValueError as exc:
        reason = " ".join(str(exc).split())[:200] or "unreadable"
        raise ModelError(f"{desc_file}: its model {model.name} is not a model MuJoCo can "
                         f"read ({reason}); give an MJCF (.xml) or URDF (.urdf) file") from None


def _described_body(spec, what: str, name: str, desc_file: Path, model_name: str):
    """The body ``name`` of ``spec``, which the description gives as ``what`` (its key,
    ``torso_body``); a ``ModelError`` naming the key, the value and the model's bodies (the
    first few) if the model has no body of that name."""
    body = spec.body(name)
    if body is None:
        names = [b.name for b in spec.bodies if b.name and b.name != "world"]
        raise ModelError(f"{desc_file}: {what} {name!r} is not a body of {model_name}; give "
                         f"one of its bodies: {few_names(names) or 'none'}")
    return body


def _meshes_present(mjcf: Path) -> bool:
    """Whether every mesh file a cached plant MJCF names exists (a cached mesh is a link to
    the robot's own file, broken once that file moves or is deleted: the MJCF is then built
    again, from the files as they are now)."""
    import xml.etree.ElementTree as ET

    try:
        root = ET.parse(mjcf).getroot()
    except (ET.ParseError, OSError):
        return False
    compiler = root.find("compiler")
    meshdir = Path(compiler.get("meshdir", "")) if compiler is not None else Path()
    if not meshdir.is_absolute():
        meshdir = mjcf.parent / meshdir
    return all((meshdir / mesh.get("file")).exists() for mesh in root.iter("mesh")
               if mesh.get("file"))


def build_plant_mjcf(model: Path, desc: dict, faces: list[ContactFace],
                     desc_file: Path) -> Path:
    """Generate (or reuse from the cache) the plant MJCF of a described robot."""
    import mujoco

    stat = model.stat()
    key = hashlib.sha256(repr((desc_file.read_text(encoding="utf-8"), str(model), stat.st_size,
                               stat.st_mtime_ns, mujoco.__version__,
                               PLANT_MJCF_VERSION)).encode()).hexdigest()[:16]
    out = _cache_dir() / f"{desc['name']}-{key}.xml"
    if out.is_file() and _meshes_present(out):
        return out
    if model.suffix == ".urdf":
        # meshes resolved with their folders, uniquely named, COLLADA converted
        meshdir = Path(desc.get("meshdir", model.parent.parent / "meshes"))
        if not meshdir.is_absolute():
            meshdir = (desc_file.parent / meshdir).resolve()
        try:
            urdf, meshdir = prepare_urdf(model, _cache_dir(), meshdir,
                                         forward_axis=str(desc.get("forward_axis", "+x")),
                                         base=str(desc["base_body"]))
        except ModelError as exc:
            raise ModelError(f"{desc_file}: {exc}") from None
        spec = _load_spec(urdf, desc_file)
        # a root link named world is MuJoCo's world body: the trees it holds are the roots
        require_one_root(f"{desc_file}: {model.name}", [b.name for b in spec.worldbody.bodies])
        spec.compiler.fusestatic = False  # keep the base body (URDF imports fuse it away)
        spec.meshdir = str(meshdir)
    else:
        if desc.get("forward_axis", "+x") != "+x":
            raise ModelError(f"{desc_file}: forward_axis is for URDF models; turn the base "
                             f"body of {model.name} to face +x in the MJCF instead")
        spec = _load_spec(model, desc_file)
    _set_compiler_options(spec, desc.get("compiler", {}), desc_file)
    base = _described_body(spec, "base_body", str(desc["base_body"]), desc_file, model.name)
    _described_body(spec, "torso_body", str(desc["torso_body"]), desc_file, model.name)
    if base.parent is None:
        raise ModelError(f"{desc_file}: base_body {desc['base_body']!r} is MuJoCo's world "
                         f"body itself; give the robot's floating base, a child of the world")
    if base.parent.name != "world":
        raise ModelError(f"{desc_file}: base_body {desc['base_body']!r} must be a child of "
                         f"the world body")
    if not any(j.type == mujoco.mjtJoint.mjJNT_FREE for j in base.joints):
        if base.joints:
            raise ModelError(f"{desc_file}: base_body has non-free joints")
        base.add_freejoint(name="root")
    spec.option.timestep = 0.001
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.cone = mujoco.mjtCone.mjCONE_PYRAMIDAL
    friction = [float(desc.get("friction", 1.0)), 0.005, 0.0001]
    contact_bodies = {f.body for f in faces}

    def on_contact_body(body) -> bool:  # the body or one it hangs from (a toe, a finger)
        while body is not None and body.name != "world":
            if body.name in contact_bodies:
                return True
            body = body.parent
        return False

    for geom in spec.geoms:
        if geom.parent.name == "world":
            continue
        if on_contact_body(geom.parent):
            # the corner spheres touch the floor instead; kept (a geom that collides with
            # nothing is discarded by MuJoCo as visual) but colliding with nothing: 4 & 8;
            # a toe's too, which touching the floor was a fall (a non-foot contact)
            geom.contype, geom.conaffinity = 4, 8
        elif geom.contype or geom.conaffinity:
            geom.contype, geom.conaffinity = 2, 1  # the floor only: no self-collision
    if spec.geom("floor") is None:
        spec.worldbody.add_geom(name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE,
                                size=[20, 20, 0.1], contype=1, conaffinity=1,
                                friction=friction, solref=[0.004, 1], rgba=[0.8, 0.8, 0.8, 1])
        spec.worldbody.add_light(name="sun", pos=[0, -2, 4], dir=[0, 0.4, -1],
                                 type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL)
    radius = float(desc.get("contact_radius_m", 0.005))
    for face in faces:
        corners = np.asarray(face.corners, dtype=float)
        gaps = [gap for i, a in enumerate(corners) for b in corners[i + 1:]
                if (gap := float(np.linalg.norm(a - b))) > 1e-9]  # coincident: the area check's
        if gaps and radius >= 0.5 * min(gaps):
            raise ModelError(f"{desc_file}: contact_radius_m = {radius:g} m is not under half "
                             f"the {min(gaps):g} m between the nearest corners of "
                             f"{face.group}: the spheres would not be corners; give a radius "
                             f"of a few millimetres (default 0.005)")
    for face in faces:
        body = _described_body(spec, f"{face.group}'s contact body", face.body, desc_file,
                               model.name)
        up = _sole_up(np.asarray(face.corners, dtype=float), np.asarray(body.ipos, dtype=float))
        for site, corner in zip(face.site_names(), face.corners, strict=True):
            c = np.asarray(corner)
            body.add_site(name=site, pos=c, size=[0.004, 0, 0])
            body.add_geom(name=f"{site}_geom", type=mujoco.mjtGeom.mjGEOM_SPHERE,
                          size=[radius, 0, 0], pos=c + radius * up, contype=2,
                          conaffinity=1, condim=3, friction=friction, solref=[0.004, 1],
                          rgba=[0.9, 0.3, 0.2, 1], mass=0)
    actuated = {a.target for a in spec.actuators}
    efforts = _urdf_efforts(model)
    limits = {str(k): float(v) for k, v in desc.get("torque_limits_Nm", {}).items()}
    armature = float(desc.get("armature", 0.01))
    missing = []
    for joint in spec.joints:
        if joint.type not in (mujoco.mjtJoint.mjJNT_HINGE, mujoco.mjtJoint.mjJNT_SLIDE):
            continue
        if joint.armature == 0.0:
            joint.armature = armature
        if joint.name in actuated:
            continue
        bound = next((v for p, v in limits.items() if joint.name.startswith(p)),
                     efforts.get(joint.name))
        if bound is None or bound <= 0:
            missing.append(joint.name)
            continue
        spec.add_actuator(name=joint.name, target=joint.name,
                          trntype=mujoco.mjtTrn.mjTRN_JOINT,
                          ctrlrange=[-bound, bound], gear=[1, 0, 0, 0, 0, 0],
                          ctrllimited=mujoco.mjtLimited.mjLIMITED_TRUE)
    if missing:
        raise ModelError(f"{desc_file}: no torque limit for joints {missing}: give "
                         f"torque_limits_Nm (joint-name prefix -> N m) in the description")
    repair_inertias(spec, desc_file.name)
    unbalanced = _unbalanced_inertias(spec)
    if unbalanced and not spec.compiler.balanceinertia:
        warnings.warn(f"{desc_file.name}: the inertias of {', '.join(unbalanced)} violate "
                      f"A + B >= C, which MuJoCo rejects; balanced (compiler balanceinertia; "
                      f"set [compiler] balanceinertia = true to silence this)", stacklevel=3)
        spec.compiler.balanceinertia = True
    try:
        spec.compile()
    except Exception as exc:  # mujoco.FatalError / ValueError with the compiler's message
        raise ModelError(f"{model.name}: MuJoCo could not compile the plant: {exc}") from exc
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_suffix(f".{os.getpid()}.tmp")
    tmp.write_text(spec.to_xml())
    tmp.replace(out)
    return out
