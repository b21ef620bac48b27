"""Runs that time nothing, spread over processes."""

from __future__ import annotations


def map_in_processes(function, cases: list, jobs: int, bar) -> list:
    """``function`` over ``cases`` in order, in ``jobs`` processes (1: here), advancing
    ``bar`` as each finishes; the runs are deterministic, so the result is the same."""
    if jobs == 1:
        out = []
        for case in cases:
            out.append(function(case))
            bar.update(1)
        return out
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor

    out = []
    with ProcessPoolExecutor(max_workers=jobs, mp_context=mp.get_context("spawn")) as pool:
        for value in pool.map(function, cases):  # in order, as each completes
            out.append(value)
            bar.update(1)
    return out
