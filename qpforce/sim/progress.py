"""Progress of long runs on stderr, with the elapsed and the remaining time (tqdm)."""

from __future__ import annotations

import sys

from tqdm import tqdm


def bar_on_screen() -> bool:
    """Whether a progress bar is drawn on stderr now (its line not yet ended): a message
    printed then starts on a line of its own."""
    return any(not getattr(bar, "disable", True) for bar in list(getattr(tqdm, "_instances", ())))


def progress_bar(total: int, description: str, unit: str, enabled: bool = True,
                 leave: bool = True, unit_scale: float = 1.0) -> tqdm:
    """A bar over ``total`` steps (ticks, runs, cells) on stderr, shown in ``unit`` with each
    step worth ``unit_scale`` of it (ticks as simulated seconds: ``unit_scale=dt``); silent if
    not ``enabled``. Use ``bar.update(steps)`` and ``bar.close()`` (or ``with``)."""
    return tqdm(total=total, desc=description, unit=unit, unit_scale=unit_scale,
                file=sys.stderr, disable=not enabled, leave=leave, mininterval=0.5,
                dynamic_ncols=True,
                bar_format="{desc}: {percentage:3.0f}%|{bar:20}| {n:.4g}/{total:.4g} {unit} "
                           "[{elapsed} elapsed, {remaining} left]")
