"""The passivity budget, the paper's central claim, evaluated on a simulation log.

With the feet fixed and f_u = 0 the commanded contact forces do no work and cancel gravity's,
so the kinetic energy obeys dK/dt = -q'^T D q' + v_push . f_push. With the CoM PD on,
V = K + 1/2 e^T K_P e obeys the same budget less the K_D term (which only helps). Hence

    V(t) - V(0) <= int v_push . f_push dt - int q'^T D q' dt   (+ contact and integration slack).
"""

from __future__ import annotations

import numpy as np

from ..sim.loop import SimulationLog
from .metrics import require_log, require_ticks


def energy_budget(log: SimulationLog) -> dict[str, np.ndarray]:
    """Time series [J]: storage V - V(0), supplied push work, dissipated damping work and the
    budget's slack = supplied - dissipated - (V - V(0)) (>= 0 up to the tolerance)."""
    require_log(log, "energy_budget")
    require_ticks(log, "energy_budget")
    dt = log.dt_s
    storage = log["kinetic_energy_J"] + log["com_potential_J"]
    # the state logged at tick k is the one before step k: integrate powers of ticks < k
    supplied = np.concatenate([[0.0], np.cumsum(log["push_power_W"])[:-1]]) * dt
    dissipated = np.concatenate([[0.0], np.cumsum(log["damping_power_W"])[:-1]]) * dt
    change = storage - storage[0]
    return {"t": log["t"], "storage_change_J": change, "push_work_J": supplied,
            "damping_work_J": dissipated, "slack_J": supplied - dissipated - change}
