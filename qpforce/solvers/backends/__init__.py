"""Solver backends by name: fast paths (proxqp, daqp, osqp), clarabel (cones), any
``qpsolvers:<name>`` and any ``casadi:<plugin>``."""

from __future__ import annotations

import importlib.util

from ...errors import InvalidOptionError
from .base import BackendResult, SolverSettings

FAST_PATHS = {"proxqp": "proxsuite", "daqp": "daqp", "osqp": "osqp"}
CONE_SOLVERS = {"clarabel": "clarabel"}
QPSOLVERS_PACKAGES = {"proxqp": "proxsuite", "quadprog": "quadprog", "osqp": "osqp",
                      "daqp": "daqp", "clarabel": "clarabel", "piqp": "piqp",
                      "cvxopt": "cvxopt", "ecos": "ecos", "highs": "highspy",
                      "mosek": "mosek", "qpalm": "qpalm", "scs": "scs", "gurobi": "gurobipy"}


def install_hint(backend: str) -> str:
    """The command that installs ``backend`` (the solvers qpforce depends on come with it;
    casadi is the ``casadi`` extra; any other qpsolvers backend is its own package)."""
    if backend.startswith("casadi:"):
        return "pip install 'qpforce[casadi]'"
    name = backend.split(":", 1)[-1]
    package = {**QPSOLVERS_PACKAGES, **FAST_PATHS, **CONE_SOLVERS}.get(name, name)
    return f"pip install {package}"


def _installed(module: str) -> bool:
    return importlib.util.find_spec(module) is not None


def qpsolvers_names() -> list[str]:
    if not _installed("qpsolvers"):
        return []
    import qpsolvers

    return sorted(qpsolvers.available_solvers)


CASADI_PLUGINS = ("qpoases", "osqp", "proxqp", "daqp")


def available_backends(cones: bool = False) -> dict[str, bool]:
    """Backend name -> installed?, for a QP (``cones=False``) or the SOCP."""
    if cones:
        return {name: _installed(mod) for name, mod in CONE_SOLVERS.items()}
    out = {name: _installed(mod) for name, mod in FAST_PATHS.items()}
    out["clarabel"] = _installed("clarabel")
    for name in qpsolvers_names():
        out[f"qpsolvers:{name}"] = True
    casadi_ok = _installed("casadi")
    for plugin in CASADI_PLUGINS:
        out[f"casadi:{plugin}"] = casadi_ok
    return out


def make_backend(solver: str, settings: SolverSettings, cones: bool = False):
    """Instantiate a backend; errors list the valid names and how to install a missing one."""
    valid = available_backends(cones)
    if cones and solver not in CONE_SOLVERS:
        raise InvalidOptionError(
            f"socp-cone needs a second-order-cone solver; valid: {', '.join(CONE_SOLVERS)}, "
            f"got {solver!r}")
    if solver.startswith("qpsolvers:"):
        name = solver.split(":", 1)[1]
        if solver not in valid:
            known = name in QPSOLVERS_PACKAGES
            raise InvalidOptionError(
                f"qpsolvers backend {name!r} is not installed; installed: "
                f"{', '.join(qpsolvers_names()) or 'none'}; "
                + (install_hint(solver) if known else
                   f"qpsolvers knows no backend of that name here (its backends: "
                   f"{', '.join(sorted(QPSOLVERS_PACKAGES))})"))
        from .qpsolvers_backend import QPSolversBackend

        return QPSolversBackend(name, settings)
    if solver.startswith("casadi:"):
        plugin = solver.split(":", 1)[1]
        if not _installed("casadi"):
            raise InvalidOptionError(f"casadi is not installed; {install_hint(solver)}")
        if plugin not in CASADI_PLUGINS:
            raise InvalidOptionError(
                f"unknown casadi plugin {plugin!r}; valid: {', '.join(CASADI_PLUGINS)}")
        from .casadi_backend import CasadiBackend

        return CasadiBackend(plugin, settings)
    if solver not in valid:
        raise InvalidOptionError(
            f"unknown solver {solver!r}; valid: {', '.join(sorted(valid))}")
    if not valid[solver]:
        raise InvalidOptionError(f"solver {solver!r} is not installed; {install_hint(solver)}")
    if solver == "proxqp":
        from .proxqp import ProxQPBackend

        return ProxQPBackend(settings)
    if solver == "daqp":
        from .daqp_backend import DAQPBackend

        return DAQPBackend(settings)
    if solver == "osqp":
        from .osqp_backend import OSQPBackend

        return OSQPBackend(settings)
    from .clarabel_backend import ClarabelBackend

    return ClarabelBackend(settings, cones=cones)


__all__ = ["BackendResult", "SolverSettings", "available_backends", "make_backend"]
