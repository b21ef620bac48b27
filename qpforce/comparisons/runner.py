"""Running a grid: each cell in its own serial run, its result written atomically as it
finishes; a rerun skips finished cells; a cell that raises is recorded and the sweep goes on.

Engines: ``local`` (in this process when ``jobs == 1``, the fair-timing default; a process
pool otherwise) and ``ray`` (``pip install 'qpforce[ray]'``; a local instance is started if
none is connected).
"""

from __future__ import annotations

import json
import os
import platform
import socket
import sys
import tempfile
import time
import traceback
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from .. import plugins
from ..checks import check_count
from ..errors import ConfigError
from ..jsonvalues import json_text, jsonable
from ..paths import atomic_write_text, check_output_path
from ..scenarios.base import Scenario
from ..sim.progress import progress_bar
from .grid import Cell, Grid
from .parallel import process_pool

RESULT_FILE = "result.json"



def processor_name() -> str:
    """The CPU's model name: ``platform.processor()`` where it says one (macOS, Windows),
    else Linux's ``/proc/cpuinfo`` "model name", else "?"."""
    name = platform.processor()
    if name and name not in ("x86_64", "aarch64", "arm64", "i386"):
        return name
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as cpuinfo:
            for line in cpuinfo:
                key, _, value = line.partition(":")
                if key.strip() in ("model name", "Model") and value.strip():
                    return value.strip()
    except OSError:
        pass
    return name or "?"

def _versions() -> dict:
    import mujoco
    import pinocchio

    from .. import __version__

    return {"qpforce_version": __version__, "numpy_version": np.__version__,
            "mujoco_version": mujoco.__version__, "pinocchio_version": pinocchio.__version__,
            "python_version": platform.python_version(),
            "machine": f"{platform.machine()} / {processor_name()} / "
                       f"{os.cpu_count()} cpus",
            "hostname": socket.gethostname()}


class _SeededScenario(Scenario):
    """A scenario whose initial velocities are perturbed by a seed; everything else is the
    inner scenario's. The perturbation is the seed's alone: every call of
    :meth:`initial_state` gives the same state (a controller that reads it before the run,
    TSID's, and the run start from one perturbation)."""

    def __init__(self, inner: Scenario, seed: int):
        self.inner = inner
        self.seed = seed
        self.name, self.config = inner.name, inner.config
        self.default_duration_s = inner.default_duration_s
        self.default_robot = inner.default_robot
        self.camera_azimuth_deg = inner.camera_azimuth_deg
        self.steps = getattr(inner, "steps", True)  # the fall rule is the inner scenario's

    def initial_state(self, robot):
        q, v = self.inner.initial_state(robot)
        rng = np.random.default_rng(self.seed)
        v = v.copy()
        v[:3] += rng.normal(scale=0.02, size=3)
        v[6:] += rng.normal(scale=0.05, size=len(v) - 6)
        return q, v

    def use_conditions(self, conditions):
        self.inner.use_conditions(conditions)

    def reference(self, time_s):
        return self.inner.reference(time_s)

    def controller_config(self, base):
        return self.inner.controller_config(base)

    def make_controller(self, robot, distributor, config):
        return self.inner.make_controller(robot, distributor, config)

    def scene_editor(self):
        return self.inner.scene_editor()

    def pushes(self):
        return self.inner.pushes()

    def describe(self):
        return self.inner.describe()


