"""The comparison report: Markdown (figures as PNG files) and one self-contained HTML file
(figures embedded), built from the same blocks."""

from __future__ import annotations

import base64
import html
import io
import json
import math
import platform
from collections import defaultdict
from datetime import UTC, datetime
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..analysis.metrics import speed_window  # noqa: E402
from ..analysis.plots import distinguishable, legend  # noqa: E402
from ..control.gains import GAIN_PRESETS, PAPER_GAINS  # noqa: E402
from ..errors import ConfigError  # noqa: E402
from ..paths import atomic_write_text, check_output_path  # noqa: E402
from ..sim.loop import UNREADABLE  # noqa: E402
from .push_study import polar_figure, survived_uncrossed  # noqa: E402
from .runner import Results  # noqa: E402


def _pushes(metrics: dict) -> str:
    """The pushes a cell applied within its run, as "F N (fx, fy) at t s"."""
    pushes = [p for p in metrics.get("pushes") or ()
              if p["start_s"] < float(metrics.get("duration_s", math.inf))]
    if not pushes:
        return "none within the run"
    return ", ".join(f"{math.hypot(*p['force_N'][:2]):.0f} N ({p['force_N'][0]:+.0f}, "
                     f"{p['force_N'][1]:+.0f}) at {p['start_s']:g} s" for p in pushes)


def _number(value) -> float:
    """A metric as a float (NaN when a run has none, e.g. no speed in a short walk)."""
    try:
        return float(value)
    except (TypeError, ValueError):
        return math.nan


def _config(metrics: dict, key: str, default=None):
    return (metrics.get("scenario_config") or {}).get(key, default)


def _once_started(start_s, describe):
    """``describe`` (metrics -> text) for a motion that starts at ``start_s(metrics)``; a run
    that ends by then says so instead of describing a motion it never made."""
    def text(metrics: dict) -> str:
        start, end = _number(start_s(metrics)), _number(metrics.get("duration_s"))
        if end <= start:
            return f"none within the run (it starts at {start:g} s, the run ends at {end:g} s)"
        return describe(metrics)
    return text


def _squat_start_s(m: dict) -> float:
    return _number(_config(m, "start_s"))


def _reach_start_s(m: dict) -> float:
    """The reach's sinusoids' start: the CoM's shift, the hold, the shift again in single
    support and the lift (:class:`~qpforce.scenarios.reach.ReachScenario`)."""
    return sum(_number(_config(m, k)) for k in ("shift_start_s", "shift_s", "hold_s", "shift_s",
                                                "lift_s"))


PAPER_REFERENCE = {
    # (quantity, the paper's, this run's: a string, or read from a cell's metrics.json)
    "squat": [("CoM gains (horizontal / vertical)", "(100, 50) / (5000, 500)",
               "same (paper preset)"),
              ("torso attitude gains (eq. 24)", "(1000, 10)", "same"),
              ("joint damping d_legs / d_torso", "2 / 8", "same"),
              ("CoM height motion", "sinusoid (amplitude not stated)",
               _once_started(_squat_start_s, lambda m: (
                   f"{200 * _config(m, 'squat_amplitude_m', math.nan):.1f} cm p-p at "
                   f"{_config(m, 'squat_frequency_hz', math.nan):g} Hz about "
                   f"{_config(m, 'com_height_m', math.nan):.3f} m"))),
              ("torso motion", "swinging for 1-3 s",
               _once_started(_squat_start_s, lambda m: (
                   f"+-{_config(m, 'torso_pitch_amplitude_rad', math.nan):g} rad pitch at "
                   f"{_config(m, 'torso_frequency_hz', math.nan):g} Hz")))],
    "driven-walk": [("switching stride", "0.15 m fixed",
                     lambda m: f"{(_config(m, 'swc') or {}).get('stride_m', math.nan):g} m, "
                               f"growing with speed (docs/design.md, SWC geometry)"),
                    ("CoM height", "0.8 m",
                     lambda m: f"{_config(m, 'com_height_m', math.nan):.3f} m"),
                    ("pushes on the base link, 0.1 s", "1500 N front, 1500 N back, 1000 N left, "
                     "1000 N right, 500 N left", _pushes),
                    ("walking speed", "about 0.5 m/s, steady",
                     lambda m: f"{_number(m.get('mean_speed_mps')):.2f} m/s (mean of the "
                               f"{speed_window(m)}), "
                               f"{_number(m.get('steps')):.0f} steps in "
                               f"{_number(m.get('duration_s')):g} s")],
    "speed-walk": [("desired speed", "1 m/s",
                    lambda m: f"{_config(m, 'speed_mps', math.nan):g} m/s"),
                   ("push", "-1500 N at 4-4.1 s", _pushes)],
    "reach": [("swing-foot gains (eq. 14)", "(1000, 10)", "same"),
              ("swing target", "0.2 Hz sinusoids in x, y, z",
               _once_started(_reach_start_s, lambda m: (
                   f"{_config(m, 'frequency_hz', math.nan):g} Hz: "
                   + " / ".join(f"{100 * a:g}" for a in _config(m, 'amplitude_m', ()))
                   + " cm"))),
              ("CoM height", "not controlled, damped with K_DC", "K_PC = 0, K_DC = 500"),
              ("horizontal CoM", "regulated to the stance sole centre", "same, (100, 50)")],
}


