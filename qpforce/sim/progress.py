"""Progress of long runs on stderr, with the elapsed and the remaining time: a tqdm bar on a
terminal, plain lines (:class:`PlainProgress`) when stderr is a pipe or a file."""

from __future__ import annotations

import sys
import time
from typing import TextIO

from tqdm import tqdm

PLAIN_EVERY_FRACTION = 0.1
"""A plain progress line each time another tenth of the total is done."""
PLAIN_EVERY_S = 10.0
"""... and on an update at least this long [s] of wall time after the last line."""


def bar_on_screen() -> bool:
    """Whether a progress bar is drawn on stderr now (its line not yet ended): a message
    printed then starts on a line of its own. Plain progress lines end their line: never."""
    return any(not getattr(bar, "disable", True) for bar in list(getattr(tqdm, "_instances", ())))


def is_terminal(stream: TextIO) -> bool:
    """Whether ``stream`` is a terminal (not a pipe, a file, a captured stream, or closed)."""
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError, OSError):
        return False


class PlainProgress:
    """Progress as whole lines, for a stream that is not a terminal (``qpforce run squat
    2>log.txt``, CI): tqdm's redraws with carriage returns would pile up there. A line
    ``DESC: 40% 0.4/1 UNIT [00:03 elapsed, 00:04 left]`` each time another
    :data:`PLAIN_EVERY_FRACTION` of the total is done, or on an update
    :data:`PLAIN_EVERY_S` seconds after the last line; the last one on :meth:`close` if
    ``leave`` and not yet shown. The members of tqdm's that qpforce uses: :meth:`update`,
    :meth:`write`, :meth:`close`, ``with`` and ``disable``."""

    def __init__(self, total: int, description: str, unit: str, file: TextIO,
                 disable: bool = False, leave: bool = True, unit_scale: float = 1.0):
        self.total, self.description, self.unit = total, description, unit
        self.file, self.disable, self.leave, self.unit_scale = file, disable, leave, unit_scale
        self.n = 0
        self._start = self._last_line = time.perf_counter()
        self._shown_n = 0
        self._shown_tenths = 0

    def update(self, steps: int = 1) -> None:
        """``steps`` more of the ``total`` done; a line if another tenth is, or if
        :data:`PLAIN_EVERY_S` has passed since the last line."""
        self.n += steps
        if self.disable:
            return
        tenths = int(self._fraction() / PLAIN_EVERY_FRACTION + 1e-9)
        if tenths > self._shown_tenths or time.perf_counter() - self._last_line >= PLAIN_EVERY_S:
            self._shown_tenths = max(tenths, self._shown_tenths)
            self._line()

    def write(self, text: str, file: TextIO | None = None) -> None:
        """``text`` on a line of its own (as ``tqdm.write``)."""
        print(text, file=self.file if file is None else file, flush=True)

    def close(self) -> None:
        """The last line, if ``leave`` and the count changed since the last one shown."""
        if not self.disable and self.leave and self.n != self._shown_n:
            self._line()
        self.disable = True  # closed: nothing more

    def __enter__(self) -> PlainProgress:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def _fraction(self) -> float:
        return min(self.n / self.total, 1.0) if self.total else 1.0

    def _line(self) -> None:
        now = time.perf_counter()
        elapsed = now - self._start
        fraction = self._fraction()
        remaining = tqdm.format_interval(elapsed * (1 - fraction) / fraction) if fraction \
            else "?"
        self.write(f"{self.description}: {100 * fraction:3.0f}% {self.n * self.unit_scale:.4g}/"
                   f"{self.total * self.unit_scale:.4g} {self.unit} "
                   f"[{tqdm.format_interval(elapsed)} elapsed, {remaining} left]")
        self._last_line, self._shown_n = now, self.n


def progress_bar(total: int, description: str, unit: str, enabled: bool = True,
                 leave: bool = True, unit_scale: float = 1.0) -> tqdm | PlainProgress:
    """A bar over ``total`` steps (ticks, runs, cells) on stderr, shown in ``unit`` with each
    step worth ``unit_scale`` of it (ticks as simulated seconds: ``unit_scale=dt``); silent if
    not ``enabled``. A tqdm bar on a terminal; plain lines (:class:`PlainProgress`) when
    stderr is not one. Use ``bar.update(steps)`` and ``bar.close()`` (or ``with``)."""
    if enabled and not is_terminal(sys.stderr):
        return PlainProgress(total, description, unit, sys.stderr, leave=leave,
                             unit_scale=unit_scale)
    return tqdm(total=total, desc=description, unit=unit, unit_scale=unit_scale,
                file=sys.stderr, disable=not enabled, leave=leave, mininterval=0.5,
                dynamic_ncols=True,
                bar_format="{desc}: {percentage:3.0f}%|{bar:20}| {n:.4g}/{total:.4g} {unit} "
                           "[{elapsed} elapsed, {remaining} left]")
