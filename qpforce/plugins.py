"""Extensions: plugins loaded by name or path, and what this process registered, carried to
the worker processes of a study.

A plugin is a Python module whose import registers what it adds through qpforce's public
registration functions (``solvers.registry.register``, ``scenarios.register_scenario``,
``robots.register``, ``placement.register_placement``,
``torso_reference.register_torso_reference``). The command line loads those named by
``qpforce --plugin MODULE_OR_FILE ...`` and those installed packages declare under the entry
point group :data:`ENTRY_POINT_GROUP` (docs/extending.md).

Studies with ``jobs > 1`` run in spawned processes, which import qpforce afresh: what the
main process registered after qpforce's import (in a plugin or in a script's ``main()``) is
sent to each of them when the pool starts (:func:`worker_setup`), with the plugin files to
load first, so that a user's distributor, scenario, robot or strategy is known there too.
"""

from __future__ import annotations

import hashlib
import importlib
import importlib.util
import multiprocessing
import os
import pickle
import sys
import warnings
from collections.abc import Callable, Iterable, MutableMapping
from pathlib import Path
from types import ModuleType

from .errors import ConfigError, PluginError

ENTRY_POINT_GROUP = "qpforce.plugins"
"""The entry point group of installed plugins: each entry names a module (``pkg.mod``),
imported, or a callable (``pkg.mod:register``), called without arguments."""

DISABLE_AUTOLOAD = "QPFORCE_DISABLE_PLUGIN_AUTOLOAD"
"""The environment variable that, set to 1, keeps the installed plugins from loading (a
broken one stops every command otherwise)."""

_registries: dict[str, MutableMapping] = {}  # kind -> the registry's name -> entry mapping
_journal: dict[tuple[str, str], None] = {}  # (kind, name) registered after the import, in order
_ready = False  # qpforce's own registrations are done (set at the end of its __init__)
_shipped: dict[str, set[str]] = {}  # kind -> the names qpforce ships
_replaying = False  # a worker applying the main process's setup, which warned already
_PACKAGE = str(Path(__file__).resolve().parent) + os.sep  # qpforce's files: a warning's caller
_files: dict[str, str] = {}  # plugin files loaded here: module name -> path
_loaded: list[str] = []  # the plugins loaded here, as given (module names, paths, entries)
_replay: list[str] = []  # plugin files (paths) and modules loaded here, in order: a worker's
_applied: set[bytes] = set()  # the worker setups applied in this process (Ray reuses one)
_unavailable: dict[tuple[str, str], str] = {}  # in a worker: entries it could not rebuild


def track(kind: str, registry: MutableMapping, shipped: Iterable[str] = ()) -> None:
    """Make the registry of ``kind`` (e.g. "distributor") known, as its name -> entry
    mapping, so that what is added to it can be sent to worker processes; ``shipped``: names
    qpforce ships that are registered when first used (the robots' descriptions), besides
    those the registry holds when qpforce's import is done."""
    _registries[kind] = registry
    _shipped.setdefault(kind, set()).update(shipped)


def note_registration(kind: str, name: str) -> None:
    """Called by every registration function: after qpforce's own, the entry ``name`` of
    ``kind`` is the user's, and is sent to worker processes. The first registration that
    replaces a name qpforce ships warns (:func:`_warn_replaced`); one the user made before is
    replaced without a word."""
    if _ready:
        if name in _shipped.get(kind, ()) and (kind, name) not in _journal:
            _warn_replaced(kind, name)
        _journal.pop((kind, name), None)
        _journal[(kind, name)] = None


def _warn_replaced(kind: str, name: str) -> None:
    """A ``UserWarning`` that the user's entry ``name`` of ``kind`` replaces the shipped one,
    pointing at the first caller outside qpforce (the plugin's line); none in a worker
    process, where the main process's plugins and registrations are applied again (it
    warned itself) and a spawned process runs the main script again."""
    if _replaying or _rerunning_main() or multiprocessing.parent_process() is not None:
        return
    level, frame = 3, sys._getframe(2)  # the registry's function, and its stacklevel
    while frame is not None and os.path.realpath(frame.f_code.co_filename).startswith(_PACKAGE):
        level, frame = level + 1, frame.f_back
    warnings.warn(f"the {kind} registry's {name!r} is registered again: yours replaces the "
                  f"one qpforce ships (here and in the worker processes); to keep both, "
                  f"register yours under a new name, e.g. 'my-{name}'", stacklevel=level)


