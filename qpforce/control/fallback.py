"""What the controller does when a distribution fails: never NaN, always counted.

A failed or non-finite distribution is replaced by the last good forces of the same support
set for at most ``fallback_ticks`` ticks, then by the closed form on the truncated ZMP
(eqs. 10-11; the minimum-norm wrench forces on non-flat contact sets), which is finite for
any contact set with F_z > 0, clipped to each contact's cone and normal-force bound.
"""

from __future__ import annotations

import numpy as np

from ..errors import QPForceError
from ..solvers.formulation import clip_to_constraints, reference_forces
from ..solvers.kernels import all_finite
from ..solvers.problem import ContactProblem, Distribution, DistributionStatus

USABLE = (DistributionStatus.OPTIMAL, DistributionStatus.RELAXED, DistributionStatus.INACCURATE)


class FailureFallback:
    """Counts failures and fallbacks and supplies the replacement forces (stateful)."""

    def __init__(self, mu: float, min_point_normal_force_N: float, fallback_ticks: int):
        self.mu = mu
        self.min_point_normal_force_N = min_point_normal_force_N
        self.fallback_ticks = fallback_ticks
        self.solver_failures = 0
        self.fallbacks = 0
        self._last_good: tuple[tuple[str, ...], np.ndarray] | None = None
        self._ticks_since_good = 0

    @staticmethod
    def usable(result: Distribution) -> bool:
        """A result the controller may apply: OPTIMAL, RELAXED (valid forces for a wrench the
        constraints do not allow in full) or INACCURATE, and finite."""
        return result.status in USABLE and all_finite(result.forces_in_world)

    def remember(self, groups: tuple[str, ...], forces_in_world: np.ndarray) -> None:
        """The last good forces of ``groups`` (alpha, 3) [N, world]."""
        self._last_good = (groups, forces_in_world)
        self._ticks_since_good = 0

    def replace(self, groups: tuple[str, ...], problem: ContactProblem) -> Distribution:
        """A failed distribution of ``problem`` on ``groups``: counted, and its replacement."""
        self.solver_failures += 1
        self.fallbacks += 1
        self._ticks_since_good += 1
        if (self._last_good is not None and self._last_good[0] == groups
                and self._ticks_since_good <= self.fallback_ticks):
            return Distribution(self._last_good[1].copy(), DistributionStatus.FALLBACK)
        try:
            forces = reference_forces(problem)
        except (QPForceError, np.linalg.LinAlgError):  # e.g. an SVD of a diverged state
            forces = np.full((problem.n_points, 3), np.nan)
        if not np.all(np.isfinite(forces)):
            n = problem.n_points
            forces = np.tile(problem.force_in_world / n, (n, 1))
        forces = clip_to_constraints(forces, self.mu, self.min_point_normal_force_N,
                                     problem.contact_frames)
        return Distribution(forces, DistributionStatus.FALLBACK)
