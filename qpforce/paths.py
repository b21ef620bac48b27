"""Output paths: what stands in the way of writing a directory or a file, and writing a
file whole (readers see the old one or the new one)."""

from __future__ import annotations

import contextlib
import os
import tempfile
from pathlib import Path

from .errors import ConfigError


def file_in_the_way(path: str | Path, *, include_self: bool = True) -> Path | None:
    """The first of ``path`` (if ``include_self``) and its parents that exists as a file
    rather than a directory, so that ``path`` cannot be made a directory (or written under
    it); None when nothing is in the way."""
    out = Path(path)
    for part in ((out,) if include_self else ()) + tuple(out.parents):
        if part.exists() and not part.is_dir():
            return part
    return None


def cannot_create_directory(path: str | Path) -> str | None:
    """Why ``path`` cannot be made a directory (the OS's reason, e.g. a read-only file
    system or a parent that refuses new entries), or None if it exists as one or can be
    made. Tried by making it and removing what was made, so nothing is left behind."""
    out = Path(path)
    if out.is_dir():
        return None
    missing = [part for part in (out, *out.parents) if not part.exists()]
    try:
        out.mkdir(parents=True)
    except OSError as exc:
        return exc.strerror or str(exc)
    for part in missing:  # deepest first
        try:
            part.rmdir()
        except OSError:
            break
    return None


def cannot_write_into(path: str | Path) -> str | None:
    """Why no file can be written into the existing directory ``path`` (the OS's reason, e.g.
    a read-only folder or a file system such as ``/proc``), or None if one can or ``path`` is
    no directory. Tried by writing a hidden file into it and removing it."""
    out = Path(path)
    if not out.is_dir():
        return None
    try:
        fd, probe = tempfile.mkstemp(dir=out, prefix=".qpforce-probe-")
    except OSError as exc:
        return exc.strerror or str(exc)
    os.close(fd)
    with contextlib.suppress(OSError):  # written, so writable: a leftover probe is harmless
        os.remove(probe)
    return None


def directory_problem(path: str | Path) -> str | None:
    """Why ``path`` cannot be a directory to write into, as a clause for an error message
    (a file, or another thing that is no directory such as ``/dev/null``, standing at it or
    at a parent, the OS's refusal to make it, or to write into it where it exists); None if
    it can."""
    part = file_in_the_way(path)
    if part is not None:
        return f"{str(part)!r} is a file" if part.is_file() else \
            f"{str(part)!r} exists and is not a directory"
    reason = cannot_create_directory(path)
    if reason is not None:
        return f"it cannot be made ({reason})"
    reason = cannot_write_into(path)
    return None if reason is None else f"it exists but takes no new files ({reason})"


def file_problem(path: str | Path) -> str | None:
    """Why ``path`` cannot be a file to write, as a clause for an error message (a directory
    standing at it, or its folder's :func:`directory_problem`); None if it can (a missing
    folder is made by the writer)."""
    out = Path(path)
    if out.is_dir():
        return "it is a directory"
    problem = directory_problem(out.parent)
    return None if problem is None else \
        f"its folder {str(out.parent)!r} cannot be a directory, {problem}"


def check_output_path(path, what: str, thing: str, example: str, *, directory: bool = False,
                      alternative: str = "") -> None:
    """A ``ConfigError`` unless ``path`` is a path (str or os.PathLike) where ``thing`` (a
    video, a recording, a log) can be written: a file (:func:`file_problem`) or, with
    ``directory``, a directory (:func:`directory_problem`). ``what`` names the argument or
    option (``thing`` may be empty), ``example`` a valid path and ``alternative`` another
    valid value (", or ...")."""
    kind = "directory" if directory else "file"
    if not isinstance(path, (str, os.PathLike)):
        raise ConfigError(f"{what} must be a {kind} path (str or os.PathLike) such as "
                          f"{example!r}{alternative}, got {path!r}")
    problem = (directory_problem if directory else file_problem)(path)
    if problem is not None:
        named = f"the {thing} " if thing else ""
        raise ConfigError(f"{what}: cannot write {named}{str(path)!r}, {problem}; give a "
                          f"{kind} path such as {example!r}{alternative}")


def atomic_write_text(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` so that readers see the old file or the new one, never half."""
    path.parent.mkdir(parents=True, exist_ok=True)
    if path.is_file() and path.read_bytes() == text.encode():
        return  # unchanged: keep the file (and its time stamp) as it is
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w") as fh:
            fh.write(text)
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
