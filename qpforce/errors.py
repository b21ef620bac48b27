"""One exception hierarchy for qpforce, rooted in :class:`QPForceError`.

Every error says what was wrong and what would be right. Subclasses also derive from the
matching built-in (``ValueError``, ``LookupError``, ...) so generic handlers keep working.
"""

from __future__ import annotations


class QPForceError(Exception):
    """Root of every error qpforce raises on purpose."""


class InvalidProblemError(QPForceError, ValueError):
    """A contact problem (or other numeric input) has NaN/inf entries, bad shapes or values."""


class ZMPOutsideSupportError(QPForceError, ValueError):
    """A requested ZMP lies outside the support polygon of the active contact points.

    Carries the evidence: ``zmp`` (x, y) [m], the polygon ``vertices`` (k, 2) [m] and the
    ``distance_m`` from the ZMP to the polygon.
    """

    def __init__(self, message: str, zmp=None, vertices=None, distance_m: float = float("nan")):
        super().__init__(message)
        self.zmp = zmp
        self.vertices = vertices
        self.distance_m = distance_m


class UnknownNameError(QPForceError, LookupError):
    """A name (distributor, scenario, robot, option) that is not registered."""

    def __str__(self) -> str:  # LookupError/KeyError would quote the message
        return str(self.args[0]) if self.args else ""


class UnknownKeyError(UnknownNameError, KeyError):
    """A key that a mapping-like object (a :class:`~qpforce.sim.loop.SimulationLog`'s
    arrays) does not hold; a ``KeyError`` too, so ``except KeyError`` still catches it."""


class InvalidOptionError(QPForceError, TypeError):
    """An option passed to a factory is unknown or has a bad value."""


class ModelError(QPForceError, RuntimeError):
    """A robot model is missing something the controller needs (a site, a joint, a body)."""


class ConfigError(QPForceError, ValueError):
    """A scenario, gain set or CLI configuration is inconsistent."""


class SolverError(QPForceError, RuntimeError):
    """A distributor could not produce forces (the control loop falls back and counts it)."""


class WorkerError(QPForceError, RuntimeError):
    """A worker process of a parallel run (a sweep, a grid, a study) died before its work was
    done: killed by a signal, e.g. the out-of-memory killer's. Says what was kept."""


class PluginError(QPForceError, ImportError):
    """A plugin (``qpforce --plugin``, an installed ``qpforce.plugins`` entry point) could
    not be found or failed to import; says which and why."""
