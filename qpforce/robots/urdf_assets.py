"""A published URDF's meshes made loadable by MuJoCo, without editing the package.

MuJoCo's URDF import keeps only each mesh file's base name and reads STL, OBJ and MSH. A
URDF as published (ROS packages, ``example-robot-data``) names its meshes ``package://``
or relative paths in folders, may reuse a base name in two folders (``torso/base_link.STL``,
``gripper/base_link.STL``) and often uses COLLADA (``.dae``). :func:`prepare_urdf` writes a
copy of the URDF into the cache whose every mesh is a uniquely named file in one cache
folder: resolved with its folders, linked (STL, OBJ) or converted to STL with trimesh
(COLLADA through pycollada; ``pip install "qpforce[public-robots]"``).
"""

from __future__ import annotations

import hashlib
import os
import xml.etree.ElementTree as ET
from pathlib import Path

from ..errors import ModelError

MUJOCO_MESH_SUFFIXES = (".stl", ".obj", ".msh")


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


def _converted(source: Path, folder: Path, name: str) -> Path:
    """``source`` (COLLADA or another format trimesh reads) as an STL in ``folder``."""
    target = folder / f"{name}.stl"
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


def prepare_urdf(urdf: Path, cache: Path, fallback_dir: Path | None = None) -> tuple[Path, Path]:
    """(A copy of ``urdf`` in ``cache`` whose meshes are unique files, their folder)."""
    tree = ET.parse(urdf)
    meshes = list(tree.getroot().iter("mesh"))
    key = hashlib.sha256(str(urdf.resolve()).encode()).hexdigest()[:12]
    folder = cache / f"meshes-{urdf.stem}-{key}"
    folder.mkdir(parents=True, exist_ok=True)
    for element in meshes:
        source = resolve_mesh(element.get("filename", ""), urdf, fallback_dir)
        # unique per source file: a base name may repeat in two folders of one package
        name = f"{source.stem}-{hashlib.sha256(str(source).encode()).hexdigest()[:8]}"
        if source.suffix.lower() in MUJOCO_MESH_SUFFIXES:
            target = folder / f"{name}{source.suffix.lower()}"
            if not target.exists():
                try:
                    target.symlink_to(source)
                except OSError:  # no symlinks here: a copy
                    target.write_bytes(source.read_bytes())
        else:
            target = _converted(source, folder, name)
        element.set("filename", target.name)
    out = cache / f"{urdf.stem}-{key}.urdf"
    tree.write(out)
    return out, folder