def _rerunning_main() -> bool:
    """Whether this is a spawned process running the main script again before its work
    (multiprocessing runs it as ``__mp_main__``, a module of its own until it is done;
    elsewhere ``__mp_main__`` is ``__main__`` or absent)."""
    again = sys.modules.get("__mp_main__")
    return again is not None and again is not sys.modules.get("__main__")


def mark_ready() -> None:
    """qpforce's own registrations are done: what is registered from now on is the user's,
    and what the registries hold now is what qpforce ships."""
    global _ready
    for kind, registry in _registries.items():
        _shipped.setdefault(kind, set()).update(registry)
    _ready = True


def load_plugin(spec: str) -> ModuleType:
    """Import the plugin ``spec``: a module name (``my_lab.qpforce_plugin``, on the Python
    path) or a path to a ``.py`` file. Its import registers what it adds. Loading the same
    one again does nothing. A :class:`PluginError` if it cannot be found or its import
    fails (with the cause)."""
    if not isinstance(spec, str) or not spec.strip():
        raise ConfigError(f"a plugin is a module name (e.g. my_lab.qpforce_plugin) or a path "
                          f"to a .py file, got {spec!r}")
    if spec.endswith(".py") or "/" in spec or "\\" in spec:
        module = _load_file(spec)
    else:
        try:
            module = importlib.import_module(spec)
        except ModuleNotFoundError as exc:
            if exc.name is not None and (spec == exc.name or spec.startswith(exc.name + ".")):
                here = Path(*spec.split(".")).with_suffix(".py")
                hint = (f"{here} is a file here: give it as a path, ./{here.as_posix()} (the "
                        f"current directory is not on the qpforce command's Python path)"
                        if here.is_file() else "give its package's name as `import` takes "
                        "it, or a path to a .py file (e.g. ./my_plugin.py)")
                raise PluginError(f"plugin {spec!r}: no module of that name on the Python "
                                  f"path ({sys.path[0] or '.'} first); {hint}") from None
            raise PluginError(f"plugin {spec!r} failed to import: {exc}") from exc
        except PluginError:
            raise
        except Exception as exc:
            raise PluginError(f"plugin {spec!r} failed to import: "
                              f"{type(exc).__name__}: {exc}") from exc
    if spec not in _loaded:
        _loaded.append(spec)
    again = getattr(module, "__file__", None) if module.__name__ in _files else module.__name__
    if again and again not in _replay:
        _replay.append(again)
    return module


def _load_file(spec: str) -> ModuleType:
    path = Path(spec).expanduser().resolve()
    if path.suffix != ".py" or not path.is_file():
        raise PluginError(f"plugin {spec!r}: no Python file there (a plugin file is a .py "
                          f"file; a module on the Python path is given by its name)")
    for name, known in _files.items():
        if known == str(path):
            return sys.modules[name]
    name = f"qpforce_plugin_{path.stem}"
    if name in sys.modules or name in _files:
        raise PluginError(f"plugin {spec!r}: a plugin module named {path.stem!r} is loaded "
                          f"already, from {_files.get(name, 'elsewhere')}; give the files "
                          f"different names")
    module_spec = importlib.util.spec_from_file_location(name, path)
    if module_spec is None or module_spec.loader is None:
        raise PluginError(f"plugin {spec!r}: Python cannot load {path} as a module")
    module = importlib.util.module_from_spec(module_spec)
    sys.modules[name] = module  # its functions pickle by this name (worker processes)
    try:
        module_spec.loader.exec_module(module)
    except Exception as exc:
        del sys.modules[name]
        raise PluginError(f"plugin {spec!r} failed to import: "
                          f"{type(exc).__name__}: {exc}") from exc
    _files[name] = str(path)
    return module