def _markdown_cell(text: str) -> str:
    """``text`` as one Markdown table cell: a ``|`` escaped, line breaks as ``<br>`` (a
    cell's error message may hold both, e.g. MuJoCo's)."""
    return text.replace("|", "\\|").replace("\r\n", "<br>").replace("\n", "<br>")


class _Doc:
    """Blocks rendered to Markdown and HTML."""

    def __init__(self) -> None:
        self.blocks: list[tuple[str, object]] = []

    def h(self, level: int, text: str) -> None:
        self.blocks.append(("h", (level, text)))

    def p(self, text: str) -> None:
        self.blocks.append(("p", text))

    def table(self, header: list[str], rows: list[list[str]]) -> None:
        self.blocks.append(("table", (header, rows)))

    def image(self, fig, name: str, caption: str) -> None:
        buf = io.BytesIO()
        fig.savefig(buf, format="png", dpi=100)
        plt.close(fig)
        self.blocks.append(("img", (name, buf.getvalue(), caption)))

    def markdown(self, fig_dir: Path) -> str:
        out = []
        for kind, value in self.blocks:
            if kind == "h":
                out.append("#" * value[0] + " " + value[1])
            elif kind == "p":
                out.append(value)
            elif kind == "table":
                header, rows = value
                out.append("| " + " | ".join(header) + " |")
                out.append("|" + "---|" * len(header))
                out += ["| " + " | ".join(_markdown_cell(c) for c in r) + " |" for r in rows]
            else:
                name, data, caption = value
                fig_dir.mkdir(parents=True, exist_ok=True)
                target = fig_dir / name
                if not target.is_file() or target.read_bytes() != data:
                    target.write_bytes(data)
                out.append(f"![{caption}]({fig_dir.name}/{name})")
            out.append("")
        return "\n".join(out)

    def html(self, title: str) -> str:
        parts = [f"<!doctype html><html><head><meta charset='utf-8'><title>{html.escape(title)}"
                 "</title><style>body{font-family:sans-serif;max-width:1100px;margin:auto}"
                 "table{border-collapse:collapse;font-size:13px}td,th{border:1px solid #ccc;"
                 "padding:3px 6px;text-align:right}th{background:#eee}img{max-width:100%}"
                 "</style></head><body>"]
        for kind, value in self.blocks:
            if kind == "h":
                parts.append(f"<h{value[0]}>{html.escape(value[1])}</h{value[0]}>")
            elif kind == "p":
                parts.append(f"<p>{html.escape(value)}</p>")
            elif kind == "table":
                header, rows = value
                parts.append("<table><tr>" + "".join(f"<th>{html.escape(h)}</th>" for h in header)
                             + "</tr>")
                parts += ["<tr>" + "".join(f"<td>{html.escape(c)}</td>" for c in r) + "</tr>"
                          for r in rows]
                parts.append("</table>")
            else:
                name, data, caption = value
                b64 = base64.b64encode(data).decode()
                parts.append(f"<figure><img alt='{html.escape(caption)}' "
                             f"src='data:image/png;base64,{b64}'><figcaption>"
                             f"{html.escape(caption)}</figcaption></figure>")
        parts.append("</body></html>")
        return "\n".join(parts)


