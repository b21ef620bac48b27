"""A published URDF's meshes made loadable by MuJoCo, without editing the package.

MuJoCo's URDF import keeps only each mesh file's base name and reads STL, OBJ and MSH. A
URDF as published (ROS packages, ``example-robot-data``) names its meshes ``package://``
or relative paths in folders, may reuse a base name in two folders (``torso/base_link.STL``,
``gripper/base_link.STL``) and often uses COLLADA (``.dae``). :func:`prepare_urdf` writes a
copy of the URDF into the cache whose every mesh is a uniquely named file in one cache
folder: resolved with its folders, linked (binary STL, OBJ) or converted to a binary STL with
trimesh (COLLADA through pycollada, text STL; ``pip install "qpforce[public-robots]"``).

qpforce's frames have x forward, y left, z up. A URDF whose root link faces another way
(iCub's ``root_link``: x backward) is turned with :func:`face_forward`: the root link's own
origins and the joints it parents are rotated about z, so that the robot faces +x with its
root frame aligned to qpforce's.
"""

from __future__ import annotations

import hashlib
import math
import os
import warnings
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from ..errors import ModelError

MUJOCO_MESH_SUFFIXES = (".stl", ".obj", ".msh")
FORWARD_AXES = {"+x": 0.0, "+y": -0.5 * math.pi, "-x": math.pi, "-y": 0.5 * math.pi}
"""The root frame's axis that points forward -> the yaw [rad] that turns it onto +x."""


def _rpy_matrix(rpy: np.ndarray) -> np.ndarray:
    """URDF's fixed-axis roll-pitch-yaw: R = Rz(yaw) Ry(pitch) Rx(roll)."""
    (cr, cp, cy), (sr, sp, sy) = np.cos(rpy), np.sin(rpy)
    return np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                     [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                     [-sp, cp * sr, cp * cr]])


def _matrix_rpy(rotation: np.ndarray) -> np.ndarray:
    """The inverse of :func:`_rpy_matrix` (pitch in [-pi/2, pi/2])."""
    pitch = math.asin(max(-1.0, min(1.0, -rotation[2, 0])))
    if abs(rotation[2, 0]) < 1.0 - 1e-12:
        roll = math.atan2(rotation[2, 1], rotation[2, 2])
        yaw = math.atan2(rotation[1, 0], rotation[0, 0])
    else:  # gimbal lock: the yaw carries the whole rotation about the vertical
        roll, yaw = 0.0, math.atan2(-rotation[0, 1], rotation[1, 1])
    return np.array([roll, pitch, yaw])


def _numbers(text: str | None, default: str) -> np.ndarray:
    return np.array([float(v) for v in (text or default).split()])


def root_links(root: ET.Element) -> list[ET.Element]:
    """The ``<link>`` elements of a URDF tree (``<robot>`` element) that are no joint's
    child, in the file's order: one for a robot (its root, the floating base or ``world``)."""
    children = {j.find("child").get("link") for j in root.iter("joint")
                if j.find("child") is not None}
    return [link for link in root.findall("link") if link.get("name") not in children]


def require_one_root(name: str, roots: list[str]) -> None:
    """A ``ModelError`` naming the file ``name`` and ``roots`` unless there is one: the
    URDF's root links (:func:`root_links`), or the bodies of the world in the model MuJoCo
    compiles from it (more than one when a root link ``world``, MuJoCo's world body, holds
    two trees)."""
    if len(roots) != 1:
        raise ModelError(f"{name}: expected one root link (the floating base), found "
                         f"{len(roots)}: {', '.join(roots)}; a robot is one tree of links: "
                         f"join the others to it by a joint, or remove them")


