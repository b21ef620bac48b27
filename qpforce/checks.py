"""Type tests for a user's numbers (Python's and numpy's scalars alike, never a bool) and
the checks of a study's fields built on them: sequences, counts, distributor names."""

from __future__ import annotations

import numbers
from collections.abc import Callable, Mapping

import numpy as np


def is_integer(value) -> bool:
    """An integer, Python's or numpy's (``np.int64(5)``), not a bool."""
    return isinstance(value, numbers.Integral) and not isinstance(value, (bool, np.bool_))


def is_real(value) -> bool:
    """A real number, Python's or numpy's (``np.float32(1.1)``, an integer too), not a
    bool; finiteness is the caller's to test."""
    return isinstance(value, numbers.Real) and not isinstance(value, (bool, np.bool_))


def expect_type(value, kind, what: str, hint: str, optional: bool = False) -> None:
    """A ``ConfigError`` "WHAT must be HINT, got VALUE" unless ``value`` is a ``kind`` (or
    None, if ``optional``): ``what`` names the argument with its owner (``"simulate():
    robot"``), ``hint`` what to give (``"a RobotModel, e.g. qpforce.robots.load('model1')"``)."""
    from .errors import ConfigError

    if not (isinstance(value, kind) or (optional and value is None)):
        raise ConfigError(f"{what} must be {hint}, got {value!r:.80}")


def few_names(names: list[str], shown: int = 8) -> str:
    """``names`` for a message: the first ``shown`` joined by commas, ``...`` after them if
    there are more (a model's bodies, which a humanoid has 30 of)."""
    return ", ".join(names[:shown]) + (", ..." if len(names) > shown else "")


def _as_number(text: str) -> int | float | None:
    """``text`` read as an int, else a float, else None."""
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    return None


def check_sequence(what: str, value, kind: str, example: str,
                   item_ok: Callable[[object], bool] | None = None) -> None:
    """A ``ConfigError`` unless ``value`` is a non-empty tuple or list whose items pass
    ``item_ok``: ``what`` names the field, ``kind`` its items (``"distributor names"``),
    ``example`` a value to write; a lone string is refused with it in a tuple."""
    from .errors import ConfigError

    if isinstance(value, str):
        hint = ""
        if item_ok is None or item_ok(value):
            hint = f": write ({value!r},)"
        elif _as_number(value) is not None and item_ok(_as_number(value)):
            hint = f": write ({_as_number(value)!r},)"  # "3" for seeds: (3,), not ('3',)
        raise ConfigError(f"{what} must be a tuple of {kind}, e.g. {example}, not the string "
                          f"{value!r} (read letter by letter){hint}")
    if not isinstance(value, (tuple, list)) or not value:
        raise ConfigError(f"{what} must be a non-empty tuple of {kind}, e.g. {example}, got "
                          f"{value!r}")
    bad = [item for item in value if item_ok is not None and not item_ok(item)]
    if bad:
        raise ConfigError(f"{what} must be a tuple of {kind}, e.g. {example}; got {bad[0]!r} "
                          f"in {value!r}")


def check_pairs(what: str, value, example: str) -> None:
    """A ``ConfigError`` unless ``value`` is a mapping (a dict) or a tuple or list of (name,
    value) pairs whose names are strings (a study's settings, options, plant variation):
    ``what`` names the field, ``example`` a value to write."""
    from .errors import ConfigError

    if isinstance(value, Mapping):
        items = list(value.items())
    elif isinstance(value, (tuple, list)):
        items = list(value)
    else:
        raise ConfigError(f"{what} must be (name, value) pairs, e.g. {example}, got {value!r}")
    for item in items:
        if not (isinstance(item, (tuple, list)) and len(item) == 2 and isinstance(item[0], str)):
            raise ConfigError(f"{what} must be (name, value) pairs, e.g. {example}; got "
                              f"{item!r} in {value!r}")


def sorted_pairs(what: str, value, example: str, keyed: bool = True,
                 note: str = "") -> tuple[tuple[str, object], ...]:
    """``value`` (a mapping or (name, value) pairs, :func:`check_pairs`) as pairs sorted by
    name; a name given twice is an error (``note``: why, for :func:`refuse_repeats`).
    ``keyed``: the values as Python's JSON values (numpy's numbers as Python's, lists as
    tuples: one key, one JSON text for one content), for a comparison cell's key; False:
    as given (a strategy's options, which its own checks read: NaN stays NaN)."""
    from .jsonvalues import jsonable

    check_pairs(what, value, example)
    items = list(value.items()) if isinstance(value, Mapping) else [tuple(i) for i in value]
    refuse_repeats(what, tuple(name for name, _ in items), note)

    def frozen(v):
        return tuple(frozen(x) for x in v) if isinstance(v, (list, tuple)) else v

    return tuple(sorted((name, frozen(jsonable(v)) if keyed else v) for name, v in items))


def check_count(what: str, value, minimum: int = 1) -> None:
    """A ``ConfigError`` unless ``value`` is an integer (:func:`is_integer`) >= ``minimum``."""
    from .errors import ConfigError

    if not (is_integer(value) and value >= minimum):
        raise ConfigError(f"{what} must be an integer >= {minimum}, got {value!r}")


def check_distributors(what: str, names, options: dict | None = None,
                       baselines: tuple[str, ...] = ()) -> None:
    """A typed error unless ``names`` is a tuple of distributor names that the solvers'
    registry makes (with ``options``): an unknown formulation, backend (``qp-pyramid/daqp``)
    or option is refused before any run; ``baselines`` are names the caller runs itself
    (``tsid``)."""
    from . import solvers

    check_sequence(what, names, "distributor names", "('pinv',) or ('pinv', "
                   "'qp-pyramid/daqp')", lambda name: isinstance(name, str))
    from .errors import InvalidOptionError

    for name in names:
        if name in baselines:
            continue
        try:
            solvers.make(name, **(options or {}))
        except InvalidOptionError as exc:
            others = [n for n in names if n != name and n not in baselines]
            if not options or not others or "has no option" not in str(exc):
                raise
            raise InvalidOptionError(  # compare --distributor-option with pinv among the QPs
                f"{exc}; the options ({', '.join(options)}) go to every one of {what}: run "
                f"{name} without them, in a run of its own") from None


def refuse_repeats(what: str, values: tuple, note: str = "") -> None:
    """A ``ConfigError`` if ``values`` holds one twice (a run repeated, counted twice):
    ``what`` names the option or field, ``note`` says why two of them are the same."""
    from .errors import ConfigError

    repeated = sorted({str(v) for v in values if values.count(v) > 1})
    if repeated:
        raise ConfigError(f"{what} gives {', '.join(repeated)} more than once{note}; give "
                          f"each once")


def check_registry_entry(kind: str, name, factory, splits: str, example: str,
                         returns: str) -> None:
    """A ``ConfigError`` unless ``name`` is a non-empty string without ``/`` or ``,`` and
    ``factory`` a callable: what a registry (of ``kind``: "scenario", "distributor") takes;
    ``splits`` says where the CLI or the registry cut names, ``example`` a good name,
    ``returns`` what the factory builds."""
    from .errors import ConfigError

    if not isinstance(name, str) or not name.strip() or "/" in name or "," in name:
        raise ConfigError(f"a {kind}'s name must be a non-empty string without '/' or ',' "
                          f"({splits}), e.g. {example!r}, got {name!r}")
    if not callable(factory):
        raise ConfigError(f"{kind} {name!r}: the factory must be a callable that returns a "
                          f"{returns} (a class or a function), got {factory!r}")
