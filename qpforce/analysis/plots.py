"""Figures written by ``qpforce run``: a Fig. 7-like panel set and the energy budget."""

from __future__ import annotations

import os
from dataclasses import replace
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..errors import ConfigError
from ..sim.loop import SimulationLog  # noqa: E402
from .energy import energy_budget  # noqa: E402
from .metrics import require_log, require_ticks  # noqa: E402

FLAT_TOLERANCE = 1e-6
"""A panel whose every curve stays within this of zero is labelled as identically zero
(e.g. the lateral axis of a sagittal run) instead of drawn as noise."""
LINE_STYLES = ("-", "--", "-.", ":")


def until_fall(log: SimulationLog, after_s: float = 0.1) -> SimulationLog:
    """The log cut ``after_s`` after its fall (a run goes on 0.5 s after a fall, where a
    diverging plant's values reach thousands of m/s and would swamp the panels)."""
    if not log.fell or log.fall_time_s is None:
        return log
    keep = int(np.searchsorted(log["t"], log.fall_time_s + after_s, side="right"))
    return replace(log, series={k: v[:keep] for k, v in log.series.items()})


def legend(ax, ncol: int = 3) -> None:
    """A legend above the panel, outside the data."""
    if ax.get_legend_handles_labels()[0]:
        ax.legend(loc="lower left", bbox_to_anchor=(0.0, 1.0), ncol=ncol, fontsize=7,
                  frameon=False, borderaxespad=0.2, handlelength=1.8)


def mark_if_flat(ax, *curves: np.ndarray) -> bool:
    """Write "identically 0" over a panel whose curves are all zero; True if it did."""
    values = [np.asarray(c) for c in curves]
    if all(np.all(np.abs(v[np.isfinite(v)]) <= FLAT_TOLERANCE) for v in values):
        ax.text(0.5, 0.5, "identically 0 in this run", transform=ax.transAxes,
                ha="center", va="center", color="gray")
        ax.set_yticks([])
        return True
    return False


def distinguishable(index: int) -> dict:
    """Line style of the ``index``-th overlaid run: dashes and widths differ, so that
    coinciding curves stay visible."""
    return {"ls": LINE_STYLES[index % len(LINE_STYLES)], "lw": max(2.2 - 0.5 * index, 0.8)}


def _push_markers(ax, log: SimulationLog) -> None:
    """The pushes as red bands, a fall as a dotted vertical line. Only the pushes that start
    within the log's time span are drawn, each cut at the log's end: a scenario's later
    pushes would stretch a short run's time axis to theirs."""
    t = log["t"]
    first, last = (float(t[0]), float(t[-1])) if len(t) else (0.0, -1.0)
    for p in log.pushes:
        if first <= p.start_s <= last:
            ax.axvspan(p.start_s, min(p.start_s + p.duration_s, last), color="tab:red",
                       alpha=0.15, lw=0)
    if log.fell and log.fall_time_s is not None:
        ax.axvline(log.fall_time_s, color="k", lw=0.8, ls=":")


def _save(fig, path: str | Path) -> Path:
    """Write ``fig`` to ``path`` and close it; a ``ConfigError`` for a folder that does not
    exist or a file type matplotlib does not write (the figure closed either way)."""
    try:
        if not isinstance(path, (str, os.PathLike)):
            raise ConfigError(f"a figure's path must be a file path (str or os.PathLike) such "
                              f"as 'figure.png', got {path!r:.60}")
        path = Path(path)
        kinds = fig.canvas.get_supported_filetypes()
        if path.suffix.lstrip(".").lower() not in kinds:
            raise ConfigError(f"a figure is written as one of {', '.join(sorted(kinds))} "
                              f"(its file's suffix), got {str(path)!r}")
        if not path.parent.is_dir():
            raise ConfigError(f"the figure's folder {str(path.parent)!r} does not exist; "
                              f"create it or give another path")
        fig.savefig(path, dpi=110)
    finally:
        plt.close(fig)
    return path