def _fmt(value, scale: float = 1.0, digits: int = 1) -> str:
    if value is None or (isinstance(value, float) and not np.isfinite(value)):
        return "-"
    return f"{value * scale:.{digits}f}"


def _mean(rows: list[dict], key: str):
    vals = [r[key] for r in rows if r.get(key) is not None]
    return float(np.mean(vals)) if vals else None


def _settings(row: dict) -> dict:
    """A row's scenario settings (the table's JSON text; empty: none)."""
    return json.loads(row.get("settings") or "{}")


_MISSING = object()


def _shared_settings(rows: list[dict]) -> tuple[dict, list[str]]:
    """The scenario settings every row of ``rows`` runs with (name -> value), and the names
    of those that differ between them (a ``compare --vary`` axis, or cells given by hand),
    sorted."""
    given = [_settings(row) for row in rows]
    names = sorted({name for settings in given for name in settings})
    common = {name: given[0][name] for name in names
              if all(name in s and s[name] == given[0][name] for s in given)}
    return common, [name for name in names if name not in common]


def _varied_text(row: dict, varied: list[str]) -> str:
    """The row's values of the ``varied`` settings as ``--vary`` takes them (``name=value``,
    a text bare, anything else as JSON); a setting the row lacks is left out."""
    settings = _settings(row)
    return " ".join(f"{name}={value if isinstance(value, str) else json.dumps(value)}"
                    for name in varied if (value := settings.get(name, _MISSING)) is not _MISSING)


def headline_rows(results: Results) -> dict[str, list[list[str]]]:
    """Per scenario: one line per (distributor, mu, push, settings, distributor options),
    averaged over seeds; where the scenario's cells differ in their settings, a line names
    the values of those that differ, else all its settings."""
    groups: dict[str, dict[tuple, list[dict]]] = defaultdict(lambda: defaultdict(list))
    for row in results.rows:
        if row.get("status") != "ok":
            continue
        groups[row["scenario"]][(row["distributor"], row.get("mu"), row.get("push") or "",
                                 row.get("settings") or "", row.get("distributor_options")
                                 or "")].append(row)
    out = {}
    for scenario, by in groups.items():
        lines = []
        _, varied = _shared_settings([rows[0] for rows in by.values()])
        for (dist, mu, push, settings, options), rows in by.items():
            falls = sum(bool(r["fell"]) for r in rows)
            shown = _varied_text(rows[0], varied) if varied else settings
            given = " ".join(text for text in (shown, options) if text)
            lines.append([
                f"{dist} {given}" if given else dist, _fmt(mu, digits=2), push or "-",
                str(len(rows)), str(falls),
                "/".join(_fmt(_mean(rows, f"com_rms_{a}_m"), 1e3) for a in "xyz"),
                _fmt(_mean(rows, "zmp_rms_m"), 1e3), _fmt(_mean(rows, "torso_rms_rad"), 1e3),
                "/".join(_fmt(_mean(rows, f"swing_rms_{a}_m"), 1e3) for a in "xyz")
                if _mean(rows, "swing_rms_x_m") is not None else "-",
                _fmt(_mean(rows, "friction_violations"), digits=0),
                _fmt(_mean(rows, "foot_slip_m"), 1e3),
                str(sum(int(r["solver_failures"]) for r in rows)),
                str(sum(int(r["fallbacks"]) for r in rows)),
                _fmt(_mean(rows, "solve_median_us")), _fmt(_mean(rows, "solve_p99_us")),
                _fmt(_mean(rows, "tick_median_us")), _fmt(_mean(rows, "real_time_factor"), 1, 2)])
        out[scenario] = lines
    return out