def load_entry_point_plugins() -> list[str]:
    """Load the installed plugins (entry point group :data:`ENTRY_POINT_GROUP`); their
    names. A :class:`PluginError` naming the entry and its distribution if one fails. None
    with the environment variable :data:`DISABLE_AUTOLOAD` set (to 1)."""
    from importlib.metadata import entry_points

    if os.environ.get(DISABLE_AUTOLOAD, "") not in ("", "0"):
        return []
    names = []
    for entry in entry_points(group=ENTRY_POINT_GROUP):
        key = f"entry point {entry.name} = {entry.value}"
        if key in _loaded:
            continue
        owner = getattr(entry.dist, "name", None) or "an installed package"
        try:
            target = entry.load()
            if callable(target) and not isinstance(target, ModuleType):
                target()
        except Exception as exc:
            raise PluginError(f"the plugin {entry.name!r} of {owner} ({ENTRY_POINT_GROUP} "
                              f"entry point {entry.value!r}) failed to load: "
                              f"{type(exc).__name__}: {exc} (uninstall it, or set "
                              f"{DISABLE_AUTOLOAD}=1 to skip the installed plugins)") from exc
        _loaded.append(key)
        names.append(entry.name)
    return names


def loaded_plugins() -> list[str]:
    """The plugins loaded in this process, as given (module names, paths, entry points)."""
    return list(_loaded)


def user_registrations() -> dict[str, list[str]]:
    """What was registered after qpforce's own registrations: kind -> names, in order."""
    out: dict[str, list[str]] = {}
    for kind, name in _journal:
        out.setdefault(kind, []).append(name)
    return out


def source_digest(kind: str, name: str) -> str | None:
    """The SHA-1 of the source file that defines the user's entry ``name`` of ``kind`` (its
    factory's or class's module), for a comparison cell's key: an edited plugin is a new
    cell. None for qpforce's own entries and for what has no source file."""
    if (kind, name) not in _journal:
        return None
    entry = _registries[kind].get(name)
    target = getattr(entry, "factory", entry)
    target = getattr(target, "func", target)  # functools.partial
    module = sys.modules.get(getattr(target, "__module__", None) or "")
    path = getattr(module, "__file__", None)
    if not path or not Path(path).is_file():
        return None
    return hashlib.sha1(Path(path).read_bytes()).hexdigest()


def worker_setup() -> tuple[tuple[str, ...], bool, bytes]:
    """The arguments of :func:`init_worker` for a spawned process: the plugins loaded here by
    name or file, in their order, whether the installed ones were loaded, and the user's
    registrations, each pickled. An entry that cannot be pickled (a lambda, a function
    defined inside another) is sent as the reason instead: unless a plugin or module the
    worker imports registers it there too, the worker says why it does not have it
    (:func:`unknown_hint`)."""
    entries = []
    for kind, name in _journal:
        entry = _registries[kind].get(name)
        if entry is None:
            continue
        try:
            entries.append((kind, name, pickle.dumps(entry), None))
        except Exception as exc:
            entries.append((kind, name, None, f"it cannot be pickled: {type(exc).__name__}: "
                                              f"{exc}"))
    installed = any(spec.startswith("entry point ") for spec in _loaded)
    return tuple(_replay), installed, pickle.dumps(entries)


