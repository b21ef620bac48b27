"""Push-robustness study: the largest push survived against its direction.

For each distributor and each of ``n_directions`` horizontal directions, bisect the force
magnitude of a push on the pelvis (duration ``push_duration_s``, at ``push_time_s``) between
0 and ``max_force_N``: a run survives when the robot has not fallen by the end (``criterion``
``uncrossed``: and its feet never stood crossed). Writes a table,
a JSON file and a polar figure. ``settings`` are the scenario's (e.g. ``speed_mps=0.5,
pushes=None`` for walking at 0.5 m/s without the scenario's own pushes). Bisection assumes
that survival is monotonic in the magnitude; in walking it also depends on the gait phase at
the push, so a walking study's figure is an estimate at that push time.
"""

from __future__ import annotations

import sys
import warnings
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import NamedTuple

import numpy as np

from .. import robots, solvers
from ..analysis.falls import fall_signs, format_fall_signs, summarize_fall_signs
from ..checks import (
    check_count,
    check_distributors,
    check_pairs,
    check_sequence,
    is_real,
    refuse_repeats,
)
from ..control.balance import ControllerConfig, check_distributor_point_bound
from ..control.gains import gain_preset, gains_for
from ..control.settings import known_fields
from ..errors import ConfigError, UnknownNameError
from ..jsonvalues import json_text
from ..paths import atomic_write_text
from ..robots import RobotModel
from ..scenarios import make_scenario
from ..sim.conditions import PlantConditions, make_conditions, refuse_friction_beyond_contact
from ..sim.conditions import available as available_conditions
from ..sim.loop import SimulationLog, simulate
from ..sim.plant import Push
from ..sim.progress import progress_bar
from ..sim.variations import PlantVariation, check_model_scale
from .parallel import map_in_processes

SURVIVAL_CRITERIA: dict[str, str] = {
    "upright": "no fall by the end of the run",
    "uncrossed": "no fall by the end, and the feet never stood crossed (leg_crossing_m 0: "
                 "no step through the other leg, which the plant allows and a robot's legs "
                 "do not)",
}
"""What counts as surviving a push, by name (:attr:`PushStudy.criterion`)."""


def judge(criterion: str, upright: bool, leg_crossing_m: float | None) -> bool:
    """A run's outcome under ``criterion`` (:data:`SURVIVAL_CRITERIA`); a crossing of None (no
    two feet to judge) counts as never crossed."""
    if criterion not in SURVIVAL_CRITERIA:
        raise UnknownNameError(f"unknown survival criterion {criterion!r}; available: "
                               f"{', '.join(SURVIVAL_CRITERIA)}")
    if criterion == "uncrossed":
        return bool(upright) and (leg_crossing_m is None or leg_crossing_m <= 0.0)
    return bool(upright)


SHORT_SETTLE_S = 1.0
"""A window after the push shorter than this [s] may end before a fall shows (a squat's
300 N fall takes 0.44 s, a walk's a second or more): :func:`run_push_study` warns."""


