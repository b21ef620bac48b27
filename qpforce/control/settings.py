"""The checks every settings dataclass (scenario configs, SWC's) runs on its fields."""

from __future__ import annotations

import dataclasses
import functools

import numpy as np

from ..errors import ConfigError, InvalidOptionError


def validate_settings(config) -> None:
    """Raise :class:`ConfigError` when a numeric field of ``config`` is not a finite number
    (e.g. ``--set squat_amplitude_m=abc``), a bool field is not a bool, or a field the class
    lists in its ``NONNEGATIVE`` (durations, frequencies, gains, lengths that cannot point
    the other way) is negative."""
    name = type(config).__name__
    for f in dataclasses.fields(config):
        value = getattr(config, f.name)
        kind = str(f.type)
        if kind in ("float", "int") or kind.startswith("float |"):
            if value is None and "None" in kind:
                continue
            if isinstance(value, (np.integer, np.floating)):  # numpy's numbers: Python's
                value = int(value) if kind == "int" and isinstance(value, np.integer) \
                    else float(value)
                object.__setattr__(config, f.name, value)  # frozen dataclasses too
            if isinstance(value, bool) or not isinstance(value, (int, float)) \
                    or not np.isfinite(value):
                raise ConfigError(f"{name}.{f.name} must be a finite number, got {value!r}")
        elif kind == "bool":
            if isinstance(value, np.bool_):
                object.__setattr__(config, f.name, bool(value))
            elif not isinstance(value, bool):
                raise ConfigError(f"{name}.{f.name} must be true or false, got {value!r}")
    for field_name in getattr(config, "NONNEGATIVE", ()):
        value = getattr(config, field_name)
        if value is not None and value < 0:
            raise ConfigError(f"{name}.{field_name} must be >= 0, got {value!r}")


def known_fields(cls):
    """Class decorator for a settings dataclass: a keyword that is not one of its fields
    raises :class:`~qpforce.errors.InvalidOptionError` (a ``TypeError``) naming the fields
    it has, instead of the bare ``TypeError`` of the generated ``__init__``."""
    init = cls.__init__
    names = tuple(f.name for f in dataclasses.fields(cls) if f.init)

    @functools.wraps(init)
    def checked_init(self, *args, **kwargs):
        unknown = [key for key in kwargs if key not in names]
        if unknown:
            raise InvalidOptionError(f"{cls.__name__} has no setting "
                                     f"{', '.join(map(repr, unknown))}; its settings: "
                                     f"{', '.join(names)}")
        init(self, *args, **kwargs)

    cls.__init__ = checked_init
    return cls