def face_forward(root: ET.Element, forward_axis: str) -> None:
    """Rotate a URDF tree (``<robot>`` element, in place) so that the root link's
    ``forward_axis`` ("+x", "-x", "+y" or "-y") becomes +x: every ``<origin>`` of the root
    link (inertial, visual, collision) and of the joints whose parent it is, premultiplied
    by Rz(yaw). Nothing else changes: the kinematic tree below keeps its frames."""
    if forward_axis not in FORWARD_AXES:
        raise ModelError(f"forward_axis must be one of {sorted(FORWARD_AXES)} (the root "
                         f"link's axis that points forward), got {forward_axis!r}")
    yaw = FORWARD_AXES[forward_axis]
    if yaw == 0.0:
        return
    roots = root_links(root)
    require_one_root("forward_axis", [link.get("name", "") for link in roots])
    name = roots[0].get("name")
    turn = _rpy_matrix(np.array([0.0, 0.0, yaw]))
    holders = [*roots[0].findall("inertial"), *roots[0].findall("visual"),
               *roots[0].findall("collision"),
               *(j for j in root.iter("joint")
                 if j.find("parent") is not None and j.find("parent").get("link") == name)]
    for holder in holders:
        origin = holder.find("origin")
        if origin is None:
            origin = ET.SubElement(holder, "origin")
        xyz = turn @ _numbers(origin.get("xyz"), "0 0 0")
        rpy = _matrix_rpy(turn @ _rpy_matrix(_numbers(origin.get("rpy"), "0 0 0")))
        origin.set("xyz", " ".join(f"{v:.17g}" for v in xyz))
        origin.set("rpy", " ".join(f"{v:.17g}" for v in rpy))


def reroot(root: ET.Element, base: str) -> bool:
    """Make the link ``base`` the root of a URDF tree (``<robot>`` element, in place) when it
    hangs from the root through fixed joints only (a massless ``base_footprint`` on the
    floor above the pelvis): each fixed joint on the way is reversed, its parent and child
    swapped and its origin inverted, so the links above hang from ``base`` where they were.
    Returns whether the tree changed; a moving joint on the way, or ``base`` the root or no
    link, leaves it as it is. A root link named ``world`` stays: MuJoCo's import makes it
    the world body, and its child a body of the world already."""
    by_child = {j.find("child").get("link"): j for j in root.findall("joint")}
    path, link = [], base
    while link in by_child and by_child[link].find("parent").get("link") != "world":
        joint = by_child[link]
        if joint.get("type") != "fixed":
            return False
        path.append(joint)
        link = joint.find("parent").get("link")
    for joint in path:
        parent, child = joint.find("parent"), joint.find("child")
        parent_link, child_link = parent.get("link"), child.get("link")
        parent.set("link", child_link)
        child.set("link", parent_link)
        origin = joint.find("origin")
        if origin is None:
            continue
        rotation = _rpy_matrix(_numbers(origin.get("rpy"), "0 0 0"))
        origin.set("xyz", " ".join(f"{v:.17g}" for v in
                                   -rotation.T @ _numbers(origin.get("xyz"), "0 0 0")))
        origin.set("rpy", " ".join(f"{v:.17g}" for v in _matrix_rpy(rotation.T)))
    return bool(path)


def _package_roots(name: str, urdf: Path) -> list[Path]:
    """Where ``package://NAME/`` may be: an ancestor folder of the URDF named NAME (or one
    holding NAME), an installed distribution's share folder (cmeel packages), the folders of
    ``ROS_PACKAGE_PATH``."""
    roots = []
    for parent in urdf.resolve().parents:
        if parent.name == name:
            roots.append(parent)
        if (parent / name).is_dir():
            roots.append(parent / name)
    try:
        import importlib.metadata as md

        roots.append(Path(str(md.distribution(name).locate_file(f"cmeel.prefix/share/{name}"))))
    except Exception:  # noqa: BLE001 - not an installed distribution: other places remain
        pass
    for entry in os.environ.get("ROS_PACKAGE_PATH", "").split(os.pathsep):
        if entry:
            roots += [Path(entry) / name, Path(entry)]
    return roots


