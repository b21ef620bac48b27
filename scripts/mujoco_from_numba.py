"""MuJoCo's C API called from a numba-compiled function, against its Python bindings.

The bindings' ``MjModel._address`` / ``MjData._address`` are the C structs' addresses and the
wheel ships ``libmujoco``: a ctypes function pointer to ``mj_step`` can be called in numba's
nopython mode, so a compiled plant side (the step, the state and the contact sensing in one
call, docs/performance.md "What bounds it now") needs no extension module. Prints the median
per-step time of 3000 steps of the standing squat, three ways, three rounds each.

    python scripts/mujoco_from_numba.py
"""

from __future__ import annotations

import ctypes
import glob
import os
import time

import mujoco
import numba
import numpy as np

from qpforce import robots
from qpforce.scenarios import make_scenario
from qpforce.sim.plant import MujocoPlant


@numba.njit(cache=False)
def _steps(step, model_address: int, data_address: int, n: int) -> None:
    for _ in range(n):
        step(model_address, data_address)


def main(n: int = 3000) -> None:
    robot = robots.load("model1")
    q, v = make_scenario("squat").initial_state(robot)
    plant = MujocoPlant(robot)
    model, data = plant.model, plant.data
    library = sorted(glob.glob(os.path.join(os.path.dirname(mujoco.__file__), "libmujoco.so*")))
    if not library:
        raise SystemExit("no libmujoco.so beside the mujoco package")
    c_step = ctypes.CDLL(library[0]).mj_step
    c_step.argtypes, c_step.restype = [ctypes.c_void_p, ctypes.c_void_p], None
    pointer = ctypes.CFUNCTYPE(None, ctypes.c_void_p, ctypes.c_void_p)(
        ctypes.cast(c_step, ctypes.c_void_p).value)
    _steps(pointer, model._address, data._address, 1)  # compile

    def bindings() -> None:
        for _ in range(n):
            mujoco.mj_step(model, data)

    def through_ctypes() -> None:
        for _ in range(n):
            c_step(model._address, data._address)

    def compiled() -> None:
        _steps(pointer, model._address, data._address, n)

    times: dict[str, list[float]] = {"bindings": [], "ctypes": [], "numba": []}
    for _ in range(3):
        for name, run in (("bindings", bindings), ("ctypes", through_ctypes),
                          ("numba", compiled)):
            plant.reset(q, v)
            start = time.perf_counter()
            run()
            times[name].append((time.perf_counter() - start) / n * 1e6)
    print("per mj_step [us], median of 3 rounds of", n, "steps: "
          + ", ".join(f"{k} {np.median(t):.2f}" for k, t in times.items()))


if __name__ == "__main__":
    main()
