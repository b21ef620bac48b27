"""Registry of contact-force distributors: ``available()``, ``make(name, **options)``."""

from __future__ import annotations

import inspect
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from ..errors import InvalidOptionError, UnknownNameError
from .interface import Distributor


@dataclass(frozen=True)
class DistributorEntry:
    name: str
    factory: Callable[..., Distributor]
    description: str

    @property
    def options(self) -> dict[str, Any]:
        """Option name -> default value, from the factory's signature."""
        sig = inspect.signature(self.factory)
        return {n: p.default for n, p in sig.parameters.items()
                if p.kind in (p.KEYWORD_ONLY, p.POSITIONAL_OR_KEYWORD)}


_REGISTRY: dict[str, DistributorEntry] = {}


def register(name: str, factory: Callable[..., Distributor], description: str) -> None:
    """Register a distributor factory under ``name``."""
    _REGISTRY[name] = DistributorEntry(name, factory, description)


def available() -> list[str]:
    """Names of the registered distributors."""
    return sorted(_REGISTRY)


def entries() -> list[DistributorEntry]:
    return [_REGISTRY[n] for n in available()]


def make(name: str, **options: Any) -> Distributor:
    """Build the distributor ``name`` with ``options``.

    Raises :class:`UnknownNameError` (listing the available names) or
    :class:`InvalidOptionError` (listing the valid options).
    """
    if "/" in name:  # CLI form: formulation/backend, e.g. qp-pyramid/proxqp
        name, solver = name.split("/", 1)
        if "solver" in options and options["solver"] != solver:
            raise InvalidOptionError(
                f"solver given twice: {solver!r} in the name, {options['solver']!r} as option")
        options = {**options, "solver": solver}
    if name not in _REGISTRY:
        raise UnknownNameError(
            f"unknown distributor {name!r}; available distributors: {', '.join(available())}")
    entry = _REGISTRY[name]
    valid = entry.options
    unknown = sorted(set(options) - set(valid))
    if unknown:
        listing = ", ".join(f"{k}={v!r}" for k, v in valid.items()) or "none"
        raise InvalidOptionError(
            f"distributor {name!r} has no option(s) {', '.join(unknown)}; valid options "
            f"(with defaults): {listing}")
    return entry.factory(**options)
