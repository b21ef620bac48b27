"""Short vectors in the per-tick code: as Python floats, checked as 3-vectors, and the empty
array that stands for "none" in the compiled kernels' arguments."""

from __future__ import annotations

import numpy as np

from ..errors import InvalidProblemError


def floats(vector, n: int | None = None) -> list[float]:
    """The first ``n`` (all) entries of a short vector as Python floats: the per-tick scalar
    arithmetic without numpy's per-element overhead (the same IEEE operations, so the same
    results)."""
    if isinstance(vector, np.ndarray):
        return (vector if n is None else vector[:n]).tolist()
    return [float(x) for x in (vector if n is None else vector[:n])]


EMPTY = np.zeros(0)
"""An empty float array, read-only: "none" for the kernels' optional vectors."""
EMPTY.flags.writeable = False


def vector3(value, what: str, error: type[Exception] = InvalidProblemError) -> np.ndarray:
    """``value`` as a float (3,) array (itself if it is one; a user's lists or integers
    converted); ``error`` naming ``what`` for anything else."""
    if isinstance(value, np.ndarray) and value.dtype == np.float64 and value.shape == (3,):
        return value
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        array = None
    if array is None or array.shape != (3,):
        raise error(f"{what} must be 3 numbers (world frame), got {value!r}")
    return array
