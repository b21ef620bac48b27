"""The distributor interface: what the balance controller asks of a distributor.

A distributor turns a :class:`~qpforce.solvers.problem.ContactProblem` into a
:class:`~qpforce.solvers.problem.Distribution`. :class:`DistributorBase` gives the optional
members their defaults; subclass it for your own.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np

from ..errors import ConfigError, InvalidOptionError, InvalidProblemError
from .problem import ContactProblem, Distribution
from .support import SupportPolygon


def flag_option(value, name: str) -> bool:
    """A distributor's on/off option: True or False (numpy's too), nothing else; a string
    such as ``"no"`` is an ``InvalidOptionError`` rather than Python's truthy text."""
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    raise InvalidOptionError(f"{name} must be true or false, got {value!r}")


def require_problem(problem, distributor_name: str) -> None:
    """An ``InvalidProblemError`` unless ``problem`` is a :class:`ContactProblem` (a clear
    error instead of an ``AttributeError`` deep in a distributor)."""
    if not isinstance(problem, ContactProblem):
        raise InvalidProblemError(
            f"{distributor_name}.distribute() takes a qpforce.ContactProblem (points, CoM, "
            f"force, ...), got {type(problem).__name__}: {problem!r:.80}")


DISTRIBUTOR_MEMBERS = ("name", "needs_torque_map", "distribute", "admissible_zmp_region")
"""What the balance controller reads of a distributor (:class:`Distributor`)."""


def require_distributor(distributor, what: str) -> None:
    """A ``ConfigError`` naming the members of :class:`Distributor` that
    ``distributor`` lacks (``what`` says where it came from); subclassing
    :class:`DistributorBase` gives all but ``distribute``."""
    missing = [m for m in DISTRIBUTOR_MEMBERS if not hasattr(distributor, m)]
    if not missing and callable(distributor.distribute):
        return
    lacks = ", ".join(missing) if missing else "a callable distribute"
    raise ConfigError(f"{what} is no distributor: {distributor!r:.80} lacks {lacks} "
                             f"(a distributor has {', '.join(DISTRIBUTOR_MEMBERS)}: subclass "
                             f"qpforce.solvers.DistributorBase and define "
                             f"distribute(problem) -> Distribution)")


ZMP_TRUNCATIONS = ("paper", "fit")
"""What a distributor is given (its ``zmp_truncation``): ``paper``, the wrench the ZMP's
truncation leaves (footnote 2: the desired ZMP projected onto the support, F_z and the moment
about the CoM kept, F_xy through that ZMP); ``fit``, the wrench the GAF asks, which a QP
then fits within its constraints, trading moment against force by its ``moment_scale_m``."""


def zmp_truncation_of(distributor) -> str:
    """The distributor's ``zmp_truncation`` (:data:`ZMP_TRUNCATIONS`); "paper" for one
    without it; a ``ConfigError`` for any other value."""
    value = getattr(distributor, "zmp_truncation", "paper")
    if not isinstance(value, str) or value not in ZMP_TRUNCATIONS:
        raise ConfigError(f"distributor {getattr(distributor, 'name', distributor)!r} has "
                          f"zmp_truncation {value!r}; it must be one of "
                          f"{', '.join(ZMP_TRUNCATIONS)}")
    return value


class Distributor(Protocol):
    """``distribute(problem) -> Distribution``, a ``name``, and two declared options:

    - ``needs_torque_map``: the controller fills ``problem.torque_terms`` (the torque layer's
      affine map and limits), e.g. for a QP with torque limits;
    - ``admissible_zmp_region(points, support)``: the part of the (shrunk) support polygon
      where the distributor's answer is admissible; the desired ZMP is truncated to it.

    Optional: ``zmp_truncation`` (:data:`ZMP_TRUNCATIONS`; "paper" if absent), whether the
    controller gives the distributor the truncated wrench or the one the GAF asks.
    """

    name: str
    needs_torque_map: bool

    def distribute(self, problem: ContactProblem) -> Distribution: ...

    def admissible_zmp_region(self, points_in_world: np.ndarray,
                              support: SupportPolygon) -> SupportPolygon: ...


class DistributorBase:
    """Defaults of the optional members: no torque map, the whole support admissible."""

    name = "distributor"
    needs_torque_map = False
    zmp_truncation = "paper"

    def admissible_zmp_region(self, points_in_world: np.ndarray,
                              support: SupportPolygon) -> SupportPolygon:
        return support

    def distribute(self, problem: ContactProblem) -> Distribution:
        raise NotImplementedError
