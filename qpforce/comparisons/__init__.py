"""Comparison harness: every scenario x every distributor, side by side.

>>> from qpforce import comparisons
>>> grid = comparisons.Grid(("squat",), ("pinv", "qp-pyramid/daqp"))
>>> results = comparisons.run(grid, "runs/compare")          # doctest: +SKIP
>>> comparisons.report(results)                               # doctest: +SKIP
"""

from __future__ import annotations

from .grid import Cell, Grid
from .report import report
from .runner import Results, run, run_cell
from .schema import SCHEMA, TIMING_COLUMNS
from .table import read_table, write_table

__all__ = ["SCHEMA", "TIMING_COLUMNS", "Cell", "Grid", "Results", "read_table", "report",
           "run", "run_cell", "write_table"]