def simulate_cell(cell: Cell, progress: bool = False):
    """The closed-loop log of one cell (qpforce controller, or the TSID baseline)."""
    from .. import robots, solvers
    from ..control.balance import ControllerConfig
    from ..control.gains import gains_for
    from ..scenarios import make_scenario
    from ..sim.loop import simulate

    robot = robots.load(cell.robot)
    scenario = make_scenario(cell.scenario, **dict(cell.settings))
    mass_scale = 1.0
    if cell.seed:
        scenario = _SeededScenario(scenario, cell.seed)
        mass_scale = float(np.random.default_rng(10_000 + cell.seed).uniform(0.97, 1.03))
    config = ControllerConfig(gains=gains_for(robot, cell.gains))
    if cell.mu is not None:
        config = replace(config, mu=cell.mu)
    pushes = [cell.push] if cell.push is not None else []
    if cell.distributor == "tsid":
        from .tsid_baseline import simulate_tsid

        if cell.conditions != "realistic":
            raise ConfigError(f"the TSID baseline runs on the realistic plant only, not "
                              f"{cell.conditions!r}")
        return simulate_tsid(robot, scenario, cell.duration_s, pushes, mass_scale, cell.mu)
    distributor = solvers.make(cell.distributor, **dict(cell.distributor_options))
    return simulate(robot, scenario, distributor, cell.duration_s,
                    base_config=config, pushes=pushes, plant_mass_scale=mass_scale, mu=cell.mu,
                    progress=progress, conditions=cell.conditions)


def _given(cell: Cell) -> dict:
    """The cell's scenario settings and distributor options as the table's JSON text (empty:
    none)."""
    return {name: json.dumps(dict(getattr(cell, name))) if getattr(cell, name) else ""
            for name in ("settings", "distributor_options")}


def row_from_metrics(cell: Cell, metrics: dict) -> dict:
    """Flatten metrics.json into a results-table row."""
    push = "" if cell.push is None else (
        f"{cell.push.start_s}:{','.join(str(f) for f in cell.push.force_N)}:"
        f"{cell.push.duration_s}")
    swing = metrics.get("swing_rms_m") or {}
    return {
        "scenario": cell.scenario, "distributor": cell.distributor, "seed": cell.seed,
        "mu": metrics.get("mu"), "push": push, "gains": cell.gains, "robot": cell.robot,
        "conditions": cell.conditions, **_given(cell),
        "duration_s": metrics["duration_s"], "fell": metrics["fell"],
        "fall_cause": metrics.get("fall_cause"),
        "com_rms_x_m": metrics["com_rms_m"]["x"], "com_rms_y_m": metrics["com_rms_m"]["y"],
        "com_rms_z_m": metrics["com_rms_m"]["z"], "torso_rms_rad": metrics["torso_rms_rad"],
        "zmp_rms_m": metrics["zmp_rms_m"], "swing_rms_x_m": swing.get("x"),
        "swing_rms_y_m": swing.get("y"), "swing_rms_z_m": swing.get("z"),
        "friction_violations": metrics["friction_violations"],
        "min_normal_force_N": metrics["min_normal_force_N"],
        "foot_slip_m": metrics["foot_slip_m"], "steps": metrics.get("steps"),
        "leg_crossing_m": metrics.get("leg_crossing_m"),
        "solver_failures": metrics["solver_failures"],
        "fallbacks": metrics["fallbacks"],
        "solve_median_us": metrics["solve_time_us"]["median"],
        "solve_p99_us": metrics["solve_time_us"]["p99"],
        "tick_median_us": metrics["tick_time_us"]["median"],
        "tick_p99_us": metrics["tick_time_us"]["p99"],
        "real_time_factor": metrics["real_time_factor"], "wall_time_s": metrics["wall_time_s"],
    }


