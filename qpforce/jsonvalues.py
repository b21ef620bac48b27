"""JSON as qpforce writes it: strict JSON (no ``NaN`` or ``Infinity``, which Python's
``json`` writes by default and other readers refuse), non-finite floats as ``null``, numpy
values as Python's."""

from __future__ import annotations

import json
import math

import numpy as np


def jsonable(value):
    """``value`` as JSON values: dicts and sequences element-wise, numpy values as Python's,
    non-finite floats as None, anything else JSON cannot hold as its ``str``."""
    if isinstance(value, dict):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return jsonable(value.tolist())
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if value is None or isinstance(value, (bool, int, str)):
        return value
    return str(value)


def json_text(value, indent: int | None = 2) -> str:
    """``value`` as strict JSON text (:func:`jsonable` first)."""
    return json.dumps(jsonable(value), indent=indent, allow_nan=False)