@known_fields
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
    forces_N: tuple[float, ...] = ()
    push_times_s: tuple[float, ...] = ()
    jobs: int = 1
    conditions: str | PlantConditions = "realistic"  # a name, or conditions of one's own
    distributor_options: tuple[tuple[str, object], ...] = ()  # given to every distributor
    plant: tuple[tuple[str, object], ...] = ()  # PlantVariation settings: a plant off the model
    plant_mass_scale: float = 1.0  # every body mass of the simulated plant only
    criterion: str = "upright"  # what counts as surviving: SURVIVAL_CRITERIA
    mu: float | None = None  # ground friction, plant and controller (None: the model's)

    def __post_init__(self) -> None:
        from ..sim.conditions import make_conditions

        make_conditions(self.conditions)  # a typed error for an unknown name
        judge(self.criterion, True, None)  # a typed error for an unknown criterion, at once
        for name in ("n_directions", "jobs"):
            check_count(name, getattr(self, name))
        for name in ("push_duration_s", "settle_s", "plant_mass_scale"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float, np.number)):
                raise ConfigError(f"{name} must be a number, got {value!r}")
        for name in ("max_force_N", "resolution_N"):
            value = getattr(self, name)
            if not (is_real(value) and np.isfinite(value) and value > 0):
                raise ConfigError(f"{name} must be a finite number > 0 [N], got {value!r}")
        if not self.forces_N and self.resolution_N >= self.max_force_N:
            raise ConfigError(f"resolution_N ({self.resolution_N:g} N) must be below "
                              f"max_force_N ({self.max_force_N:g} N): the bisection on "
                              f"[0, max_force_N] would stop before its first run and report "
                              f"0 N; give e.g. resolution_N={self.max_force_N / 60:g}")
        if not (is_real(self.push_time_s) and np.isfinite(self.push_time_s)
                and self.push_time_s >= 0):
            raise ConfigError(f"push_time_s must be a finite number >= 0 [s], got "
                              f"{self.push_time_s!r}")
        if not (np.isfinite(self.push_duration_s) and self.push_duration_s > 0):
            raise ConfigError(f"push_duration_s must be a finite number > 0 [s], got "
                              f"{self.push_duration_s!r}")
        if not (np.isfinite(self.settle_s) and self.settle_s > 0):
            raise ConfigError(f"settle_s must be a finite number > 0 [s], got {self.settle_s!r}")
        for name, example in (("forces_N", "(500.0, 1000.0)"), ("push_times_s", "(3.0, 3.25)")):
            value = getattr(self, name)
            if isinstance(value, (tuple, list)) and not value:
                continue  # () : not a survival grid, or the grid at push_time_s
            check_sequence(name, value, "numbers", example, is_real)
            refuse_repeats(name, tuple(value))
        if any(not (np.isfinite(f) and f > 0) for f in self.forces_N):
            raise ConfigError(f"forces_N must be finite and > 0 [N], got {self.forces_N}")
        if any(not (np.isfinite(t) and t >= 0) for t in self.push_times_s):
            raise ConfigError(f"push_times_s must be finite and >= 0 [s], got "
                              f"{self.push_times_s}")
        if self.push_times_s and not self.forces_N:
            raise ConfigError("push_times_s is for the survival grid: give forces_N too "
                              "(bisection uses push_time_s)")
        check_model_scale("plant_mass_scale", self.plant_mass_scale)
        if self.mu is not None and not (is_real(self.mu) and np.isfinite(self.mu)
                                        and self.mu > 0):
            raise ConfigError(f"mu must be a finite number > 0, the ground's friction "
                              f"coefficient for the plant and the controller (None: the "
                              f"model's), got {self.mu!r}")
        for name, example in (("settings", "(('speed_mps', 0.5), ('pushes', None))"),
                              ("distributor_options", "(('faces', 8),)"),
                              ("plant", "(('slope_deg', 5.0),)")):
            check_pairs(name, getattr(self, name), example)
        if "duration_s" in dict(self.settings):
            raise ConfigError("a push study's runs last from the start to the push time plus "
                              "settle_s: set duration_s does not apply; give --settle S "
                              "(PushStudy(settle_s=S)) for the time after the push")
        self.variation()  # a typed error for a bad plant setting, before the runs
        # and for the names and settings the runs would meet first
        robots.get_spec(self.robot)
        gain_preset(self.gains)
        scenario = make_scenario(self.scenario, **dict(self.settings))
        robot = robots.load(self.robot)
        scenario.initial_state(robot)  # a robot it cannot stand (no hands)
        refuse_friction_beyond_contact((self.mu,), self.conditions, "mu",
                                       scene=scenario.scene_editor() is not None)
        options = dict(self.distributor_options)
        check_distributors("distributors", self.distributors, options)
        for name in self.distributors:  # a normal-force bound no foot of the robot carries
            check_distributor_point_bound(robot, solvers.make(name, **options))

    def own_pushes_in_runs(self) -> list[Push]:
        """The scenario's own pushes (its settings') that land within a second before the
        study's earliest push or during a run after it: each run then takes them besides the
        study's push (e.g. the speed walk's -1500 N at 4 s; ``--set pushes=none`` removes
        them). A walk's starting push, long before, is not one of them."""
        start, end = min(self._times()) - 1.0, max(self._times()) + self.settle_s
        scenario = make_scenario(self.scenario, **dict(self.settings))
        starting = scenario.starting_pushes()
        return [p for p in scenario.pushes() if p not in starting
                and p.start_s + p.duration_s > start and p.start_s < end]

    def starting_pushes_before(self) -> list[Push]:
        """The scenario's starting pushes (a walk's first) that end within a second before
        the study's earliest push, or after it: the study pushes a gait still forming."""
        earliest = min(self._times())
        scenario = make_scenario(self.scenario, **dict(self.settings))
        return [p for p in scenario.starting_pushes()
                if p.start_s + p.duration_s > earliest - 1.0]

    def _times(self) -> tuple[float, ...]:
        return self.push_times_s if self.forces_N and self.push_times_s else (self.push_time_s,)

    def variation(self) -> PlantVariation | None:
        """The plant's variation from the model and flat ground (None: none)."""
        return PlantVariation.from_settings(dict(self.plant)) if self.plant else None

    def directions_rad(self) -> np.ndarray:
        return 2 * np.pi * np.arange(self.n_directions) / self.n_directions