HEADER = ["distributor", "mu", "push", "runs", "falls", "CoM RMS x/y/z [mm]", "ZMP RMS [mm]",
          "torso RMS [mrad]", "swing RMS x/y/z [mm]", "friction viol. [ticks]", "slip [mm]",
          "solver failures", "fallbacks", "solve med [us]", "solve p99 [us]",
          "tick med [us]", "RTF"]


_FIGURE_SERIES = ("t", "com", "com_ref", "floating_position", "floating_reference",
                  "solve_time_us")
"""The series of a cell's ``log.npz`` the report's figures draw."""


def _damaged_cell(path: Path, problem: str) -> ConfigError:
    """The error for a finished cell's file that the report cannot read: which file, why,
    and that removing the cell's folder runs the cell again on the next sweep."""
    return ConfigError(f"{str(path)!r} of a finished cell is {problem}: remove its folder "
                       f"{str(path.parent)!r} and run the comparison again (the cell is run "
                       f"again, the others are kept)")


def _first_metrics(results: Results, scenario: str) -> dict | None:
    """The metrics.json of the scenario's first completed nominal cell (its key added as
    ``cell_key``), None without one; a ``ConfigError`` naming a damaged one."""
    for row in results.rows:
        if row.get("status") != "ok" or row["scenario"] != scenario or row["seed"] != 0:
            continue
        path = results.out_dir / "cells" / row["key"] / "metrics.json"
        if path.is_file():
            try:
                metrics = json.loads(path.read_text(encoding="utf-8"))
            except (OSError, ValueError) as exc:  # JSONDecodeError, UnicodeDecodeError
                raise _damaged_cell(path, f"not JSON ({type(exc).__name__}: {exc})") from None
            if not isinstance(metrics, dict):
                raise _damaged_cell(path, f"not a JSON object of metrics, got {metrics!r:.40}")
            return {**metrics, "cell_key": row["key"]}
    return None


def _logs(results: Results, scenario: str) -> list[tuple[str, dict, str]]:
    """The ``log.npz`` series of the scenario's completed nominal cells, as (the distributor
    and the values of the settings the cells differ in, the series, those values alone); a
    ``ConfigError`` naming one that is damaged or lacks a series the figures draw."""
    out = []
    for row in results.rows:
        if row.get("status") != "ok" or row["scenario"] != scenario or row["seed"] != 0:
            continue
        path = results.out_dir / "cells" / row["key"] / "log.npz"
        if path.is_file():
            try:
                with np.load(path, allow_pickle=False) as data:
                    series = {k: data[k] for k in data.files}
            except UNREADABLE as exc:
                raise _damaged_cell(path, f"not an archive of arrays ({type(exc).__name__}: "
                                          f"{exc})") from None
            missing = [k for k in _FIGURE_SERIES if k not in series]
            if missing:
                raise _damaged_cell(path, f"without the series {', '.join(missing)} the "
                                          f"figures draw")
            out.append((row, series))
    _, varied = _shared_settings([row for row, _ in out])
    return [(" ".join(text for text in (row["distributor"], values) if text), series, values)
            for row, series in out
            for values in (" ".join(text for text in (_varied_text(row, varied),
                                                      _varied_cell_text(row, out)) if text),)]


def _varied_cell_text(row: dict, rows: list[tuple[dict, dict]]) -> str:
    """``row``'s friction, push and distributor options where the cells of ``rows`` (row,
    series) differ in them (``compare --mus``, several ``--push``, options given by hand),
    as ``mu=0.5 push=... OPTIONS``; empty where they agree."""
    shown = []
    for key, name in (("mu", "mu="), ("push", "push="), ("distributor_options", "")):
        if len({str(other.get(key) or "") for other, _ in rows}) > 1:
            value = row.get(key)
            text = ("the model's" if value is None else _fmt(value, digits=2)) if key == "mu" \
                else value or "-"
            shown.append(f"{name}{text}")
    return " ".join(shown)