def resolve_mesh(filename: str, urdf: Path, fallback_dir: Path | None = None) -> Path:
    """The file a URDF ``<mesh filename>`` names: ``package://NAME/PATH``, ``file://PATH``,
    absolute or relative to the URDF; else ``fallback_dir`` / its base name (a description's
    ``meshdir``)."""
    tried: list[Path] = []
    if filename.startswith("package://"):
        name, _, rel = filename[len("package://"):].partition("/")
        tried = [root / rel for root in _package_roots(name, urdf)]
    elif filename.startswith("file://"):
        tried = [Path(filename[len("file://"):])]
    else:
        tried = [Path(filename) if Path(filename).is_absolute() else urdf.parent / filename]
    if fallback_dir is not None:
        tried.append(fallback_dir / Path(filename).name)
    for path in tried:
        if path.is_file():
            return path.resolve()
    raise ModelError(f"{urdf.name}: mesh {filename!r} not found; looked in "
                     f"{', '.join(str(p) for p in tried) or '(nowhere)'} (set meshdir in the "
                     f"description, or ROS_PACKAGE_PATH)")


def _ascii_stl(path: Path) -> bool:
    """An STL in the text format, which MuJoCo cannot read: a binary STL's size is exactly
    84 + 50 n bytes for the n triangles its header counts."""
    if path.suffix.lower() != ".stl":
        return False
    size = path.stat().st_size
    if size < 84:
        return True
    with open(path, "rb") as f:
        f.seek(80)
        count = int.from_bytes(f.read(4), "little")
    return size != 84 + 50 * count


def _converted(source: Path, folder: Path, name: str) -> Path:
    """``source`` (COLLADA or another format trimesh reads) as an STL in ``folder``."""
    target = folder / f"{name}.stl"
    if target.is_symlink() or (target.is_file() and _ascii_stl(target)):
        target.unlink()  # the source itself, linked or copied by an older cache
    if target.is_file():
        return target
    try:
        import trimesh
    except ImportError:
        raise ModelError(f"mesh {source.name}: MuJoCo reads only STL, OBJ and MSH; converting "
                         f"{source.suffix} needs trimesh (and pycollada for .dae): pip install "
                         f"\"qpforce[public-robots]\"") from None
    try:
        mesh = trimesh.load(source, force="mesh")
    except Exception as exc:  # noqa: BLE001 - any reader failure is a model error here
        raise ModelError(f"mesh {source}: trimesh could not read it ({exc})") from None
    if mesh.is_empty:
        raise ModelError(f"mesh {source}: no triangles")
    tmp = target.with_suffix(".tmp.stl")
    mesh.export(tmp)
    tmp.replace(target)
    return target


def read_urdf(urdf: str | Path) -> ET.ElementTree:
    """The URDF's XML tree; a ``ModelError`` naming the file if it cannot be read or parsed,
    if its root element is not a URDF's ``<robot>``, or naming the element of a malformed
    tree (:func:`_check_tree`)."""
    try:
        tree = ET.parse(urdf)
    except OSError as exc:
        raise ModelError(f"cannot read the URDF {str(urdf)!r}: {exc.strerror or exc}") from None
    except ET.ParseError as exc:
        raise ModelError(f"{Path(urdf).name} is not a well-formed URDF (XML): {exc}") from None
    if tree.getroot().tag != "robot":
        raise ModelError(f"{Path(urdf).name} is not a URDF: its root element is "
                         f"<{tree.getroot().tag}>, a URDF's is <robot>")
    if any(str(e.tag).startswith("{") and "xacro" in str(e.tag).split("}")[0] or any(
            "${" in v for v in e.attrib.values()) for e in tree.getroot().iter()):
        raise ModelError(f"{Path(urdf).name} is a xacro file (<xacro:...> elements, ${{...}} "
                         f"expressions), not a URDF: expand it first, e.g. xacro "
                         f"{Path(urdf).name} > robot.urdf")
    bad = [f"{link.get('name', '?')} ({mass.get('value')!r})"
           for link in tree.getroot().iter("link") for mass in link.findall("inertial/mass")
           if not _mass_ok(mass.get("value", "0"))]
    if bad:  # MuJoCo's boundmass would raise a negative mass to its bound, silently
        raise ModelError(f"{Path(urdf).name}: the mass of link(s) {', '.join(bad)} is not a "
                         f"finite number >= 0 [kg] (0 for a massless link)")
    _check_tree(tree.getroot(), Path(urdf).name)
    return tree