class GridRun(NamedTuple):
    """One run of a survival grid: no fall by the end, how far the feet crossed from the push
    on [m] (None: not two feet), and the fall's signs
    (:meth:`~qpforce.analysis.falls.FallSigns.as_dict`, dated from the push)."""

    upright: bool
    leg_crossing_m: float | None
    fall_signs: dict | None = None


def _pushed_run(study: PushStudy, distributor: str, force: np.ndarray,
                push_time_s: float | None) -> tuple[SimulationLog, float, RobotModel]:
    """The simulated run with the push (``force`` (fx, fy) [N] on the pelvis) at
    ``push_time_s`` (default the study's), then ``settle_s``; (its log, the push's start [s],
    the robot)."""
    start = study.push_time_s if push_time_s is None else push_time_s
    push = Push(start, (float(force[0]), float(force[1]), 0.0), study.push_duration_s)
    robot = robots.load(study.robot)
    config = ControllerConfig(gains=gains_for(robot, study.gains))
    if study.mu is not None:
        config = replace(config, mu=study.mu)
    log = simulate(robot, make_scenario(study.scenario, **dict(study.settings)),
                   solvers.make(distributor, **dict(study.distributor_options)),
                   start + study.settle_s, base_config=config, pushes=[push],
                   conditions=study.conditions, variation=study.variation(),
                   plant_mass_scale=study.plant_mass_scale, mu=study.mu)
    return log, start, robot


def _crossing_after(log: SimulationLog, start_s: float) -> float | None:
    from ..analysis.metrics import leg_crossing

    crossing = leg_crossing(log, after_s=start_s)  # the push's, not the walk's start
    return None if crossing is None else crossing["leg_crossing_m"]


def run_once(study: PushStudy, distributor: str, force: np.ndarray,
             push_time_s: float | None = None) -> tuple[bool, float | None]:
    """One run: the push (``force`` (fx, fy) [N] on the pelvis) at ``push_time_s`` (default
    the study's), then ``settle_s``; (True if the robot has not fallen by the end, how far
    the feet crossed from the push on [m]: :func:`~qpforce.analysis.metrics.leg_crossing`,
    None without two feet)."""
    log, start, _ = _pushed_run(study, distributor, force, push_time_s)
    return not log.fell, _crossing_after(log, start)


def grid_run(study: PushStudy, distributor: str, force: np.ndarray,
             push_time_s: float | None = None) -> GridRun:
    """:func:`run_once` with the fall's signs dated from the push
    (:func:`~qpforce.analysis.falls.fall_signs`, the motors' limits those the plant
    enforces: none under conditions without torque limits)."""
    log, start, robot = _pushed_run(study, distributor, force, push_time_s)
    limits = robot.torque_limits_Nm if make_conditions(study.conditions).torque_limits \
        else None
    return GridRun(not log.fell, _crossing_after(log, start),
                   fall_signs(log, start, limits).as_dict())