def _finish(fig, log: SimulationLog, path: str | Path, title: str | None = None) -> Path:
    """Title (scenario / distributor / robot, FELL if it fell), layout, save, close."""
    conditions = "" if log.conditions == "realistic" else f" / {log.conditions} conditions"
    fell = f"  (FELL at {log.fall_time_s:.2f} s)" if log.fell and log.fall_time_s is not None \
        else ""
    fig.suptitle(title or f"{log.scenario} / {log.distributor} / {log.robot}{conditions}"
                 + fell)
    fig.tight_layout()
    return _save(fig, path)


def _min_span(ax, span: float = 0.01) -> None:
    """Keep a readable y range when a signal is flat (e.g. y = 1e-17 in a symmetric run)."""
    lo, hi = ax.get_ylim()
    if hi - lo < span:
        mid = 0.5 * (lo + hi)
        ax.set_ylim(mid - span / 2, mid + span / 2)


def squat_figure(log: SimulationLog, path: str | Path, title: str | None = None) -> Path:
    """CoM x, y, z with references; ZMP x, y desired and measured; torso and base attitude."""
    require_log(log, "squat_figure")
    require_ticks(log, "squat_figure")  # not an empty figure
    log = until_fall(log)
    t = log["t"]
    fig, axes = plt.subplots(3, 2, figsize=(11, 8.5), sharex=True)
    labels = ["x", "y", "z"]
    for i, ax in enumerate(axes[:, 0]):
        ax.set_ylabel(f"CoM {labels[i]} [m]")
        _push_markers(ax, log)
        if mark_if_flat(ax, log["com"][:, i], log["com_ref"][:, i]):
            continue
        ax.plot(t, log["com"][:, i], label=f"$c_{labels[i]}$ measured")
        ax.plot(t, log["com_ref"][:, i], "--", label=f"$c_{labels[i]}$ reference")
        _min_span(ax)
        legend(ax)
    for i, ax in enumerate(axes[:2, 1]):
        ax.set_ylabel(f"ZMP {labels[i]} [m]")
        _push_markers(ax, log)
        if mark_if_flat(ax, log["zmp_measured"][:, i], log["zmp_desired"][:, i]):
            continue
        ax.plot(t, log["zmp_measured"][:, i], lw=0.8, label="measured")
        ax.plot(t, log["zmp_desired"][:, i], "--", lw=1.0, label="desired (truncated)")
        ax.plot(t, log["com"][:, i], ":", lw=0.8, color="gray", label=f"$c_{labels[i]}$")
        _min_span(ax)
        legend(ax)
    ax = axes[2, 1]
    for i, name in enumerate(["roll", "pitch", "yaw"]):
        line, = ax.plot(t, log["torso_rpy"][:, i], label=f"torso {name}")
        ax.plot(t, log["torso_ref_rpy"][:, i], "--", color=line.get_color(), lw=0.8,
                label=f"torso {name} reference")
    ax.plot(t, log["base_rpy"][:, 1], ":", color="k", label="base pitch")
    ax.set_ylabel("attitude [rad]")
    legend(ax, ncol=3)
    for ax in axes[-1]:
        ax.set_xlabel("time [s]")
    return _finish(fig, log, path, title)


def reach_figure(log: SimulationLog, path: str | Path) -> Path:
    """Fig. 10-like: swing-foot position with its references, CoM x/y with references,
    vertical contact force per foot."""
    require_log(log, "reach_figure")
    require_ticks(log, "reach_figure")  # not an empty figure
    log = until_fall(log)
    t = log["t"]
    fig, axes = plt.subplots(3, 2, figsize=(11, 8.5), sharex=True)
    labels = "xyz"
    groups = log.groups
    moving = [i for i in range(len(groups)) if np.isfinite(log["floating_reference"][:, i]).any()]
    for i, ax in enumerate(axes[:, 0]):
        for gi in moving:
            ax.plot(t, log["floating_position"][:, gi, i], label=f"{groups[gi]} {labels[i]}")
            ax.plot(t, log["floating_reference"][:, gi, i], "--", label="reference")
        ax.set_ylabel(f"swing foot {labels[i]} [m]")
        legend(ax)
        _min_span(ax)
    for i, ax in enumerate(axes[:2, 1]):
        ax.plot(t, log["com"][:, i], label=f"$c_{labels[i]}$ measured")
        ax.plot(t, log["com_ref"][:, i], "--", label=f"$c_{labels[i]}$ reference")
        ax.plot(t, log["zmp_measured"][:, i], lw=0.6, alpha=0.6, label="ZMP measured")
        ax.set_ylabel(f"CoM {labels[i]} [m]")
        legend(ax)
        _min_span(ax)
    ax = axes[2, 1]
    for gi, g in enumerate(groups):
        ax.plot(t, log["forces_measured"][:, gi, 2], label=f"{g} f_z measured")
        ax.plot(t, log["forces_commanded"][:, gi, 2], "--", lw=0.8, label=f"{g} commanded")
    ax.set_ylabel("normal force [N]")
    legend(ax, ncol=2)
    for ax in axes[-1]:
        ax.set_xlabel("time [s]")
    return _finish(fig, log, path)