_NUMBERS = {"origin": {"xyz": 3, "rpy": 3}, "axis": {"xyz": 3}, "box": {"size": 3},
            "mesh": {"scale": 3}, "cylinder": {"radius": 1, "length": 1},
            "sphere": {"radius": 1},
            "inertia": {k: 1 for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")},
            "limit": {"lower": 1, "upper": 1, "effort": 1, "velocity": 1}}
"""The numeric attributes of URDF elements, with their counts of numbers."""


def _check_tree(root: ET.Element, name: str) -> None:
    """A ``ModelError`` naming the element for what MuJoCo's URDF import raises a bare
    ``ValueError`` on, or takes silently: a link or joint name given twice (a repeated joint
    lost its name), a joint whose parent or child is no link, a number that is not one (or
    not finite), a moving joint's zero axis, limits with lower above upper, a second root
    link (a link no joint holds: MuJoCo made it a static body at the origin)."""
    for kind in ("link", "joint"):
        names = [e.get("name", "") for e in root.findall(kind)]
        repeated = sorted({n for n in names if names.count(n) > 1})
        if repeated:
            raise ModelError(f"{name}: {kind} name(s) {', '.join(map(repr, repeated))} given "
                             f"more than once; each {kind} needs a name of its own")
    links = {e.get("name") for e in root.findall("link")}
    if not links:
        raise ModelError(f"{name}: the URDF has no <link>: nothing to build a robot of")
    if links == {"world"}:  # MuJoCo's import: the world body, and no body in it
        raise ModelError(f"{name}: the URDF has no <link> but 'world' (MuJoCo's world body): "
                         f"nothing to build a robot of")
    for owner in (*root.findall("link"), *root.findall("joint")):
        where = f"{owner.tag} {owner.get('name', '?')!r}"
        for element in owner.iter():
            for attribute, count in _NUMBERS.get(element.tag, {}).items():
                text = element.get(attribute)
                if text is None:
                    continue
                try:
                    values = [float(v) for v in text.split()]
                except ValueError:
                    values = []
                if len(values) != count or not all(map(math.isfinite, values)):
                    raise ModelError(f"{name}: {where}: <{element.tag} {attribute}="
                                     f"\"{text}\"> must be {count} finite number"
                                     f"{'s' if count > 1 else ''}")
    for joint in root.findall("joint"):
        where = f"joint {joint.get('name', '?')!r}"
        for end in ("parent", "child"):
            element = joint.find(end)
            if element is None or element.get("link") not in links:
                raise ModelError(f"{name}: {where}: its <{end} link=...> "
                                 f"{None if element is None else element.get('link')!r} is "
                                 f"not a link of the URDF")
        if joint.get("type") in ("revolute", "continuous", "prismatic"):
            axis = joint.find("axis")
            if axis is not None and not np.any(_numbers(axis.get("xyz"), "1 0 0")):
                raise ModelError(f"{name}: {where}: its <axis xyz=\"{axis.get('xyz')}\"> is "
                                 f"zero; give the direction it turns about (or slides along)")
    parents: dict[str, list[str]] = {}
    for joint in root.findall("joint"):
        parents.setdefault(joint.find("child").get("link"), []).append(joint.get("name", "?"))
    twice = {link: joints for link, joints in parents.items() if len(joints) > 1}
    if twice:
        link, joints = sorted(twice.items())[0]
        raise ModelError(f"{name}: link {link!r} is the child of joints {joints}: a URDF is a "
                         f"tree (closed chains are not supported); keep one of them")
    if links and links <= set(parents):
        raise ModelError(f"{name}: every link is the child of a joint, so the joints close a "
                         f"loop and there is no root link (the floating base); a URDF is a "
                         f"tree, remove the joint that closes the loop")
    require_one_root(name, [link.get("name") for link in root_links(root)])
    for joint in root.findall("joint"):
        where = f"joint {joint.get('name', '?')!r}"
        limit = joint.find("limit")
        if joint.get("type") in ("revolute", "prismatic") and limit is not None \
                and float(limit.get("lower", 0)) > float(limit.get("upper", 0)):
            raise ModelError(f"{name}: {where}: its <limit lower=\"{limit.get('lower')}\" "
                             f"upper=\"{limit.get('upper')}\"> has lower above upper; swap "
                             f"them")


def _mass_ok(text: str) -> bool:
    try:
        return math.isfinite(float(text)) and float(text) >= 0.0
    except ValueError:
        return False


_SAID_DROPPED: set[tuple[str, tuple[str, ...]]] = set()
"""The (URDF, dropped visuals) already warned of in this process."""


def _drop_missing_visuals(root, urdf: Path, fallback_dir: Path | None) -> None:
    """Remove the ``<visual>`` elements whose mesh file cannot be found, with one warning
    naming them: a visual mesh only draws the robot (``robot init`` discards them, the
    simulation collides with ``<collision>`` geometry), so a package shipped without its
    visual meshes still loads (warned of once per process for a URDF and its missing
    visuals: ``robot init`` prepares it for the draft and again for its check). A missing
    collision mesh stays a ``ModelError``, raised first (before a warning that would call
    the collision geometry complete)."""
    for mesh in root.iterfind("link/collision/geometry/mesh"):
        resolve_mesh(mesh.get("filename", ""), urdf, fallback_dir)
    dropped: list[str] = []
    for link in root.iter("link"):
        for visual in list(link.findall("visual")):
            mesh = visual.find("geometry/mesh")
            if mesh is None:
                continue
            try:
                resolve_mesh(mesh.get("filename", ""), urdf, fallback_dir)
            except ModelError:
                link.remove(visual)
                dropped.append(f"{link.get('name')} ({mesh.get('filename', '')})")
    said = (str(urdf.resolve()), tuple(dropped))
    if dropped and said not in _SAID_DROPPED:  # robot init then its check: one warning
        _SAID_DROPPED.add(said)
        shown = ", ".join(dropped[:3]) + (f" and {len(dropped) - 3} more" if len(dropped) > 3
                                          else "")
        warnings.warn(f"{urdf.name}: {len(dropped)} visual mesh(es) not found, drawn without "
                      f"them: {shown} (the collision geometry is complete; set meshdir in the "
                      f"description or ROS_PACKAGE_PATH to draw them)", stacklevel=3)


def prepare_urdf(urdf: Path, cache: Path, fallback_dir: Path | None = None,
                 forward_axis: str = "+x", base: str | None = None) -> tuple[Path, Path]:
    """(A copy of ``urdf`` in ``cache`` whose meshes are unique files, their folder); the
    link ``base`` made the root when fixed joints hang it from the root (:func:`reroot`),
    then the root link turned to face +x (:func:`face_forward`)."""
    tree = read_urdf(urdf)
    rerooted = base is not None and reroot(tree.getroot(), base)
    face_forward(tree.getroot(), forward_axis)
    _drop_missing_visuals(tree.getroot(), urdf, fallback_dir)
    meshes = list(tree.getroot().iter("mesh"))
    key = hashlib.sha256(str(urdf.resolve()).encode()).hexdigest()[:12]
    folder = cache / f"meshes-{urdf.stem}-{key}"
    folder.mkdir(parents=True, exist_ok=True)
    for element in meshes:
        source = resolve_mesh(element.get("filename", ""), urdf, fallback_dir)
        # unique per source file: a base name may repeat in two folders of one package
        name = f"{source.stem}-{hashlib.sha256(str(source).encode()).hexdigest()[:8]}"
        if source.suffix.lower() in MUJOCO_MESH_SUFFIXES and not _ascii_stl(source):
            target = folder / f"{name}{source.suffix.lower()}"
            if target.is_symlink() and not target.exists():  # its file moved or deleted
                target.unlink()
            if not target.exists():
                try:
                    target.symlink_to(source)
                except OSError:  # no symlinks here: a copy
                    target.write_bytes(source.read_bytes())
        else:
            target = _converted(source, folder, name)
        element.set("filename", target.name)
    turned = "" if forward_axis == "+x" else "-facing" + forward_axis.replace("+", "p").replace(
        "-", "m")
    if rerooted:
        turned += "-base-" + hashlib.sha256(str(base).encode()).hexdigest()[:8]
    out = cache / f"{urdf.stem}-{key}{turned}.urdf"
    tree.write(out)
    return out, folder