def _read_push_study(path: Path) -> dict:
    """The push study a ``push_study.json`` beside the cells holds (``run_push_study``'s
    result); a ``ConfigError`` naming the file when it is not one (half written, edited, or
    another program's), which the report would otherwise fail on with a ``KeyError``."""
    try:
        study = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:  # JSONDecodeError, UnicodeDecodeError
        problem = f"not JSON ({type(exc).__name__}: {exc})"
    else:
        keys = ("study", "directions_deg")
        if not isinstance(study, dict) or any(k not in study for k in keys) \
                or not isinstance(study["study"], dict) \
                or not ("largest_push_N" in study or "survival_fraction" in study):
            problem = (f"not a push study's result (a JSON object with {', '.join(keys)} and "
                       f"largest_push_N or survival_fraction)")
        else:
            return study
    raise ConfigError(f"{str(path)!r} in the comparison's folder is {problem}: run the push "
                      f"study again (qpforce push-study --out {path.parent}) or move the file "
                      f"out of the folder")


def _series_figure(scenario: str, logs: list[tuple[str, dict, str]]):
    """CoM (or swing foot) time series of every distributor, one line style each, so that
    coinciding runs stay visible; the reference in black, each one that the runs follow
    (runs of other settings, ``compare --vary``, follow other references)."""
    fig, axes = plt.subplots(1, 2, figsize=(11, 3.8))
    reach = bool(logs) and bool(np.isfinite(logs[0][1]["floating_reference"]).any())
    panels: tuple[list, list] = ([], [])  # per panel: distinct references (setting, run, t, ref)
    for index, (name, log, varied) in enumerate(logs):
        t, style = log["t"], distinguishable(index)
        if reach:
            gi = int(np.argmax(np.isfinite(log["floating_reference"][:, :, 0]).any(axis=0)))
            runs = (log["floating_position"][:, gi, 0], log["com"][:, 1])
            refs = (log["floating_reference"][:, gi, 0], log["com_ref"][:, 1])
        else:
            runs = (log["com"][:, 2], log["com"][:, 0])
            refs = (log["com_ref"][:, 2], log["com_ref"][:, 0])
        for ax, run, ref, drawn in zip(axes, runs, refs, panels, strict=True):
            ax.plot(t, run, label=name, **style)
            if not any(np.array_equal(t, t0) and np.array_equal(ref, r0, equal_nan=True)
                       for _, _, t0, r0 in drawn):
                drawn.append((varied, name, t, ref))
    labels = ("swing foot x [m]", "CoM y [m]") if reach else ("CoM z [m]", "CoM x [m]")
    for ax, label, drawn in zip(axes, labels, panels, strict=True):
        # each reference named by its setting, or by its run where the runs of one setting
        # follow references of their own (a swing foot's follows its own foot)
        settings = [varied for varied, _, _, _ in drawn]
        for index, (varied, run, t, ref) in enumerate(drawn):
            name = varied if varied and settings.count(varied) == 1 else run
            ax.plot(t, ref, "k", lw=0.6, ls=distinguishable(index)["ls"],
                    label="reference" if len(drawn) == 1 else f"reference ({name})")
        ax.set_ylabel(label)
        ax.set_xlabel("time [s]")
        longest = max((len(text) for text in ax.get_legend_handles_labels()[1]), default=0)
        # columns that fit above half the figure's width (about 70 characters at 7 pt)
        legend(ax, ncol=3 if longest <= 20 else 2 if longest <= 32 else 1)
    fig.suptitle(f"{scenario}: time series, seed 0")
    fig.tight_layout()
    return fig


def _solve_time_figure(scenario: str, logs: list[tuple[str, dict, str]]):
    fig, ax = plt.subplots(figsize=(11, 3.6))
    data = [np.maximum(log["solve_time_us"], 1e-3) for _, log, _ in logs]
    if data:
        ax.boxplot(data, whis=(1, 99), showfliers=False)
        ax.set_xticks(range(1, len(logs) + 1), [n for n, _, _ in logs], rotation=15, fontsize=8)
    ax.set_yscale("log")
    ax.set_ylabel("distribution time per tick [us]")
    ax.set_title(f"{scenario}: solve-time distributions (whiskers p1-p99)")
    fig.tight_layout()
    return fig


