"""The controller interface: what the simulation loop reads from a controller.

:class:`~qpforce.control.balance.BalanceController`, the walking layer
(:class:`~qpforce.control.swc.SymmetricWalkingController`) and the TSID baseline
(:mod:`qpforce.comparisons.tsid_baseline`) implement it.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Protocol

import numpy as np

if TYPE_CHECKING:
    from .balance import BalanceReference, ControlOutput
    from .floating import FloatingTerms
    from .kinematics import Kinematics
    from .state import RobotState


class Controller(Protocol):
    """``compute(state, reference) -> torques`` (n_joints,) [N m], and what it computed.

    Attributes:
        name: what a run is labelled by (the distributor's name, or ``tsid``).
        kin: the controller's kinematics, updated by ``compute`` at the measured state.
        output: the last tick's :class:`~qpforce.control.balance.ControlOutput` (None
            before the first).
        reference: the reference the last tick used (an upper layer's, e.g. with SWC's swing
            target), None before the first.
        floating: the floating points' terms of the last tick that had some, else None.
        com_stiffness_N_per_m: (3,) the CoM PD's stiffness (the energy budget's potential).
    """

    name: str
    kin: Kinematics
    output: ControlOutput | None
    reference: BalanceReference | None
    floating: FloatingTerms | None
    com_stiffness_N_per_m: np.ndarray

    def compute(self, state: RobotState, reference: BalanceReference) -> np.ndarray: ...

    def counters(self) -> dict[str, int]:
        """Counted events: ``solver_failures``, ``fallbacks``, ``nonfinite_torques``,
        ``torque_saturations``, and for walking ``steps``."""
        ...
