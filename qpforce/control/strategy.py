"""Strategies chosen by name: a registry of one kind's dataclasses (SWC's foot
placement laws, its torso reference rules), made with their fields as options and typed
errors for an unknown name or option."""

from __future__ import annotations

import numbers
import typing
from dataclasses import fields, is_dataclass
from typing import Any

from .. import plugins
from ..checks import check_registry_entry
from ..errors import ConfigError, UnknownNameError


class StrategyRegistry:
    """The strategies of one ``kind`` (a noun for the error messages, e.g. "foot
    placement"), each a class made from its options; ``members`` are the attributes a
    strategy class must have (its protocol's), checked when one is registered."""

    def __init__(self, kind: str, classes: dict[str, type], members: tuple[str, ...] = ()):
        self.kind = kind
        self.members = members
        self._classes = dict(classes)
        plugins.track(kind, self._classes)

    def register(self, name: str, cls: type) -> None:
        """Add the strategy class ``cls`` under ``name`` (overwrites one of that name): a
        dataclass (frozen unless it keeps state) whose fields are its options, with the
        protocol's members; a ``ConfigError`` otherwise."""
        check_registry_entry(self.kind, name, cls, "--set's lists split at ','",
                             "my-law", "strategy")
        if not isinstance(cls, type) or not is_dataclass(cls):
            raise ConfigError(f"{self.kind} {name!r}: a strategy is a dataclass class (its "
                              f"fields are its options, e.g. @dataclass(frozen=True) class "
                              f"MyLaw: gain: float = 1.0), got {cls!r:.80}")
        missing = [m for m in self.members if not hasattr(cls, m)]
        if missing:
            raise ConfigError(f"{self.kind} {name!r}: {cls.__name__} lacks "
                              f"{', '.join(missing)} of the {self.kind} protocol (needed: "
                              f"{', '.join(self.members)})")
        self._classes[name] = cls
        plugins.note_registration(self.kind, name)

    def available(self) -> list[str]:
        return sorted(self._classes)

    def _class(self, name: str) -> type:
        if not isinstance(name, str):  # a list is unhashable: a bare TypeError otherwise
            raise UnknownNameError(f"a {self.kind}'s name must be a string, one of "
                                   f"{', '.join(self.available())}; got {name!r:.80}")
        if name not in self._classes:
            raise UnknownNameError(f"unknown {self.kind} {name!r}; available: "
                                   f"{', '.join(self.available())}"
                                   f"{plugins.unknown_hint(self.kind, name)}")
        return self._classes[name]

    def defaults(self, name: str) -> dict[str, Any]:
        """The options of the strategy of that name with their defaults."""
        from dataclasses import MISSING

        return {f.name: (f.default if f.default is not MISSING else None)
                for f in fields(self._class(name)) if f.init}

    def summary(self, name: str) -> str:
        """The first paragraph of the strategy's docstring, on one line."""
        return " ".join((self._class(name).__doc__ or "").strip().split("\n\n")[0].split())

    def options(self, name: str) -> tuple[str, ...]:
        """The options the strategy of that name takes (its dataclass fields)."""
        return tuple(f.name for f in fields(self._class(name)) if f.init)

    def make(self, name: str, /, **options: Any):
        """The strategy of that name (options: its dataclass fields)."""
        cls = self._class(name)
        taken = self.options(name)
        unknown = [key for key in options if key not in taken]
        if unknown:
            owners = [other for other in self.available()
                      if other != name and unknown[0] in self.options(other)]
            hint = f"; {unknown[0]!r} is an option of {' and '.join(map(repr, owners))}: " \
                   f"choose that {self.kind} by name" if owners else ""
            raise ConfigError(f"{self.kind} {name!r} has no option {unknown[0]!r}; its "
                              f"options: {', '.join(taken) if taken else 'none'}{hint}")
        for key, value in options.items():
            self._check_type(name, cls, key, value)
        try:
            return cls(**options)
        except TypeError as exc:
            raise ConfigError(f"{self.kind} {name!r}: {exc}") from None

    def _check_type(self, name: str, cls: type, option: str, value: Any) -> None:
        """A ``ConfigError`` for an option's value of another kind than its field's plain
        annotation (``float``: a real number, not a bool; ``int``: an integer; ``bool``;
        ``str``); other annotations, and ones that do not resolve, are the class's to check."""
        try:
            expected = typing.get_type_hints(cls).get(option)
        except Exception:  # an annotation naming what its module does not import
            return
        kinds = {float: ("a number", lambda v: isinstance(v, numbers.Real)),
                 int: ("an integer", lambda v: isinstance(v, numbers.Integral)),
                 bool: ("True or False", lambda v: isinstance(v, bool)),
                 str: ("a string", lambda v: isinstance(v, str))}
        if expected not in kinds:
            return
        what, accepts = kinds[expected]
        if accepts(value) and (expected is bool or not isinstance(value, bool)):
            return
        raise ConfigError(f"{self.kind} {name!r}: option {option} must be {what} "
                          f"({expected.__name__}), got {value!r:.60} "
                          f"({type(value).__name__})")
