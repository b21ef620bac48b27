"""Type tests for a user's numbers: Python's and numpy's scalars alike, never a bool."""

from __future__ import annotations

import numbers

import numpy as np


def is_integer(value) -> bool:
    """An integer, Python's or numpy's (``np.int64(5)``), not a bool."""
    return isinstance(value, numbers.Integral) and not isinstance(value, (bool, np.bool_))


def is_real(value) -> bool:
    """A real number, Python's or numpy's (``np.float32(1.1)``, an integer too), not a
    bool; finiteness is the caller's to test."""
    return isinstance(value, numbers.Real) and not isinstance(value, (bool, np.bool_))
