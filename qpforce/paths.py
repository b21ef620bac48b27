"""Output paths: what stands in the way of writing a directory or a file."""

from __future__ import annotations

from pathlib import Path


def file_in_the_way(path: str | Path, *, include_self: bool = True) -> Path | None:
    """The first of ``path`` (if ``include_self``) and its parents that exists as a file
    rather than a directory, so that ``path`` cannot be made a directory (or written under
    it); None when nothing is in the way."""
    out = Path(path)
    for part in ((out,) if include_self else ()) + tuple(out.parents):
        if part.exists() and not part.is_dir():
            return part
    return None
