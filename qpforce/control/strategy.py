"""Strategies chosen by name: a registry of one kind's frozen dataclasses (SWC's foot
placement laws, its torso reference rules), made with their fields as options and typed
errors for an unknown name or option."""

from __future__ import annotations

from dataclasses import fields
from typing import Any

from ..errors import ConfigError, UnknownNameError


class StrategyRegistry:
    """The strategies of one ``kind`` (a noun for the error messages, e.g. "foot
    placement"), each a class made from its options."""

    def __init__(self, kind: str, classes: dict[str, type]):
        self.kind = kind
        self._classes = dict(classes)

    def available(self) -> list[str]:
        return sorted(self._classes)

    def _class(self, name: str) -> type:
        if not isinstance(name, str):  # a list is unhashable: a bare TypeError otherwise
            raise UnknownNameError(f"a {self.kind}'s name must be a string, one of "
                                   f"{', '.join(self.available())}; got {name!r:.80}")
        if name not in self._classes:
            raise UnknownNameError(f"unknown {self.kind} {name!r}; available: "
                                   f"{', '.join(self.available())}")
        return self._classes[name]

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
        try:
            return cls(**options)
        except TypeError as exc:
            raise ConfigError(f"{self.kind} {name!r}: {exc}") from None