def survives(study: PushStudy, distributor: str, force: np.ndarray,
             push_time_s: float | None = None) -> bool:
    """:func:`run_once` judged by the study's criterion (:func:`judge`)."""
    return judge(study.criterion, *run_once(study, distributor, force, push_time_s))


def _bisect_case(args: tuple) -> float:
    study, distributor, direction_rad = args
    return largest_push(study, distributor, direction_rad)


def _grid_case(args: tuple) -> GridRun:
    study, distributor, force, push_time_s = args
    return grid_run(study, distributor, np.asarray(force), push_time_s)


def survival_grid(study: PushStudy, distributor: str, progress: bool = True
                  ) -> tuple[list[list[float]], list[list[list[bool]]], list[list[list[bool]]],
                             list[list[list[float | None]]], list[list[list[dict | None]]]]:
    """(fraction of ``push_times_s`` survived [direction][force] and each run's outcome
    [direction][force][push time], both by the study's criterion; each run's upright outcome
    (no fall), its leg crossing [m] from the push on (None: not two feet) and its fall's signs
    (:class:`GridRun`), the same shape) of the grid mode."""
    times = study.push_times_s or (study.push_time_s,)
    cases = [(study, distributor, (f * np.cos(a), f * np.sin(a)), t)
             for a in study.directions_rad() for f in study.forces_N for t in times]
    with progress_bar(len(cases), f"{distributor}", "runs", enabled=progress) as bar:
        outcomes = map_in_processes(_grid_case, cases, study.jobs, bar)
    shape = (study.n_directions, len(study.forces_N), len(times))
    per = np.array([judge(study.criterion, o[0], o[1]) for o in outcomes],
                   dtype=float).reshape(shape)
    upright = np.array([bool(o[0]) for o in outcomes]).reshape(shape)
    crossing = np.array([o[1] for o in outcomes], dtype=object).reshape(shape)
    signs = np.empty(len(outcomes), dtype=object)
    signs[:] = [o.fall_signs for o in outcomes]
    rates = per.mean(axis=2)
    if progress:
        for a, row in zip(study.directions_rad(), rates, strict=True):
            cells = zip(study.forces_N, row, strict=True)
            print(f"  {distributor}: {np.degrees(a):5.1f} deg -> "
                  + ", ".join(f"{f:.0f} N {r:.0%}" for f, r in cells), file=sys.stderr, flush=True)
    return (rates.tolist(), per.astype(bool).tolist(), upright.tolist(), crossing.tolist(),
            signs.reshape(shape).tolist())


def _uncrossed_runs(result: dict, distributor: str) -> np.ndarray | None:
    """[direction][force][push time]: upright with the feet never crossed (:func:`judge`);
    None if no run has a crossing to judge (not two feet). A grid saved before the upright
    outcomes were kept apart judged every run upright: its ``survived`` stands in."""
    upright = np.asarray((result.get("upright") or result["survived"])[distributor], dtype=bool)
    crossing = np.asarray(result["leg_crossing_m"][distributor], dtype=object)
    if all(c is None for c in crossing.ravel()):
        return None
    judged = [judge("uncrossed", u, c) for u, c in zip(upright.ravel(), crossing.ravel(),
                                                        strict=True)]
    return np.array(judged, dtype=bool).reshape(upright.shape)


def uncrossed_fractions(result: dict, distributor: str) -> list[list[float]] | None:
    """Per [direction][force], the share of the push times survived with the feet never
    crossed (``leg_crossing_m`` 0); None without two feet."""
    runs = _uncrossed_runs(result, distributor)
    return None if runs is None else runs.mean(axis=2).tolist()


def survived_uncrossed(result: dict, distributor: str) -> float | None:
    """The share of a grid's runs survived with the feet never crossed; None without two
    feet."""
    runs = _uncrossed_runs(result, distributor)
    return None if runs is None else float(runs.mean())


def largest_push(study: PushStudy, distributor: str, direction_rad: float) -> float:
    """Bisection on the magnitude [N] (to ``resolution_N``); 0 with a warning when even the
    run without a push fails the criterion (nothing to bisect)."""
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
    if lo == 0.0 and not survives(study, distributor, 0.0 * unit):
        warnings.warn(f"{study.scenario} with {distributor} fails the {study.criterion!r} "
                      f"criterion without a push ({SURVIVAL_CRITERIA[study.criterion]}): its "
                      f"largest push, 0 N, measures the run, not the push", stacklevel=2)
    return lo