def init_worker(plugins: tuple[str, ...], installed: bool, registrations: bytes) -> None:
    """A spawned worker's start (or a Ray task's; a setup applied once is not applied
    again): load the installed plugins if the main process did, and ``plugins`` in their
    order (files under the names they have in the main process, modules), then add the
    main process's registrations to the registries. An entry the main process could not
    send is kept where this process registered it too (a plugin, or a module the main
    script imports, registers it again here); otherwise it is unavailable, with the
    reason."""
    import qpforce  # noqa: F401  (its own registrations, and the registries' tracking)

    global _replaying
    setup = hashlib.sha1(repr((plugins, installed)).encode() + registrations).digest()
    if setup in _applied:
        return
    _replaying = True  # a shipped name replaced: the main process said so
    try:
        if installed:
            load_entry_point_plugins()
        for plugin in plugins:
            load_plugin(plugin)
        for kind, name, entry, reason in pickle.loads(registrations):
            if entry is not None:
                try:
                    _registries[kind][name] = pickle.loads(entry)
                    note_registration(kind, name)
                    continue
                except Exception as exc:  # e.g. a function of an interactive interpreter's
                    reason = f"it cannot be rebuilt here: {type(exc).__name__}: {exc}"
            if (kind, name) in _journal and name in _registries[kind]:
                continue  # registered here too, after qpforce's import
            _registries[kind].pop(name, None)  # not a shipped entry of that name instead
            _unavailable[(kind, name)] = reason
    finally:
        _replaying = False
    _applied.add(setup)


_WORKER_ADVICE = ("register a class or a function defined at a module's top level, in a "
                  "module or a plugin file (qpforce --plugin), not a lambda, a nested "
                  "function or one of an interactive interpreter; or run with jobs=1")
"""How to make an entry reach the worker processes (an unknown-name error there, the
refusal before a parallel run)."""


def unknown_hint(kind: str, name: str) -> str:
    """For an unknown-name error in a worker process: why the main process's entry of that
    name is missing here ("" if it is not one)."""
    reason = _unavailable.get((kind, name))
    if reason is None:
        return ""
    return (f"; the main process registered it, but not for its worker processes ({reason}):"
            f" {_WORKER_ADVICE}")


def unavailable_entries() -> dict[tuple[str, str], str]:
    """In a worker process, after :func:`init_worker`: the main process's entries it could
    neither rebuild nor register itself, (kind, name) -> the reason (none in the main
    process)."""
    return dict(_unavailable)


def names_in(work: object) -> set[str]:
    """Every string in ``work`` (what a parallel run sends its workers: cells, studies,
    their tuples, dicts and dataclasses' fields), and the part before a ``/``
    (``qp-pyramid/daqp``): the names its runs may look up in a registry."""
    import dataclasses

    found: set[str] = set()
    stack, seen = [work], set()
    while stack:
        item = stack.pop()
        if isinstance(item, str):
            found.update((item, item.split("/", 1)[0]))
        elif id(item) in seen:
            continue
        elif isinstance(item, (tuple, list, set, frozenset)):
            seen.add(id(item))
            stack.extend(item)
        elif isinstance(item, dict):
            seen.add(id(item))
            stack.extend(item.keys())
            stack.extend(item.values())
        elif dataclasses.is_dataclass(item) and not isinstance(item, type):
            seen.add(id(item))
            stack.extend(getattr(item, f.name) for f in dataclasses.fields(item))
    return found


def refuse_unavailable_in_workers(work: object, probe: Callable[[], dict], jobs: int) -> None:
    """A :class:`ConfigError` before a parallel run of ``jobs`` processes when a user's entry
    that ``work`` names (:func:`names_in`) would be missing in its workers: sent pickled
    unless it cannot be (a lambda, a nested function), registered there again if a plugin
    or a module they import registers it; ``probe()`` asks a started worker what it lacks
    (:func:`unavailable_entries`), only when ``work`` names one of the user's entries.
    Otherwise each of its runs would fail there, one by one."""
    names = names_in(work)
    mine = {(kind, name) for kind, name in _journal if name in names}
    if not mine:
        return
    missing = {key: reason for key, reason in probe().items() if key in mine}
    if missing:
        listed = "; ".join(f"{kind} {name!r}: {reason}" for (kind, name), reason
                           in sorted(missing.items()))
        raise ConfigError(f"this parallel run (jobs={jobs}) needs what this process "
                          f"registered but its worker processes cannot have ({listed}), and "
                          f"no plugin or module they import registers it again, so each of "
                          f"its runs would fail there; no run was started: {_WORKER_ADVICE}")
