"""Short vectors in the per-tick code: as Python floats, checked as 3-vectors, and the empty
array that stands for "none" in the compiled kernels' arguments; a user's arrays of numbers
checked (:func:`real_array`)."""

from __future__ import annotations

import numpy as np

from ..checks import is_real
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
    converted); ``error`` naming ``what`` for anything else: another shape, and text,
    booleans or None among the numbers (:func:`real_array`'s refusals)."""
    if isinstance(value, np.ndarray) and value.dtype == np.float64 and value.shape == (3,):
        return value
    try:
        array = real_array(value, what, "(3,)", error)
    except error as exc:  # its reason ("got text ...") under this function's message
        reason = str(exc).split(", got ", 1)[-1]
        raise error(f"{what} must be 3 numbers (world frame), got {reason}") from None
    if array.shape != (3,):
        raise error(f"{what} must be 3 numbers (world frame), got {value!r}")
    return array


_NOT_NUMBERS = {"b": "booleans (give numbers: True is not taken for 1)",
                "U": "text (give numbers, not strings)",
                "S": "bytes (give numbers, not strings)",
                "c": "complex numbers (a float conversion would drop the imaginary parts)"}
"""Why an array of a numpy kind other than integers and floats is not numbers."""


def real_array(value, what: str, expected: str,
               error: type[Exception] = InvalidProblemError) -> np.ndarray:
    """``value`` as a new float array (a copy, never the caller's own array), or ``error``
    naming ``what`` and the ``expected`` shape (``"(alpha, 3)"``) for anything but real
    numbers of one shape: a ragged sequence (numpy's bare "inhomogeneous shape"
    ``ValueError``), text (``"0.5"``, which numpy would read as a number), booleans (as
    :func:`~qpforce.checks.is_real` refuses ``True`` for a number), complex numbers (whose
    imaginary parts a float conversion drops) and other objects (None). The shape and the
    finiteness are the caller's to test."""
    try:
        raw = np.asarray(value)
    except (TypeError, ValueError):  # rows of different lengths or nesting
        raise error(f"{what} must be real numbers of shape {expected}, got a ragged "
                    f"sequence (its rows differ in length or nesting): {value!r:.120}") from None
    kind = raw.dtype.kind
    if kind in "iuf" and not isinstance(value, np.ndarray) and raw.size and any(
            isinstance(x, (bool, np.bool_))
            for x in np.asarray(value, dtype=object).ravel().tolist()):
        kind = "b"  # a bool among a list's numbers, which numpy reads as 0 or 1
    if kind == "O":  # None or other objects among the numbers
        bad = [x for x in raw.ravel().tolist() if not is_real(x)]
        if bad:
            raise error(f"{what} must be real numbers of shape {expected}, got "
                        f"{bad[0]!r}, which is not a number, in {value!r:.120}")
    elif kind not in "iuf":
        why = _NOT_NUMBERS.get(kind, f"values of type {raw.dtype}")
        raise error(f"{what} must be real numbers of shape {expected}, got {why}: "
                    f"{value!r:.120}")
    return np.array(raw, dtype=float)