def _conditions_entries(conditions: str | PlantConditions) -> dict:
    """The study's conditions as its JSON gives them: the name (as a run's metrics do) and,
    for conditions the registry does not hold, their whole definition, which the name alone
    does not tell apart from a registered one's."""
    made = make_conditions(conditions)
    if made.name in available_conditions() and make_conditions(made.name) == made:
        return {"conditions": made.name}
    return {"conditions": made.name, "conditions_definition": asdict(made)}


def run_push_study(study: PushStudy, out_dir: str | Path, progress: bool = True) -> dict:
    own = study.own_pushes_in_runs()
    if own:
        warnings.warn(f"{study.scenario}'s own pushes land within the study's runs ("
                      + ", ".join(f"{p.start_s:g} s, {p.force_N[0]:g} / {p.force_N[1]:g} N"
                                  for p in own)
                      + "): every run takes them besides the study's push; give "
                      "--set pushes=none (settings pushes=None) to measure the study's push "
                      "alone", stacklevel=2)
    for p in study.starting_pushes_before():
        warnings.warn(f"{study.scenario}'s starting push ({p.start_s:g} s, {p.force_N[0]:g} N, "
                      f"which pushes=none keeps) ends less than a second before the study's "
                      f"push at {min(study._times()):g} s, or after it: the study pushes a "
                      f"gait still forming; push later (the walks' grids push at 4-5 s)",
                      stacklevel=2)
    if study.settle_s < SHORT_SETTLE_S:
        warnings.warn(f"settle_s {study.settle_s:g} s is short: each run is judged when the "
                      f"window after the push ends, and a fall shows 0.4 s to a few seconds "
                      f"after the push (a robot tipping over its toes, a walk's pelvis "
                      f"rolling over), so pushes the robot does not survive may count as "
                      f"survived; give at least {SHORT_SETTLE_S:g} s (the default 3 s, "
                      f"docs/logs.md \"Falls\")", stacklevel=2)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    angles = study.directions_rad()
    result = {"study": study.__dict__ | {"distributors": list(study.distributors)}
              | _conditions_entries(study.conditions),
              "directions_deg": [float(np.degrees(a)) for a in angles]}
    if study.forces_N:  # the survival grid
        for key in ("survival_fraction", "survived", "upright", "leg_crossing_m", "fall_signs",
                    "fall_signs_summary"):
            result[key] = {}
        for name in study.distributors:
            result["survival_fraction"][name], result["survived"][name], \
                result["upright"][name], result["leg_crossing_m"][name], \
                result["fall_signs"][name] = survival_grid(study, name, progress)
            result["fall_signs_summary"][name] = summarize_fall_signs(
                list(np.ravel(np.array(result["fall_signs"][name], dtype=object))),
                [not u for u in np.ravel(result["upright"][name])])
        atomic_write_text(out / "push_study.json", json_text(result))
        polar_figure(result, out / "push_study.png")
        return result
    result["largest_push_N"] = {}
    for name in study.distributors:  # one direction per process
        with progress_bar(len(angles), f"{name}", "directions", enabled=progress) as bar:
            values = map_in_processes(_bisect_case, [(study, name, float(a)) for a in angles],
                          study.jobs, bar)
        if progress:
            print(f"  {name}: " + ", ".join(f"{np.degrees(a):.0f} deg {v:.0f} N"
                                          for a, v in zip(angles, values, strict=True)),
                  file=sys.stderr, flush=True)
        result["largest_push_N"][name] = values
    atomic_write_text(out / "push_study.json", json_text(result))
    polar_figure(result, out / "push_study.png")
    return result


