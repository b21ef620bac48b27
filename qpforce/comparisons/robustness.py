"""``qpforce robustness``: survival and tracking per fault x level x distributor x scenario.

Every fault of :data:`FAULTS` is applied at increasing levels (harsher to the right) to the
squat, the reach, a 0.5 m/s walk and the table-lean, with each distributor; a cell holds when
the robot has not fallen by the end of the run. The harsher levels of a (fault, scenario,
distributor) chain stop at its first fall. Reported per cell: held, the CoM RMS (the largest
axis) against the same run without the fault, the walk's mean speed, and per chain the
largest level held with every milder one held too. Faults are the sensing and actuation
faults of :mod:`qpforce.sim.faults` (the controller told the latency), the plant's mass, and
the model and ground variations of :mod:`qpforce.sim.variations`.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .. import robots, solvers
from ..analysis.metrics import compute_metrics
from ..checks import check_count, check_distributors, check_pairs, check_sequence, is_real
from ..control.balance import ControllerConfig
from ..control.settings import known_fields
from ..errors import ConfigError
from ..jsonvalues import json_text
from ..paths import atomic_write_text
from ..scenarios import make_scenario
from ..sim.faults import Faults, latency_s
from ..sim.loop import simulate
from ..sim.progress import progress_bar
from ..sim.variations import PlantVariation
from .parallel import map_in_processes


@dataclass(frozen=True)
class FaultAxis:
    """One fault swept over levels: ``kind`` is ``fault`` (a :class:`Faults` field),
    ``variation`` (a :class:`PlantVariation` field) or ``mass`` (the plant's mass scale)."""

    name: str
    kind: str
    key: str
    levels: tuple
    unit: str
    description: str
    scenarios: tuple[str, ...] | None = None  # None: all; the ground ahead: the walk only

    def apply(self, level) -> dict:
        """simulate() keyword arguments for ``level``."""
        if self.kind == "fault":
            return {"faults": Faults(**{self.key: level})}
        if self.kind == "variation":
            return {"variation": PlantVariation(**{self.key: level})}
        return {"plant_mass_scale": float(level)}


FAULTS: dict[str, FaultAxis] = {f.name: f for f in (
    FaultAxis("latency", "fault", "latency_ticks", (2, 5, 8, 12), "ms",
              "measurement-to-torque latency (the controller told it)"),
    FaultAxis("encoder-noise", "fault", "joint_position_noise_rad", (0.0005, 0.001, 0.002, 0.005),
              "rad", "joint position noise (std)"),
    FaultAxis("attitude-noise", "fault", "base_attitude_noise_rad", (0.001, 0.002, 0.005, 0.01),
              "rad", "base attitude noise (std per axis)"),
    FaultAxis("gyro-noise", "fault", "base_angular_velocity_noise_radps", (0.01, 0.05, 0.1, 0.2),
              "rad/s", "base angular velocity noise (std per axis)"),
    FaultAxis("torque-noise", "fault", "torque_noise_Nm", (1.0, 3.0, 10.0, 30.0), "N m",
              "applied torque noise (std)"),
    FaultAxis("actuator-lag", "fault", "actuator_bandwidth_hz", (200.0, 100.0, 50.0, 20.0), "Hz",
              "first-order actuator bandwidth"),
    FaultAxis("contact-dropout", "fault", "contact_dropout_probability", (0.01, 0.05, 0.2, 0.5),
              "per tick", "a contact flag reads False"),
    FaultAxis("mass-heavy", "mass", "plant_mass_scale", (1.1, 1.2, 1.3, 1.5), "x",
              "plant heavier than the model"),
    FaultAxis("mass-light", "mass", "plant_mass_scale", (0.9, 0.8, 0.7, 0.6), "x",
              "plant lighter than the model"),
    FaultAxis("com-offset", "variation", "com_offset_m",
              ((0.01, 0, 0), (0.02, 0, 0), (0.05, 0, 0), (0.1, 0, 0)), "m",
              "the heaviest body's CoM shifted forward"),
    FaultAxis("inertia", "variation", "inertia_scale", (1.2, 1.5, 2.0, 3.0), "x",
              "every body's rotational inertia scaled"),
    FaultAxis("slope", "variation", "slope_deg", (2.0, 5.0, 10.0, 15.0), "deg",
              "floor tilted (uphill toward +x)"),
    FaultAxis("step-down", "variation", "step_height_m", (-0.01, -0.02, -0.03, -0.05), "m",
              "the floor drops at x = 0.5 m", ("walk",)),
    FaultAxis("step-up", "variation", "step_height_m", (0.01, 0.02, 0.03, 0.05), "m",
              "the floor rises at x = 0.5 m", ("walk",)),
    FaultAxis("friction-patch", "variation", "friction_patch_mu", (0.5, 0.3, 0.2, 0.1), "mu",
              "a strip of floor (x 0.3-1.3 m) with this friction", ("walk",)),
    FaultAxis("soft-ground", "variation", "ground_time_constant_s", (0.01, 0.02, 0.05, 0.1), "s",
              "the floor's contact time constant (MJCF: 0.004 s)"),
)}

SCENARIOS: dict[str, tuple[str, dict, float, str]] = {
    # name -> (scenario, settings, duration [s], robot)
    "squat": ("squat", {}, 10.0, "model1"),
    "reach": ("reach", {}, 15.0, "model1"),
    "walk": ("speed-walk", {"speed_mps": 0.5, "pushes": ()}, 10.0, "model1"),
    "table-lean": ("table-lean", {}, 10.0, "model2"),
}


@known_fields
@dataclass(frozen=True)
class RobustnessStudy:
    """What to sweep; ``duration_scale`` shortens every run (a quick look, not the table);
    ``settings`` (key, value) pairs override every swept scenario's settings (e.g.
    ``(("swc.torso", "world"),)`` for the walk)."""

    faults: tuple[str, ...] = tuple(FAULTS)
    scenarios: tuple[str, ...] = tuple(SCENARIOS)
    distributors: tuple[str, ...] = ("pinv", "qp-pyramid/daqp")
    duration_scale: float = 1.0
    jobs: int = 1
    settings: tuple[tuple[str, object], ...] = ()

    def __post_init__(self) -> None:
        for kind, names, known in (("fault", self.faults, FAULTS),
                                   ("scenario", self.scenarios, SCENARIOS)):
            check_sequence(f"the study's {kind}s", names, f"{kind} names",
                           f"({next(iter(known))!r},)", lambda name: isinstance(name, str))
            unknown = [n for n in names if n not in known]
            if unknown:
                raise ConfigError(f"unknown {kind} {unknown[0]!r}; {kind}s: {', '.join(known)}")
        check_distributors("the study's distributors", self.distributors)  # before hours of runs
        d = self.duration_scale
        if not (is_real(d) and np.isfinite(d) and 0 < d <= 1):
            raise ConfigError(f"duration_scale must be a number in (0, 1] (1: the full runs), "
                              f"got {d!r}")
        check_count("jobs", self.jobs)
        self._check_faults_apply()
        check_pairs("settings", self.settings, "(('swc.torso', 'world'),)")
        plants = {}
        for scenario in self.scenarios:  # a typed error for a bad setting, before the runs
            name, settings = scenario_settings(scenario, self.settings)
            robot = plants[scenario] = robots.load(SCENARIOS[scenario][3])
            # and for one the scenario's robot cannot stand with (a squat through the floor)
            make_scenario(name, **settings).initial_state(robot)
        self._check_durations(plants)

    def _check_durations(self, plants: dict) -> None:
        """A ``ConfigError`` when ``duration_scale`` makes a scenario's runs shorter than one
        time step of its robot's plant (``plants``: scenario -> robot), or not longer than the
        largest latency the study sweeps: such runs would be refused mid-study, the chains
        before them lost."""
        ticks = max(FAULTS["latency"].levels) if "latency" in self.faults else 0
        needs = {}  # scenario -> (the plant's step [s], the scale that gives its shortest run)
        for scenario, robot in plants.items():
            step = latency_s(Faults(latency_ticks=1), robot)
            needs[scenario] = (step, (ticks + 1) * step / SCENARIOS[scenario][2])
        scenario = max(needs, key=lambda s: needs[s][1])
        step, scale = needs[scenario]
        shortest = (ticks + 1) * step  # longer than the latency, and at least one step
        duration = SCENARIOS[scenario][2] * self.duration_scale
        if duration < shortest - 1e-12:
            need = f"longer than the {ticks * step:g} s latency the study sweeps" if ticks \
                else "at least one time step"
            raise ConfigError(
                f"duration_scale {self.duration_scale:g} makes the {scenario}'s run "
                f"{duration:g} s long; it must be {need} ({shortest:g} s or more): give "
                f"duration_scale >= {scale:g}")

    def _check_faults_apply(self) -> None:
        """A ``ConfigError`` when no fault of the study applies to any of its scenarios (the
        ground ahead: the walk only), a warning for each fault that applies to none (unless
        the faults are the default, every one)."""
        idle = [f for f in self.faults if not any(applies(f, s) for s in self.scenarios)]
        if not idle or tuple(self.faults) == tuple(FAULTS):
            return
        where = "; ".join(f"{f} applies to {', '.join(FAULTS[f].scenarios or ())} only"
                          for f in idle)
        scenarios = ", ".join(self.scenarios)
        if len(idle) == len(self.faults):
            raise ConfigError(f"no fault of the study applies to its scenarios ({scenarios}): "
                              f"{where}; add such a scenario, or a fault of every scenario "
                              f"(e.g. latency)")
        one = len(idle) == 1
        warnings.warn(f"{', '.join(idle)} appl{'ies' if one else 'y'} to none of the study's "
                      f"scenarios ({scenarios}), so {'its row' if one else 'their rows'} will "
                      f"be '-': {where}", stacklevel=5)  # the caller of RobustnessStudy()


def scenario_settings(scenario: str, override: tuple[tuple[str, object], ...] = ()
                      ) -> tuple[str, dict]:
    """(the scenario's registered name, its settings with ``override`` over the sweep's)."""
    name, settings, _, _ = SCENARIOS[scenario]
    return name, {**settings, **dict(override)}


def run_cell(scenario: str, distributor: str, duration_scale: float = 1.0,
             fault: str | None = None, level=None,
             settings_override: tuple[tuple[str, object], ...] = ()) -> dict:
    """One run: held?, the CoM RMS's largest axis [m], the walk's mean speed [m/s]."""
    _, _, duration, robot_name = SCENARIOS[scenario]
    name, settings = scenario_settings(scenario, settings_override)
    robot = robots.load(robot_name)
    kwargs = FAULTS[fault].apply(level) if fault is not None else {}
    config = ControllerConfig(latency_s=latency_s(kwargs.get("faults"), robot))
    log = simulate(robot, make_scenario(name, **settings), solvers.make(distributor),
                   duration * duration_scale, base_config=config, **kwargs)
    m = compute_metrics(log)
    cell = {"held": not m["fell"], "fall_time_s": m["fall_time_s"],
            "com_rms_m": max(m["com_rms_m"].values()), "mean_speed_mps": m.get("mean_speed_mps")}
    start = ground_ahead_x(kwargs.get("variation"), FAULTS[fault].key) if fault else None
    if start is not None:
        cell["met"] = bool(np.nanmax(log["foot_position"][:, :, 0]) >= start)
    return cell


def ground_ahead_x(variation: PlantVariation | None, key: str) -> float | None:
    """Where the ground ahead that ``variation``'s field ``key`` makes begins, world x [m]
    (the step's edge, the friction strip's start), or None for a fault met from the start.
    A run meets it once a foot's centre has passed there (its cell's ``met``)."""
    if variation is None:
        return None
    if key == "step_height_m":
        return float(variation.step_x_m)
    if key == "friction_patch_mu":
        return float(variation.friction_patch_x_m[0])
    return None


def _chain(args: tuple) -> dict:
    """A (fault, scenario, distributor) chain: its levels in order, stopping at a fall."""
    study, fault, scenario, distributor = args
    cells = []
    for level in FAULTS[fault].levels:
        cell = run_cell(scenario, distributor, study.duration_scale, fault, level,
                        study.settings)
        cells.append({"level": level, **cell})
        if not cell["held"]:
            break
    held = [c["level"] for c in cells if c["held"]]  # every one before the first fall
    return {"fault": fault, "scenario": scenario, "distributor": distributor, "cells": cells,
            "largest_held": held[-1] if held else None}


def _nominal(args: tuple) -> dict:
    study, scenario, distributor = args
    return {"scenario": scenario, "distributor": distributor,
            **run_cell(scenario, distributor, study.duration_scale,
                       settings_override=study.settings)}


def run_study(study: RobustnessStudy, progress: bool = True) -> dict:
    """Every chain of ``study`` (processes when ``jobs`` > 1); JSON-ready results."""
    pairs = [(s, d) for s in study.scenarios for d in study.distributors]
    chains = [(study, f, s, d) for f in study.faults for s, d in pairs
              if applies(f, s)]
    bar = progress_bar(len(pairs) + len(chains), "robustness", "fault-free runs and chains",
                       enabled=progress)
    nominal = map_in_processes(_nominal, [(study, s, d) for s, d in pairs], study.jobs, bar)
    results = map_in_processes(_chain, chains, study.jobs, bar)
    bar.close()
    return {"faults": {f: {"key": FAULTS[f].key, "levels": list(FAULTS[f].levels),
                           "unit": FAULTS[f].unit, "description": FAULTS[f].description}
                       for f in study.faults},
            "scenarios": list(study.scenarios), "distributors": list(study.distributors),
            "duration_scale": study.duration_scale, "settings": dict(study.settings),
            "nominal": nominal, "chains": results}


def _result_problem(result) -> str | None:
    """What keeps ``result`` from being a robustness.json this version can table (a key
    missing, a fault unknown), or None."""
    required = ("faults", "scenarios", "distributors", "nominal", "chains", "duration_scale")
    missing = [k for k in required if not isinstance(result, dict) or k not in result]
    if missing:
        return f"it lacks {', '.join(missing)}"
    lists = [k for k in ("scenarios", "distributors", "nominal", "chains")
             if not isinstance(result[k], list)]
    if lists:
        return f"its {', '.join(lists)} must be JSON lists"
    if not isinstance(result["faults"], dict):
        return "its faults must be a JSON object (fault name -> levels, unit)"
    for name, info in result["faults"].items():
        if name not in FAULTS:
            return (f"its fault {name!r} is unknown to this version of qpforce (faults: "
                    f"{', '.join(FAULTS)})")
        lacks = [k for k in ("levels", "unit") if not isinstance(info, dict) or k not in info]
        if lacks:
            return f"its fault {name!r} lacks {', '.join(lacks)}"
    for kind, entries, keys in (
            ("nominal run", result["nominal"], ("scenario", "distributor")),
            ("chain", result["chains"], ("fault", "scenario", "distributor", "cells",
                                         "largest_held"))):
        for i, entry in enumerate(entries):
            lacks = [k for k in keys if not isinstance(entry, dict) or k not in entry]
            if lacks:
                return f"its {kind} {i + 1} lacks {', '.join(lacks)}"
    for i, chain in enumerate(result["chains"]):
        if chain["fault"] not in FAULTS:
            return (f"its chain {i + 1}'s fault {chain['fault']!r} is unknown to this version "
                    f"of qpforce (faults: {', '.join(FAULTS)})")
        cells = chain["cells"] if isinstance(chain["cells"], list) else [None]
        for cell in cells:
            lacks = [k for k in ("level", "held", "com_rms_m")
                     if not isinstance(cell, dict) or k not in cell]
            if lacks:
                return f"a cell of its chain {i + 1} lacks {', '.join(lacks)}"
    return None


def merge_results(results: list[dict], sources: list[str] | None = None) -> dict:
    """Several studies' results as one (e.g. one distributor or scenario per run): the union
    of their scenarios, distributors and chains (a later run's chain replaces an earlier's);
    ``sources`` (their files) name them in the errors."""
    if not results:
        raise ConfigError("nothing to merge: give at least one robustness.json")
    for i, result in enumerate(results):
        problem = _result_problem(result)
        if problem is not None:
            label = repr(sources[i]) if sources else f"study {i + 1}"
            raise ConfigError(f"{label} to merge is not a robustness.json (written by "
                              f"'qpforce robustness'): {problem}")
    merged = {"faults": {}, "scenarios": [], "distributors": [], "nominal": [], "chains": [],
              "duration_scale": results[0]["duration_scale"],
              "settings": results[0].get("settings", {})}
    chains, nominal = {}, {}
    labels = [repr(sources[i]) if sources else f"study {i + 1}" for i in range(len(results))]
    for i, result in enumerate(results):
        if result["duration_scale"] != merged["duration_scale"]:
            raise ConfigError(f"the studies to merge have different duration scales: "
                              f"{labels[0]} {merged['duration_scale']:g}, {labels[i]} "
                              f"{result['duration_scale']:g} (their runs are not alike); "
                              f"merge studies run with one --duration-scale")
        if result.get("settings", {}) != results[0].get("settings", {}):
            raise ConfigError(f"the studies to merge have different scenario settings: "
                              f"{labels[0]} {results[0].get('settings', {})} and {labels[i]} "
                              f"{result.get('settings', {})}; merge studies run with the "
                              f"same --set")
        merged["faults"].update(result["faults"])
        for key in ("scenarios", "distributors"):
            merged[key] += [x for x in result[key] if x not in merged[key]]
        nominal.update({(n["scenario"], n["distributor"]): n for n in result["nominal"]})
        chains.update({(c["fault"], c["scenario"], c["distributor"]): c
                       for c in result["chains"]})
    merged["nominal"], merged["chains"] = list(nominal.values()), list(chains.values())
    return merged


def applies(fault: str, scenario: str) -> bool:
    """Whether ``fault`` is met in ``scenario`` (the ground ahead only by the walk)."""
    only = FAULTS[fault].scenarios
    return only is None or scenario in only


def _level_text(fault: str, level) -> str:
    axis = FAULTS[fault]
    if level is None:
        return "none"
    if axis.key == "com_offset_m":
        level = level[0]
    return f"{level:g}"


def shortened(result: dict) -> str | None:
    """What a study whose runs were shortened (``duration_scale`` below 1) says under its
    table and in its figure's title; None for the full runs."""
    scale = result.get("duration_scale", 1.0)
    if scale == 1:
        return None
    return f"runs shortened to {scale:g}x their durations (duration scale {scale:g})"


def format_table(result: dict) -> str:
    """Markdown: per fault (rows) and scenario/distributor (columns) the largest level held
    (every milder one held too) and, in brackets, the CoM RMS there over the fault-free
    run's (n/a: either not finite; the walk: its mean speed there, its CoM has no fixed
    reference; "(not met)": a level held before a foot reached the ground ahead,
    :data:`NOT_MET`, said under the table), and under it what the cells say
    (:data:`LEGEND`). The study's scenario settings, if any, on a line before the table;
    that its runs were shortened, if they were, on the last line."""
    nominal = {(n["scenario"], n["distributor"]): n for n in result["nominal"]}
    columns = [(s, d) for s in result["scenarios"] for d in result["distributors"]]
    head = "| fault (levels) | " + " | ".join(f"{s}, {d}" for s, d in columns) + " |"
    lines = [head, "|" + "---|" * (len(columns) + 1)]
    chains = {(c["fault"], c["scenario"], c["distributor"]): c for c in result["chains"]}
    unmet = False
    for fault, info in result["faults"].items():
        levels = ", ".join(_level_text(fault, v) for v in info["levels"])
        row = [f"{fault} ({levels} {info['unit']})"]
        for s, d in columns:
            if (fault, s, d) not in chains or not applies(fault, s):
                row.append("-")
                continue
            chain = chains[(fault, s, d)]
            largest = chain["largest_held"]
            if largest is None:
                row.append("falls at " + _level_text(fault, chain["cells"][0]["level"]))
                continue
            cell = next(c for c in chain["cells"] if c["level"] == largest)
            all_held = len(chain["cells"]) == len(info["levels"]) and chain["cells"][-1]["held"]
            text = _level_text(fault, largest) + (" (all)" if all_held else "")
            if not_met(chain):
                text, unmet = text + " (not met)", True
            if cell.get("mean_speed_mps") is not None:
                row.append(f"{text} [{cell['mean_speed_mps']:.2f} m/s]")
                continue
            base = nominal.get((s, d), {}).get("com_rms_m")  # None: not finite (null)
            ratio = cell["com_rms_m"] / base if cell["com_rms_m"] is not None and \
                base is not None and base > 0 else float("nan")
            row.append(f"{text} [{ratio:.1f}x]" if np.isfinite(ratio) else f"{text} [n/a]")
        lines.append("| " + " | ".join(row) + " |")
    settings = result.get("settings") or {}
    if settings:
        lines.insert(0, "settings: " + ", ".join(f"{k}={v}" for k, v in settings.items()) + "\n")
    lines.append(f"\n{LEGEND}")
    if unmet:
        lines.append(f"\n{NOT_MET}")
    note = shortened(result)
    if note is not None:
        lines.append(f"\n{note}: a quick look, not the full sweep's table")
    return "\n".join(lines)


LEGEND = ("Each cell: the largest level held (no fall by the run's end) with every milder "
          "one held too, '(all)' when the harshest held too, 'falls at L' when the mildest "
          "fell; in brackets the CoM RMS there (its largest axis) over the fault-free run's, "
          "or the walk's mean speed over its last 3 s; '-': the scenario does not meet the "
          "fault")
"""What the table's cells say, under it."""

NOT_MET = ("(not met): a level held without a foot reaching the step or the friction strip "
           "(x = 0.5 m, 0.3 m) before the run ended, so it says nothing of that ground; "
           "longer runs (a larger duration scale) meet it")
"""The table's note under a chain marked ``(not met)`` (:func:`not_met`)."""


def not_met(chain: dict) -> bool:
    """Whether a level ``chain`` held was never met: the run ended before a foot reached the
    ground ahead (a cell's ``met`` False; a shortened walk's)."""
    return any(c.get("held") and c.get("met") is False for c in chain["cells"])


def figure(result: dict, path) -> None:
    """A heat map: the fraction of each fault's levels held, per scenario and distributor."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    columns = [(s, d) for s in result["scenarios"] for d in result["distributors"]]
    faults = list(result["faults"])
    chains = {(c["fault"], c["scenario"], c["distributor"]): c for c in result["chains"]}
    unmet = {key for key, chain in chains.items() if not_met(chain)}
    grid = np.full((len(faults), len(columns)), np.nan)
    for i, f in enumerate(faults):
        for j, (s, d) in enumerate(columns):
            if (f, s, d) not in chains or not applies(f, s):
                continue
            cells = chains[(f, s, d)]["cells"]
            held = 0
            for c in cells:
                if not c["held"]:
                    break
                held += 1
            grid[i, j] = held / len(result["faults"][f]["levels"])
    # at least the title's width and the colour bar's label's height: a small sweep's
    # figure (one fault, one or two columns) cut both off
    fig, ax = plt.subplots(figsize=(max(1.3 * len(columns) + 3, 7.0),
                                    max(0.42 * len(faults) + 1.8, 3.4)))
    im = ax.imshow(grid, cmap="RdYlGn", vmin=0, vmax=1, aspect="auto")
    ax.set_xticks(range(len(columns)), [f"{s}\n{d}" for s, d in columns], fontsize=7)
    ax.set_yticks(range(len(faults)), faults, fontsize=8)
    for i in range(len(faults)):
        for j in range(len(columns)):
            label = "-" if np.isnan(grid[i, j]) else f"{grid[i, j]:.2f}"
            if (faults[i], *columns[j]) in unmet:
                label += "\nnot met"
            ax.text(j, i, label, ha="center", va="center", fontsize=7)
    fig.colorbar(im, ax=ax, label="fraction of the levels held\n(milder first)")
    note = shortened(result)
    ax.set_title("robustness: fault levels held per scenario and distributor"
                 + ("" if note is None else f"\n{note}"))
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def write(result: dict, out: Path) -> list[Path]:
    out.mkdir(parents=True, exist_ok=True)
    paths = [out / "robustness.json", out / "robustness.md", out / "robustness.png"]
    atomic_write_text(paths[0], json_text(result))
    atomic_write_text(paths[1], format_table(result) + "\n")
    figure(result, paths[2])
    return paths