def run_cell(cell: Cell, out_dir: str, parallel_jobs: int = 1, engine: str = "local",
             progress: bool = False, key: str | None = None) -> dict:
    """Run one cell and write ``cells/<key>/`` (metrics.json, log.npz, result.json last);
    ``progress``: the cell's own progress bar over simulated time; ``key``: the cell's key
    as the main process computed it (a worker may not know a plugin's source the key
    names; None: ``cell.key``)."""
    from ..analysis.metrics import compute_metrics

    key = cell.key if key is None else key
    cell_dir = Path(out_dir) / "cells" / key
    cell_dir.mkdir(parents=True, exist_ok=True)
    base = {"key": key, "parallel_jobs": parallel_jobs, "engine": engine, **_versions()}
    try:
        log = simulate_cell(cell, progress)
        metrics = compute_metrics(log)
        metrics["cell"] = cell.config()
        atomic_write_text(cell_dir / "metrics.json", json_text(metrics))
        fd, tmp = tempfile.mkstemp(dir=cell_dir, suffix=".npz")
        os.close(fd)
        log.save_npz(tmp)
        os.chmod(tmp, 0o644)
        os.replace(tmp, cell_dir / "log.npz")
        row = {**base, "status": "ok", "error": "", **row_from_metrics(cell, metrics)}
    except Exception as exc:  # noqa: BLE001 - a failing cell is recorded, the sweep goes on
        row = {**base, "status": "error", "error": f"{type(exc).__name__}: {exc}",
               "traceback": traceback.format_exc(), "scenario": cell.scenario,
               "distributor": cell.distributor, "seed": cell.seed, "mu": cell.mu,
               "gains": cell.gains, "robot": cell.robot, "conditions": cell.conditions,
               **_given(cell)}
    row = jsonable(row)  # as result.json holds it, whether run now or loaded on a resume
    atomic_write_text(cell_dir / RESULT_FILE, json_text(row))
    return row


def load_result(out_dir: Path, cell: Cell) -> dict | None:
    """The row ``cells/<key>/result.json`` holds for ``cell``; None (the cell is run again)
    unless it is a row :func:`run_cell` writes: a JSON object of this cell's key whose status
    is ok or error (a file edited or overwritten by hand, ``[]`` or another cell's row, would
    be tabled as this cell's or stop the table with an ``AttributeError``)."""
    path = Path(out_dir) / "cells" / cell.key / RESULT_FILE
    if not path.is_file():
        return None
    try:
        row = json.loads(path.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError):
        return None  # cannot happen with atomic writes; rerun the cell if it does
    if not isinstance(row, dict) or row.get("key") != cell.key \
            or row.get("status") not in ("ok", "error"):
        return None
    return row


@dataclass
class Results:
    """Rows of a finished grid, in grid order, and where they live."""

    rows: list[dict]
    out_dir: Path
    ran: int
    skipped: int

    def table_path(self) -> Path:
        return self.out_dir / "results.csv"


def _check_tsid_installed(cells: list[Cell]) -> None:
    """A ConfigError before any cell runs when cells to run are the TSID baseline's and tsid
    is not installed (each would be recorded as an error, after the others had run)."""
    from .tsid_baseline import tsid_available

    n = sum(cell.distributor == "tsid" for cell in cells)
    if n and not tsid_available():
        raise ConfigError(f"{n} cell{'s' if n > 1 else ''} to run {'are' if n > 1 else 'is'} "
                          f"the TSID baseline's, and tsid is not installed here: install it "
                          f"(bash scripts/install_tsid.sh) or drop tsid from the "
                          f"distributors")


