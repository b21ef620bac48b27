"""Runs that time nothing, spread over processes."""

from __future__ import annotations

import sys
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from .. import plugins
from ..errors import ConfigError, WorkerError


@contextmanager
def process_pool(jobs: int, after_death: str, work: object = ()) -> Iterator:
    """A pool of ``jobs`` spawned processes (``concurrent.futures.ProcessPoolExecutor``); a
    :class:`~qpforce.errors.WorkerError` when one of them dies before its work is done (a
    signal, the out-of-memory killer) instead of ``BrokenProcessPool``'s traceback:
    ``after_death`` says what was kept and how to go on. Each process starts with this one's
    plugins and registrations (:func:`qpforce.plugins.worker_setup`); a registration that
    ``work`` (the cells or cases to send) names and the workers cannot have is a
    ``ConfigError`` before any of it is sent
    (:func:`qpforce.plugins.refuse_unavailable_in_workers`)."""
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor
    from concurrent.futures.process import BrokenProcessPool

    main = sys.modules.get("__main__")
    main_file = getattr(main, "__file__", None)  # spawn runs it again unless a module's
    if getattr(getattr(main, "__spec__", None), "name", None) is None \
            and main_file is not None and not Path(main_file).is_file():  # e.g. "<stdin>"
        raise ConfigError(f"a parallel run (jobs={jobs}) cannot start its worker processes "
                          f"from a main script read from {main_file}: a spawned process runs "
                          f"the main script again from its file; save the script to a file "
                          f"and run that, or run with jobs=1")
    setup = plugins.worker_setup()
    try:
        with ProcessPoolExecutor(max_workers=jobs, mp_context=mp.get_context("spawn"),
                                 initializer=plugins.init_worker, initargs=setup) as pool:
            plugins.refuse_unavailable_in_workers(
                work, lambda: pool.submit(plugins.unavailable_entries).result(), jobs)
            yield pool
    except BrokenProcessPool:
        raise WorkerError(f"a worker process (one of {jobs}) died before its run finished, "
                          f"killed by a signal (the out-of-memory killer's, if memory ran "
                          f"out) or failing to start (a plugin that does not import in a "
                          f"fresh process); {after_death}") from None


def map_in_processes(function, cases: list, jobs: int, bar) -> list:
    """``function`` over ``cases`` in order, in ``jobs`` processes (1: here), advancing
    ``bar`` as each finishes; the runs are deterministic, so the result is the same."""
    if jobs == 1:
        out = []
        for case in cases:
            out.append(function(case))
            bar.update(1)
        return out
    out = []
    with process_pool(jobs, "nothing was written: run it again, with fewer jobs if memory "
                            "ran out", cases) as pool:
        for value in pool.map(function, cases):  # in order, as each completes
            out.append(value)
            bar.update(1)
    return out
