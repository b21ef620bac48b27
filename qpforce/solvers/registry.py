"""Registry of contact-force distributors: ``available()``, ``make(name, **options)``."""

from __future__ import annotations

import inspect
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from .. import plugins
from ..checks import check_registry_entry
from ..errors import InvalidOptionError, QPForceError, UnknownNameError
from .interface import Distributor, require_distributor


@dataclass(frozen=True)
class DistributorEntry:
    name: str
    factory: Callable[..., Distributor]
    description: str
    not_options: tuple[str, ...] = ()
    """The factory's parameters this formulation does not use (refused as options)."""

    @property
    def options(self) -> dict[str, Any]:
        """Option name -> default value, from the factory's signature."""
        sig = inspect.signature(self.factory)
        return {n: p.default for n, p in sig.parameters.items()
                if p.kind in (p.KEYWORD_ONLY, p.POSITIONAL_OR_KEYWORD)
                and n not in self.not_options}


_REGISTRY: dict[str, DistributorEntry] = {}
plugins.track("distributor", _REGISTRY)


def register(name: str, factory: Callable[..., Distributor], description: str,
             not_options: tuple[str, ...] = ()) -> None:
    """Register a distributor factory under ``name`` (``not_options``: parameters of the
    factory that this distributor does not use, refused if given). A name is a non-empty
    string without ``/`` (which :func:`make` reads as ``NAME/BACKEND``) or ``,`` (where the
    CLI's ``--distributors`` splits), the factory a callable; a ``ConfigError`` otherwise."""
    check_registry_entry("distributor", name, factory, "make() reads 'NAME/BACKEND' as a "
                         "backend of NAME, --distributors splits at ','", "my-qp", "Distributor")
    _REGISTRY[name] = DistributorEntry(name, factory, description, tuple(not_options))
    plugins.note_registration("distributor", name)


def available() -> list[str]:
    """Names of the registered distributors."""
    return sorted(_REGISTRY)


def entries() -> list[DistributorEntry]:
    return [_REGISTRY[n] for n in available()]


def make(name: str, /, **options: Any) -> Distributor:
    """Build the distributor ``name`` with ``options``.

    Raises :class:`UnknownNameError` (listing the available names) or
    :class:`InvalidOptionError` (listing the valid options).
    """
    if not isinstance(name, str):
        raise UnknownNameError(f"a distributor is named by a string, got {name!r}; available "
                               f"distributors: {', '.join(available())}")
    if "/" in name:  # CLI form: formulation/backend, e.g. qp-pyramid/proxqp
        name, solver = name.split("/", 1)
        if name in _REGISTRY and "solver" not in _REGISTRY[name].options:
            raise InvalidOptionError(f"distributor {name!r} has no backend to choose: give "
                                     f"{name!r} alone, not {name + '/' + solver!r}")
        if not solver.strip():
            raise UnknownNameError(f"no backend after {name + '/'!r}: give one, e.g. "
                                   f"{name}/daqp (see 'qpforce distributors')")
        if "solver" in options and options["solver"] != solver:
            raise InvalidOptionError(
                f"solver given twice: {solver!r} in the name, {options['solver']!r} as option")
        options = {**options, "solver": solver}
    if name not in _REGISTRY:
        raise UnknownNameError(
            f"unknown distributor {name!r}; available distributors: {', '.join(available())}"
            f"{plugins.unknown_hint('distributor', name)}")
    entry = _REGISTRY[name]
    valid = entry.options
    unknown = sorted(set(options) - set(valid))
    listing = ", ".join(f"{k}={v!r}" for k, v in valid.items()) or "none"
    if unknown:
        raise InvalidOptionError(
            f"distributor {name!r} has no option(s) {', '.join(unknown)}; valid options "
            f"(with defaults): {listing}")
    try:
        distributor = entry.factory(**options)
    except QPForceError:
        raise
    except (TypeError, ValueError) as exc:  # a factory's own conversion, e.g. float("abc")
        given = ", ".join(f"{k}={v!r}" for k, v in options.items()) or "no options"
        raise InvalidOptionError(
            f"distributor {name!r} could not be made with {given}: {type(exc).__name__}: "
            f"{exc}; give each option a value of the kind its default has (options with "
            f"defaults: {listing})") from exc
    require_distributor(distributor, f"what the factory of distributor {name!r} returned")
    return distributor
