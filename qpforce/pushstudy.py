"""Push-robustness study: the largest push survived against its direction.

For each distributor and each of ``n_directions`` horizontal directions, bisect the force
magnitude of a push on the pelvis (duration ``push_duration_s``, at ``push_time_s``) between
0 and ``max_force_N``: a run survives when the robot has not fallen by the end. Writes a table,
a JSON file and a polar figure. ``settings`` are the scenario's (e.g. ``speed_mps=0.5,
pushes=None`` for walking at 0.5 m/s without the scenario's own pushes). Bisection assumes
that survival is monotonic in the magnitude; in walking it also depends on the gait phase at
the push, so a walking study's figure is an estimate at that push time.
"""

from __future__ import annotations

import json
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import robots, solvers
from .controller import ControllerConfig
from .gains import GAIN_PRESETS
from .plant import Push
from .scenarios import make_scenario
from .simulation import simulate


@dataclass(frozen=True)
class PushStudy:
    scenario: str = "squat"
    distributors: tuple[str, ...] = ("pinv",)
    n_directions: int = 8
    max_force_N: float = 1500.0
    push_time_s: float = 3.0
    push_duration_s: float = 0.1
    settle_s: float = 3.0
    resolution_N: float = 25.0
    gains: str = "paper"
    robot: str = "model1"
    settings: tuple[tuple[str, object], ...] = ()


def survives(study: PushStudy, distributor: str, force: np.ndarray) -> bool:
    push = Push(study.push_time_s, (float(force[0]), float(force[1]), 0.0),
                study.push_duration_s)
    log = simulate(robots.load(study.robot), make_scenario(study.scenario, **dict(study.settings)),
                   solvers.make(distributor), study.push_time_s + study.settle_s,
                   ControllerConfig(gains=GAIN_PRESETS[study.gains]), [push])
    return not log.fell


def largest_push(study: PushStudy, distributor: str, direction_rad: float) -> float:
    """Bisection on the magnitude [N] (to ``resolution_N``)."""
    unit = np.array([np.cos(direction_rad), np.sin(direction_rad)])
    lo, hi = 0.0, study.max_force_N
    if survives(study, distributor, hi * unit):
        return hi
    while hi - lo > study.resolution_N:
        mid = 0.5 * (lo + hi)
        if survives(study, distributor, mid * unit):
            lo = mid
        else:
            hi = mid
    return lo


def run_push_study(study: PushStudy, out_dir: str | Path, progress: bool = True) -> dict:
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    angles = 2 * np.pi * np.arange(study.n_directions) / study.n_directions
    result = {"study": study.__dict__ | {"distributors": list(study.distributors)},
              "directions_deg": [float(np.degrees(a)) for a in angles], "largest_push_N": {}}
    for name in study.distributors:
        values = []
        for a in angles:
            values.append(largest_push(study, name, float(a)))
            if progress:
                print(f"  {name}: {np.degrees(a):5.1f} deg -> {values[-1]:.0f} N",
                      file=sys.stderr, flush=True)
        result["largest_push_N"][name] = values
    (out / "push_study.json").write_text(json.dumps(result, indent=2))
    polar_figure(result, out / "push_study.png")
    return result


def polar_figure(result: dict, path: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig = plt.figure(figsize=(5.5, 5.5))
    ax = fig.add_subplot(projection="polar")
    angles = np.radians(result["directions_deg"] + result["directions_deg"][:1])
    for name, values in result["largest_push_N"].items():
        ax.plot(angles, values + values[:1], marker="o", label=name)
    s = result["study"]
    ax.set_title(f"largest {s['push_duration_s']} s push survived [N]\n{s['scenario']}, "
                 f"{s['gains']} gains (0 deg = +x, forward)", fontsize=9)
    ax.legend(loc="lower left", fontsize=8, bbox_to_anchor=(-0.1, -0.12))
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def format_table(result: dict) -> str:
    dirs = result["directions_deg"]
    lines = [f"{'distributor':<20}" + "".join(f"{d:>8.0f}" for d in dirs) + "   (deg; N)"]
    for name, values in result["largest_push_N"].items():
        lines.append(f"{name:<20}" + "".join(f"{v:>8.0f}" for v in values))
    return "\n".join(lines)