def report(results: Results, out_dir: str | Path | None = None) -> tuple[Path, Path]:
    """Write ``report.md`` (+ ``figures/``) and a self-contained ``report.html`` into
    ``out_dir`` (default: the results' own directory)."""
    if not isinstance(results, Results):
        raise ConfigError(f"report takes the Results of comparisons.run(grid, out_dir), got "
                          f"{type(results).__name__}: {results!r:.80}")
    if out_dir is not None:
        check_output_path(out_dir, "out_dir", "report", "runs/compare", directory=True)
    out = Path(out_dir) if out_dir is not None else results.out_dir
    doc = _Doc()
    doc.h(1, "qpforce comparison report")
    machine = results.rows[0].get("machine", platform.machine()) if results.rows else "?"
    stamps = [p.stat().st_mtime for p in (results.out_dir / "cells").glob("*/result.json")]
    as_of = datetime.fromtimestamp(max(stamps), UTC) if stamps else None
    doc.p(f"Data as of {as_of.strftime('%Y-%m-%d %H:%M UTC') if as_of else '?'} (newest cell); "
          f"{len(results.rows)} cells; machine: {machine}; versions: "
          + (", ".join(f"{k.split('_')[0]} {results.rows[0].get(k)}" for k in
                       ("qpforce_version", "numpy_version", "mujoco_version",
                        "pinocchio_version", "python_version")) if results.rows else "?"))
    parallel = max((int(r.get("parallel_jobs") or 1) for r in results.rows), default=1)
    doc.p("Timing: each cell is one serial run in one process; solve and tick times are "
          "medians and p99 over that run's ticks. " + (
              f"WARNING: {parallel} cells ran at the same time, which distorts wall times; "
              "rerun with --jobs 1 for timing." if parallel > 1 else
              "Cells ran one at a time (--jobs 1), so timings are comparable within this "
              "report."))
    common, varied = _shared_settings(results.rows)
    if varied:  # compare --vary: the settings in common, then the options
        doc.p(f"The cells differ in the scenario settings {', '.join(varied)}, whose values "
              f"each line of the tables and each legend of the figures names"
              + (f"; every cell runs with the scenario settings {json.dumps(common)}"
                 if common else "") + " (the table's settings column).")
    given = sorted({("" if varied else str(r.get("settings") or ""),
                     str(r.get("distributor_options") or "")) for r in results.rows}
                   - {("", "")})
    for settings, options in given:  # compare --set / --distributor-option
        doc.p("Cells run with " + " and ".join(
            f"{what} {text}" for what, text in (("the scenario settings", settings),
                                               ("the distributor options", options)) if text)
              + " (the table's settings and distributor_options columns).")
    errors = [r for r in results.rows if r.get("status") != "ok"]
    tables = headline_rows(results)
    for scenario, lines in tables.items():
        doc.h(2, f"Scenario {scenario}")
        doc.table(HEADER, lines)
        tsid = [line for line in lines if line[0].split(" ")[0] == "tsid"]
        others = [line for line in lines if line[0].split(" ")[0] == "pinv"]
        if tsid and others and tsid[0][15] != "-" and others[0][15] != "-":
            ratio = float(others[0][15]) / float(tsid[0][15])
            doc.p(f"Per-tick time, measured in this run: qpforce (pinv) {others[0][15]} us vs "
                  f"TSID {tsid[0][15]} us, ratio qpforce / TSID = {ratio:.2f}.")
        metrics = _first_metrics(results, scenario)
        if scenario in PAPER_REFERENCE and metrics is not None:
            presets = sorted({str(r.get("gains") or "paper") for r in results.rows
                              if r.get("scenario") == scenario})
            doc.p(f"The paper's conditions beside the ones used here (read from the cell "
                  f"{metrics['cell_key']}, {metrics.get('conditions', 'realistic')} "
                  f"conditions):")
            doc.table(["quantity", "paper (Hyon & Cheng 2006)", "this run"],
                      [[q, paper, ours(metrics) if callable(ours) else
                        ours if presets == ["paper"] or ours != "same (paper preset)"
                        else f"the {' / '.join(presets)} preset (below)"]
                       for q, paper, ours in PAPER_REFERENCE[scenario]])
        logs = _logs(results, scenario)
        if logs:
            doc.image(_series_figure(scenario, logs), f"{scenario}_series.png",
                      f"{scenario}: overlaid time series")
            doc.image(_solve_time_figure(scenario, logs), f"{scenario}_solve_times.png",
                      f"{scenario}: solve-time distributions")
    for study_path in sorted(results.out_dir.glob("**/push_study.json")):
        study = _read_push_study(study_path)
        doc.h(2, f"Push robustness: {study['study']['scenario']} "
                 f"({study_path.parent.relative_to(results.out_dir) or '.'})")
        dirs = [f"{d:.0f} deg" for d in study["directions_deg"]]
        duration = study["study"].get("push_duration_s", 0.1)
        if "largest_push_N" in study:  # a bisection
            doc.table(["distributor", *dirs],
                      [[name, *(f"{v:.0f}" for v in values)]
                       for name, values in study["largest_push_N"].items()])
            text = (f"Largest {duration:g} s push on the pelvis survived [N] against its "
                    f"direction (0 deg = +x)"
                    + ("." if study["study"].get("criterion", "upright") == "upright" else
                       ", the feet never crossed."))
        else:  # a survival grid: per force, the fraction of push times survived
            forces = study["study"].get("forces_N") or []
            doc.table(["distributor", "force", *dirs],  # rates: per direction, per force
                      [[name, f"{force:g} N", *(f"{per_force[i]:.2f}" for per_force in rates)]
                       for name, rates in study["survival_fraction"].items()
                       for i, force in enumerate(forces)])
            criterion = study["study"].get("criterion", "upright")
            text = (f"Fraction of the push times survived per {duration:g} s push and "
                    f"direction (0 deg = +x)"
                    + ("." if criterion == "upright" else
                       ", counting only the runs whose feet never crossed."))
            uncrossed = {name: survived_uncrossed(study, name)
                         for name in study["survival_fraction"]} \
                if "leg_crossing_m" in study and criterion == "upright" else {}
            if any(v is not None for v in uncrossed.values()):
                text += (" Survived with the feet never crossed (leg_crossing_m 0): "
                         + ", ".join(f"{name} {v:.2f}" for name, v in uncrossed.items()
                                     if v is not None) + " of the runs.")
        if "walk" in study["study"]["scenario"]:
            text += (" The paper's walking survived 1500 N from the front and the back and "
                     "1000 N from the sides.")
        doc.p(text)
        tmp = results.out_dir / ".push_study_polar.png"
        polar_figure(study, tmp)
        doc.blocks.append(("img", (f"push_study_{len(doc.blocks)}.png", tmp.read_bytes(),
                                   "push robustness (polar)")))
        tmp.unlink()
    if errors:
        doc.h(2, "Cells that raised")
        doc.table(["cell", "error"], [[r["key"], r.get("error", "")] for r in errors])
    for preset in sorted({str(r.get("gains") or "paper") for r in results.rows} or {"paper"}):
        g = GAIN_PRESETS.get(preset, PAPER_GAINS)
        doc.p(f"Gains of the {preset} preset: CoM {g.com.kp}/{g.com.kd}, torso "
              f"{g.torso.kp}/{g.torso.kd}, heading {g.heading.kp}/{g.heading.kd}; base "
              f"attitude (qpforce extension) {g.base_attitude.kp}/{g.base_attitude.kd}.")
    md_path, html_path = out / "report.md", out / "report.html"
    atomic_write_text(md_path, doc.markdown(out / "figures"))
    atomic_write_text(html_path, doc.html("qpforce comparison report"))
    return md_path, html_path
