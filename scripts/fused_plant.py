"""The plant's side of a tick as one compiled call against MuJoCo's C API, against the plant's
own calls through the bindings, in the closed loop of the squat (pinv).

    python scripts/fused_plant.py [TICKS]

The compiled call writes the controls, steps (``mj_step``), computes the contact wrenches
(``mj_rnePostConstraint``), senses the feet (the plant's kernel) and reads the next state
(pinocchio's convention), all from numba through ctypes pointers to ``libmujoco`` and the C
structs' addresses; ``ncon`` is read where MuJoCo keeps it, right after ``d.timer`` (checked
against the bindings at start). The two paths alternate in blocks of 50 ticks within one run,
so the host's phases fall on both alike; the trajectory is the same bit for bit (a run of each
path alone is compared at the end). Prints the medians per tick of the plant's side (state,
step, sensing) of each path. docs/performance.md ("What bounds it now") quotes it.
"""

from __future__ import annotations

import ctypes
import glob
import os
import sys
import time

import mujoco
import numba
import numpy as np

from qpforce.comparisons.bench import squat_under_control
from qpforce.control.state import RobotState
from qpforce.sim.kernels import free_flyer_state_into, sense_feet_into

BLOCK = 50


def _c_function(name: str):
    library = sorted(glob.glob(os.path.join(os.path.dirname(mujoco.__file__), "libmujoco.so*")))
    if not library:
        raise SystemExit("no libmujoco.so beside the mujoco package")
    address = ctypes.cast(getattr(ctypes.CDLL(library[0]), name), ctypes.c_void_p).value
    return ctypes.CFUNCTYPE(None, ctypes.c_void_p, ctypes.c_void_p)(address)


@numba.njit(cache=False)
def _plant_tick(step, rne, model, data, tau, ctrl_index, ctrl, ncon_view, geoms, geom_body,
                body_bits, is_ground, is_foot, cfrc, group_bodies, foot_bodies, subtree_com,
                root_body, forces, zmp, qpos, qvel, q, v):
    for i in range(ctrl.shape[0]):
        ctrl[i] = tau[ctrl_index[i]]
    step(model, data)
    rne(model, data)
    code, fz = sense_feet_into(geoms, ncon_view[0], geom_body, body_bits, is_ground, is_foot,
                               cfrc, group_bodies, foot_bodies, subtree_com, root_body, forces,
                               zmp)
    free_flyer_state_into(qpos, qvel, q, v)
    return code


def run(ticks: int, mode: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(per-tick plant-side time [us], per-tick path (True: compiled), final qpos)."""
    _, scenario, controller, plant = squat_under_control("model1", 0)
    if not plant._unit_gears or plant.ground is not None:
        raise SystemExit("the prototype covers unit gears on MuJoCo's contact only")
    d = plant.data
    timer = d.timer.duration
    ncon_address = timer.__array_interface__["data"][0] + timer.shape[0] * timer.strides[0]
    ncon_view = np.ndarray((1,), dtype=np.int32,
                           buffer=(ctypes.c_char * 4).from_address(ncon_address))
    forces, zmp = np.zeros((len(plant.groups), 3)), np.empty(2)
    plant.measure_contacts(forces, zmp)  # the persistent view of the contact list
    if ncon_view[0] != d.ncon or d.ncon < 2:
        raise SystemExit("ncon is not where this MuJoCo keeps it: the prototype does not apply")
    geoms = plant._contact_geoms()[0]
    step, rne = _c_function("mj_step"), _c_function("mj_rnePostConstraint")
    static = (plant._geom_body, plant._body_bits, plant._is_ground_geom, plant._is_foot_geom,
              plant._cfrc, plant._group_bodies, plant._foot_bodies, plant._subtree_com,
              plant._root_body)
    model_address, data_address = plant.model._address, d._address
    times, compiled = np.zeros(ticks), np.zeros(ticks, dtype=bool)
    clock = time.perf_counter_ns
    fresh = None  # the compiled path's next state, when the last tick took it
    for k in range(ticks):
        fused = mode == "compiled" or (mode == "alternate" and (k // BLOCK) % 2 == 1)
        t0 = clock()
        state = plant.state() if fresh is None else fresh
        t1 = clock()
        tau = controller.compute(state, scenario.reference(k * plant.dt))
        t2 = clock()
        if fused:
            q, v = np.empty(plant._nq), np.empty(plant._nv)
            code = _plant_tick(step, rne, model_address, data_address, tau, plant._ctrl_index,
                               plant._ctrl, ncon_view, geoms, *static, forces, zmp,
                               plant._qpos, plant._qvel, q, v)
            plant._steps += 1
            plant._read_contact_code(code, (plant._steps, d.ncon, d.time))
            fresh = RobotState(q, v, float(d.time), dict(plant._flags))
        else:
            plant.step(tau)
            plant.measure_contacts(forces, zmp)
            fresh = None
        times[k] = (t1 - t0 + clock() - t2) / 1e3
        compiled[k] = fused
    return times, compiled, d.qpos.copy()


def main(ticks: int = 6000) -> None:
    run(200, "compiled")  # compile
    skip = 500
    for _ in range(2):
        times, compiled, _ = run(ticks, "alternate")
        kept = np.arange(ticks) >= skip
        print(f"plant side per tick [us], median over blocks of {BLOCK} ticks alternating: "
              f"bindings {np.median(times[kept & ~compiled]):.1f}, "
              f"compiled call {np.median(times[kept & compiled]):.1f}")
    alone = [run(3000, mode)[2] for mode in ("bindings", "compiled", "alternate")]
    print("final state the same bit for bit (bindings / compiled / alternating):",
          all(np.array_equal(alone[0], other) for other in alone[1:]))


if __name__ == "__main__":
    main(*(int(a) for a in sys.argv[1:2]))