def run(grid: Grid, out_dir: str | Path, jobs: int = 1, engine: str = "local",
        progress: bool = True, rerun_errors: bool = False) -> Results:
    """Run every unfinished cell of ``grid`` and write the results table."""
    from .table import write_table

    if not isinstance(grid, Grid):
        raise ConfigError(f"run takes a comparisons.Grid (e.g. Grid(('squat',), ('pinv',))), "
                          f"got {type(grid).__name__}: {grid!r:.80}")
    check_output_path(out_dir, "out_dir", "comparison", "runs/compare", directory=True)
    check_count("jobs", jobs)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    cells = grid.cells()
    keys = [c.key for c in cells]
    if len(set(keys)) != len(keys):
        raise ConfigError("the grid has duplicate cells")
    todo = []
    for cell in cells:
        row = load_result(out, cell)
        if row is None or (rerun_errors and row.get("status") == "error"):
            todo.append(cell)
    skipped = len(cells) - len(todo)
    if engine not in ("local", "ray"):
        raise ConfigError(f"unknown engine {engine!r}; use 'local' or 'ray'")
    _check_tsid_installed(todo)
    if progress:
        print(f"qpforce compare: {len(cells)} cells, {skipped} already done, {len(todo)} to run "
              f"({engine}, {jobs} job{'s' if jobs > 1 else ''})", file=sys.stderr, flush=True)
    start = time.perf_counter()
    bar = progress_bar(len(todo), "cells", "cells", enabled=progress)

    def report(cell: Cell, row: dict) -> None:
        bar.update(1)
        if progress:
            state = row["status"] if row["status"] == "ok" else f"ERROR {row['error']}"
            if row["status"] == "ok" and row.get("fell"):  # ran to its end, and fell
                cause = row.get("fall_cause")
                state += ", fell" + (f" ({cause})" if cause else "")
            varied = f" {_given(cell)['settings']}" if grid.variants else ""
            bar.write(f"  {cell.scenario}/{cell.distributor} seed {cell.seed}{varied}: {state} "
                      f"({time.perf_counter() - start:.0f} s)", file=sys.stderr)

    with bar:
        _run_cells(todo, out, jobs, engine, progress, report)
    rows = [load_result(out, c) for c in cells]
    results = Results([r for r in rows if r is not None], out, len(todo), skipped)
    write_table(results.rows, results.table_path())
    return results


def _run_cells(todo: list[Cell], out: Path, jobs: int, engine: str, progress: bool,
               report) -> None:
    """Every cell of ``todo``: Ray, serially (each cell with its own progress bar) or in
    ``jobs`` processes; ``report(cell, row)`` as each finishes."""
    if engine == "ray":
        _run_ray(todo, out, jobs, report)
    elif jobs == 1:
        for cell in todo:
            report(cell, run_cell(cell, str(out), 1, "local", progress))
    else:
        from concurrent.futures import as_completed

        with process_pool(jobs, "the cells that finished are kept: run the same sweep again "
                                "to run the others (with fewer jobs if memory ran out)",
                          todo) as pool:
            futures = {pool.submit(run_cell, c, str(out), jobs, "local", key=c.key): c
                       for c in todo}
            for fut in as_completed(futures):
                report(futures[fut], fut.result())


def _run_ray(todo: list[Cell], out: Path, jobs: int, report) -> None:
    try:
        import ray
    except ImportError:
        raise ConfigError("the ray engine needs Ray: pip install 'qpforce[ray]'") from None
    started = False
    if not ray.is_initialized():
        ray.init(num_cpus=jobs, include_dashboard=False, log_to_driver=False,
                 ignore_reinit_error=True)
        started = True
    try:
        remote = ray.remote(_run_cell_in_worker)
        setup = ray.put(plugins.worker_setup())  # a Ray worker imports qpforce afresh too
        plugins.refuse_unavailable_in_workers(
            todo, lambda: ray.get(ray.remote(_unavailable_in_worker).remote(setup)), jobs)
        pending = {remote.remote(setup, c, str(out), jobs, c.key): c for c in todo}
        while pending:
            ready, _ = ray.wait(list(pending), num_returns=1)
            for ref in ready:
                report(pending.pop(ref), ray.get(ref))
    finally:
        if started:
            ray.shutdown()


def _unavailable_in_worker(setup: tuple[tuple[str, ...], bool, bytes]
                           ) -> dict[tuple[str, str], str]:
    """A Ray worker's :func:`qpforce.plugins.unavailable_entries` after the main process's
    setup."""
    plugins.init_worker(*setup)
    return plugins.unavailable_entries()


def _run_cell_in_worker(setup: tuple[tuple[str, ...], bool, bytes], cell: Cell, out_dir: str,
                        jobs: int, key: str) -> dict:
    """:func:`run_cell` in a Ray worker, after the main process's plugins and registrations
    (:func:`qpforce.plugins.init_worker`; a worker that ran a task of this setup before
    skips it)."""
    plugins.init_worker(*setup)
    return run_cell(cell, out_dir, jobs, "ray", key=key)