def polar_figure(result: dict, path: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig = plt.figure(figsize=(5.5, 5.5))
    ax = fig.add_subplot(projection="polar")
    angles = np.radians(result["directions_deg"] + result["directions_deg"][:1])
    s = result["study"]
    if "survival_fraction" in result:
        # colour = force, line style = distributor; the legend beside the plot
        colours = plt.cm.viridis(np.linspace(0.0, 0.85, len(s["forces_N"])))
        styles = ["-", "--", ":", "-."]
        for i, (name, rates) in enumerate(result["survival_fraction"].items()):
            for k, force in enumerate(s["forces_N"]):
                values = [row[k] for row in rates]
                ax.plot(angles, values + values[:1], marker="o", markersize=4,
                        color=colours[k], linestyle=styles[i % len(styles)],
                        label=f"{name}, {force:.0f} N")
        ax.set_ylim(0.0, 1.05)
        fig.set_size_inches(8.0, 5.5)
        ax.legend(loc="center left", fontsize=8, bbox_to_anchor=(1.1, 0.5))
        title = (f"fraction of {len(s['push_times_s']) or 1} push times survived\n"
                 f"({s['push_duration_s']} s pushes)")
    else:
        for name, values in result["largest_push_N"].items():
            ax.plot(angles, values + values[:1], marker="o", label=name)
        ax.legend(loc="lower left", fontsize=8, bbox_to_anchor=(-0.1, -0.12))
        title = f"largest {s['push_duration_s']} s push survived [N]"
    if s.get("criterion", "upright") != "upright":
        title += f"; survival: {s['criterion']}"
    ax.set_title(f"{title}\n{s['scenario']}, {s['gains']} gains, "
                 f"{s.get('conditions', 'realistic')} conditions{_friction_note(s)} "
                 f"(0 deg = +x, forward)",
                 fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _friction_note(study: dict) -> str:
    """The title's and the table's note of a study's own friction (``mu`` set), e.g.
    ", mu = 0.5"; empty for the model's."""
    mu = study.get("mu")
    return "" if mu is None else f", mu = {mu:g}"


def format_table(result: dict) -> str:
    dirs = result["directions_deg"]
    if "survival_fraction" in result:
        forces = result["study"]["forces_N"]
        survived = "survived" if result["study"].get("criterion", "upright") == "upright" \
            else "survived with the feet never crossed"
        lines = [f"{'distributor':<20}{'force':>7}" + "".join(f"{d:>6.0f}" for d in dirs)
                 + f"   (deg; fraction of push times {survived}{_friction_note(result['study'])})"]
        for name, rates in result["survival_fraction"].items():
            for k, force in enumerate(forces):
                lines.append(f"{name:<20}{force:>6.0f}N"
                             + "".join(f"{row[k]:>6.2f}" for row in rates))
            total = float(np.mean(rates))
            lines.append(f"{'':<20}{'all':>7}  {total:.2f} of "
                         f"{len(dirs) * len(forces) * (len(result['study']['push_times_s']) or 1)}"
                         " runs")
            criterion = result["study"].get("criterion", "upright")
            cells = uncrossed_fractions(result, name) \
                if "leg_crossing_m" in result and criterion != "uncrossed" else None
            if cells is not None:
                for k, force in enumerate(forces):
                    lines.append(f"{'  never crossed':<20}{force:>6.0f}N"
                                 + "".join(f"{row[k]:>6.2f}" for row in cells))
                lines.append(f"{'':<20}{'all':>7}  {survived_uncrossed(result, name):.2f} "
                             f"survived with the feet never crossed (leg_crossing_m 0)")
            signs = result.get("fall_signs_summary", {}).get(name)
            if signs and signs["fell"]["runs"]:
                lines.append(f"  {name}: the signs of a fall, first seen [s after the push]")
                lines += ["    " + line for line in format_fall_signs(signs).splitlines()]
        return "\n".join(lines)
    criterion = result["study"].get("criterion", "upright")
    lines = [f"{'distributor':<20}" + "".join(f"{d:>8.0f}" for d in dirs) + "   (deg; N"
             + ("" if criterion == "upright" else f"; survival: {criterion}")
             + _friction_note(result["study"]) + ")"]
    for name, values in result["largest_push_N"].items():
        lines.append(f"{name:<20}" + "".join(f"{v:>8.0f}" for v in values))
    return "\n".join(lines)