def walk_figure(log: SimulationLog, path: str | Path) -> Path:
    """Fig. 11(c)/12-like: CoM velocities with the pushes marked, torso and base attitude,
    the path on the ground with the stance feet."""
    require_log(log, "walk_figure")
    require_ticks(log, "walk_figure")  # not an empty figure
    log = until_fall(log)
    t = log["t"]
    fig, axes = plt.subplots(2, 2, figsize=(11, 7))
    ax = axes[0, 0]
    ax.plot(t, log["com_velocity"][:, 0], label="$\\dot x_C$")
    ax.plot(t, log["com_velocity"][:, 1], label="$\\dot y_C$")
    if np.any(log["com_velocity_ref"][:, 0]):
        ax.plot(t, log["com_velocity_ref"][:, 0], "k--", lw=0.8, label="speed reference")
    ax.set_ylabel("CoM velocity [m/s]")
    legend(ax)
    ax = axes[1, 0]
    for i, name in enumerate(("roll", "pitch", "yaw")):
        ax.plot(t, log["torso_rpy"][:, i], label=f"torso {name}")
    ax.plot(t, log["base_rpy"][:, 2], "k:", label="base yaw (heading)")
    ax.set_ylabel("attitude [rad]")
    ax.set_xlabel("time [s]")
    legend(ax, ncol=4)
    for a in axes[:, 0]:
        _push_markers(a, log)
    ax = axes[0, 1]
    ax.plot(log["com"][:, 0], log["com"][:, 1], label="CoM")
    for gi, g in enumerate(log.groups):
        down = log["foot_contact"][:, gi]
        ax.plot(log["foot_position"][down, gi, 0], log["foot_position"][down, gi, 1], ".",
                ms=1.5, label=f"{g} in contact")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.axis("equal")
    legend(ax)
    ax = axes[1, 1]
    ax.plot(t, log["com"][:, 2], label="$z_C$")
    ax.plot(t, log["com_ref"][:, 2], "--", label="$z_C$ reference")
    ax.set_ylabel("CoM height [m]")
    ax.set_xlabel("time [s]")
    legend(ax)
    return _finish(fig, log, path)


def scenario_figure(log: SimulationLog, path: str | Path) -> Path:
    """The figure that fits the scenario: walking (steps counted) Fig. 11/12-like,
    Fig. 10-like with floating points, else Fig. 7."""
    require_log(log, "scenario_figure")
    require_ticks(log, "scenario_figure")  # not an empty figure
    if "steps" in log.counters:
        return walk_figure(log, path)
    if np.isfinite(log["floating_reference"]).any():
        return reach_figure(log, path)
    return squat_figure(log, path)


def energy_figure(log: SimulationLog, path: str | Path) -> Path:
    """Passivity budget: storage change vs push work minus damping work."""
    require_log(log, "energy_figure")
    b = energy_budget(log)
    fig, ax = plt.subplots(figsize=(8, 4))
    ax.plot(b["t"], b["storage_change_J"], label="V(t) - V(0)")
    ax.plot(b["t"], b["push_work_J"] - b["damping_work_J"],
            label=r"$\int v\cdot f_{push} - \int \dot q^T D \dot q$")
    ax.plot(b["t"], b["push_work_J"], ":", label="push work")
    _push_markers(ax, log)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("energy [J]")
    ax.set_title("passivity budget: storage stays below supplied minus dissipated")
    ax.legend()
    fig.tight_layout()
    return _save(fig, path)
