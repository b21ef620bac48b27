"""Command line: ``qpforce run|distributors|scenarios|bench``."""

from __future__ import annotations

import argparse
import itertools
import json
import os
import re
import sys
import warnings
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path

from . import plugins, robots, scenarios, solvers
from .analysis.metrics import speed_window
from .checks import refuse_repeats
from .comparisons.push_study import SURVIVAL_CRITERIA, PushStudy
from .comparisons.robustness import RobustnessStudy
from .control.balance import ControllerConfig, check_latency_s
from .control.gains import GAIN_PRESETS, gains_for
from .errors import ConfigError, QPForceError
from .jsonvalues import json_text
from .paths import check_output_path, directory_problem
from .sim import conditions as plant_conditions
from .sim.faults import Faults
from .sim.faults import latency_s as injected_latency_s
from .sim.loop import ROWS_FILE
from .sim.plant import Push
from .sim.rerun_log import check_rerun_target
from .sim.variations import PlantVariation
from .sim.video import MAX_FPS, VideoConfig, check_video_path

DEFAULT_VIDEO_SIZE = f"{VideoConfig.width}x{VideoConfig.height}"
DEFAULT_VIDEO_FPS = VideoConfig.fps


def _warn_if_the_preset_changes_nothing(preset: str, scenario, robot, config) -> None:
    """A line on stderr when ``--gains PRESET`` gives the scenario the gains another preset
    gives (the walks set the horizontal CoM gains, the only ones the presets differ in)."""
    used = scenario.controller_config(config).gains
    same = [other for other in sorted(GAIN_PRESETS) if other != preset and scenario.
            controller_config(replace(config, gains=gains_for(robot, other))).gains == used]
    if same:
        print(f"qpforce run: --gains {preset} gives {scenario.name} the gains --gains "
              f"{same[0]} gives: the scenario sets the CoM gains the presets differ in "
              f"(metrics.json: controller_config.gains)", file=sys.stderr)


def _cmd_run(args: argparse.Namespace) -> int:
    from .analysis.metrics import compute_metrics
    from .analysis.plots import energy_figure, scenario_figure
    from .sim.loop import simulate

    scenario_opts = _parse_settings(args.set)
    _refuse_conflicting_force_terms(args, scenario_opts)
    if args.duration is not None and "duration_s" in scenario_opts \
            and scenario_opts["duration_s"] != args.duration:
        raise ConfigError(f"--duration {args.duration:g} and --set duration_s="
                          f"{scenario_opts['duration_s']!r} both give the run's length, and "
                          f"--duration would win; give one")
    if args.feedforward:
        _check_feedforward_setting(args.scenario)
        scenario_opts["com_feedforward"] = True
    scenario = scenarios.make_scenario(args.scenario, **scenario_opts)
    swc = getattr(scenario, "swc", None)
    if args.gcomp_only and swc is not None and swc.placement_law().brakes:
        raise ConfigError(f"--gcomp-only is gravity compensation and damping only (f_u = 0), "
                          f"but the {swc.placement!r} placement's capture brake would add a "
                          f"CoM force term; give --set 'swc.placement_options="
                          f"{{\"brake_gain\": 0}}' or drop --gcomp-only")
    if args.robot is not None and not args.robot.strip():
        raise ConfigError(f"--robot needs a name or a description file, one of: "
                          f"{', '.join(robots.available())}, or a ROBOT.toml; got "
                          f"{args.robot!r}")
    robot = robots.load(args.robot or scenario.default_robot)
    if args.robot and Path(args.robot).suffix in (".toml", ".xml", ".urdf") and not args.quiet:
        from .robots.check import check_robot  # a description of the user's: checked first

        for finding in check_robot(robot).findings:
            print(f"qpforce robot check: {finding}", file=sys.stderr)
    options = _distributor_options(args)
    distributor = solvers.make(args.distributor, **options)
    if args.mu is not None and options.get("mu") not in (None, args.mu):
        print(f"qpforce run: the distributor plans with mu = {options['mu']:g} "
              f"(--distributor-option mu), the ground and the controller have --mu "
              f"{args.mu:g}; metrics.json records both (mu, distributor_options)",
              file=sys.stderr)
    config = ControllerConfig(gains=gains_for(robot, args.gains))
    if args.no_base_attitude:
        config = replace(config, base_attitude=False)
    if args.gcomp_only:
        config = replace(config, com_pd=False, base_attitude=False, heading=False,
                         torso_attitude=False)
    if args.mu is not None:
        config = replace(config, mu=args.mu)
    if args.friction_margin is not None:
        config = replace(config, friction_margin=args.friction_margin)
    if args.com_integral_gain is not None:
        config = replace(config, com_integral_gain_N_per_ms=_float_list(
            "--com-integral-gain", args.com_integral_gain, "0,0,5000"))
    faults = Faults.from_settings(_parse_settings(args.fault, "--fault", "latency_ticks=5")) \
        if args.fault else None
    latency_s = args.controller_latency_s  # by default the controller knows its latency
    if latency_s is not None:  # shorter than the run: simulate checks it
        check_latency_s(latency_s, "--controller-latency-s")
    else:
        latency_s = injected_latency_s(faults, robot)
    if latency_s:
        config = replace(config, latency_s=latency_s)
    variation = PlantVariation.from_settings(
        _parse_settings(args.plant, "--plant", "slope_deg=5")) if args.plant else None
    pushes = [Push.parse(p) for p in args.push]
    out = _output_directory(args.out)
    if args.video is not None:
        check_video_path(args.video, "--video")
    if args.rerun is not None and args.rerun_viewer:
        raise ConfigError(f"--rerun {args.rerun} writes a recording and --rerun-viewer logs to a "
                          f"live viewer instead; give one (open a recording later with rerun "
                          f"{args.rerun})")
    if args.rerun is not None:
        check_rerun_target(args.rerun, "--rerun")
    if args.stream_log:  # the series are written while the run goes
        out.mkdir(parents=True, exist_ok=True)
    duration = args.duration if args.duration is not None else scenario.default_duration_s
    if args.gains is not None:
        _warn_if_the_preset_changes_nothing(args.gains, scenario, robot, config)
    if not args.quiet:
        print(f"qpforce run {scenario.name}: robot {robot.spec.name}, distributor "
              f"{args.distributor}, {duration:g} s, {args.conditions} conditions, plant mass "
              f"x{args.plant_mass_scale}",
              file=sys.stderr)
    video_config = None
    if args.video is None:
        given = [flag for flag, value in (("--video-size", args.video_size),
                                          ("--video-fps", args.video_fps)) if value is not None]
        if given:
            raise ConfigError(f"{' and '.join(given)} set the video, but no --video FILE.mp4 "
                              f"was given: add --video, or drop {' and '.join(given)}")
    else:
        width, _, height = (args.video_size or DEFAULT_VIDEO_SIZE).partition("x")
        fps = DEFAULT_VIDEO_FPS if args.video_fps is None else args.video_fps
        try:
            video_config = VideoConfig(width=int(width), height=int(height), fps=fps)
        except ValueError:
            raise ConfigError(f"--video-size must be WIDTHxHEIGHT, e.g. 640x480, got "
                              f"{args.video_size!r}") from None
    log = simulate(robot, scenario, distributor, duration, base_config=config, pushes=pushes,
                   plant_mass_scale=args.plant_mass_scale, mu=args.mu, progress=not args.quiet,
                   video=args.video, video_config=video_config, viewer=args.viewer,
                   rerun="spawn" if args.rerun_viewer else args.rerun,
                   conditions=args.conditions, faults=faults, variation=variation,
                   log_dir=out / "series" if args.stream_log else None)
    _remove_stale_log(out, streamed=args.stream_log, energy=args.energy)
    metrics = compute_metrics(log)
    metrics["plant_mass_scale"] = args.plant_mass_scale
    metrics["distributor_options"] = options
    out.mkdir(parents=True, exist_ok=True)
    (out / "metrics.json").write_text(json_text(metrics))
    if not args.stream_log:
        log.save_npz(out / "log.npz")
    scenario_figure(log, out / "figure.png")
    if args.energy:
        energy_figure(log, out / "energy.png")
    print(_summary(scenario.name, args.distributor, metrics))
    print(f"wrote {out / 'metrics.json'}, {out / ('series/' if args.stream_log else 'log.npz')}, "
          f"{out / 'figure.png'}"
          + (f", {out / 'energy.png'}" if args.energy else "")
          + (f", {args.video} ({log.counters.get('video_frames', 0)} frames)"
             if args.video else "")
          + (f", {args.rerun} ({log.counters.get('rerun_frames', 0)} frames)"
             if args.rerun else ""))
    return 1 if metrics["fell"] and args.fail_on_fall else 0


def _summary(scenario: str, distributor: str, metrics: dict) -> str:
    """One line of the headline metrics."""
    c = metrics["com_rms_m"]
    inside = metrics["zmp_inside_fraction"]
    fell = f"fell={metrics['fell']}"
    if metrics["fell"] and metrics.get("fall_time_s") is not None:
        fell += f" ({metrics.get('fall_cause') or 'fall'} at {metrics['fall_time_s']:.2f} s)"
    if "steps" in metrics:  # a walk: no horizontal CoM reference, its x, y are the distance
        speed = metrics.get("mean_speed_mps")
        com = (f"CoM height RMS {c['z'] * 1e3:.1f} mm  {metrics['steps']} steps  mean speed "
               + ("n/a" if speed is None else f"{speed:.2f} m/s")
               + f" ({speed_window(metrics)})")
        crossing = metrics.get("leg_crossing_m")
        if crossing:  # a step through the other leg, which the plant lets pass
            com += (f"  feet crossed by up to {crossing * 1e3:.0f} mm for "
                    f"{metrics['legs_crossed_s']:.2f} s")
    else:
        com = f"CoM RMS x/y/z = {c['x'] * 1e3:.1f}/{c['y'] * 1e3:.1f}/{c['z'] * 1e3:.1f} mm"
    text = (f"{scenario}/{distributor}: {fell}  {com}  torso RMS = "
            f"{metrics['torso_rms_rad']:.4f} rad  ZMP inside "
            + ("n/a" if inside is None else f"{inside:.1%}"))
    loaded = metrics.get("feet_loaded_fraction")
    if loaded is not None and loaded < 0.995:  # the robot off the ground (a launch, a fall)
        text += f" of the {loaded:.1%} of ticks with the feet on the ground"
    lost = metrics.get("support_lost_s")
    if lost:  # a loaded support off the floor, uncommanded (docs/logs.md)
        text += f"  a loaded support off the ground for {lost:.3f} s"
    hands = {g: v for g, v in (metrics.get("load_share") or {}).items() if "hand" in g}
    share = sum(v["mean"] for v in hands.values())
    if share > 0.005:
        text += f"  hands carry {share:.0%} of the weight"
    swing = metrics.get("swing_rms_m")
    if swing:
        text += (f"  swing RMS x/y/z = {swing['x'] * 1e3:.1f}/{swing['y'] * 1e3:.1f}/"
                 f"{swing['z'] * 1e3:.1f} mm  slip {metrics['foot_slip_m'] * 1e3:.1f} mm")
    fallbacks = metrics.get("fallbacks") or 0
    if fallbacks:  # a distribution that failed: its forces were the fallback's
        text += (f"  {fallbacks} ticks on the fallback's forces "
                 f"({metrics.get('solver_failures', 0)} failed distributions)")
    inaccurate, relaxed = (metrics.get(k) or 0 for k in ("inaccurate_solves",
                                                          "wrench_relaxations"))
    if inaccurate or relaxed:  # applied answers that may miss the wrench (docs/logs.md)
        text += f"  {inaccurate} inaccurate and {relaxed} relaxed distributions"
    nonfinite = metrics.get("nonfinite_torques") or 0
    if nonfinite:  # a NaN state or NaN torques: the joints' damping alone
        text += f"  {nonfinite} non-finite ticks on damping alone"
    return (text + f"  tick median {metrics['tick_time_us']['median']:.0f} us  RTF "
            f"{metrics['real_time_factor']:.1f}")


def _grouped_number(text: str) -> str | None:
    """What a number written with Python's digit grouping (``1_0``, read as 10) is refused
    with, or None for text without it: every number the command line takes is checked so."""
    if "_" not in text:
        return None
    for kind in (int, float):
        try:
            value = kind(text)
        except ValueError:
            continue
        return (f"{text.strip()!r} is a number only with Python's digit grouping (read as "
                f"{value!r}); write it without underscores, e.g. ")
    return None


def _strict(kind: type) -> Callable[[str], float]:
    """argparse's ``type=float`` / ``type=int``, refusing digit grouping."""
    def parse(text: str):
        problem = _grouped_number(text)
        if problem:
            raise argparse.ArgumentTypeError(problem + text.strip().replace("_", ""))
        return kind(text)

    parse.__name__ = kind.__name__  # argparse's "invalid float value" names the type
    return parse


_STRICT_TYPES = {float: _strict(float), int: _strict(int)}


def _all_numbers(parts: list[str]) -> bool:
    """Whether every text of ``parts`` reads as a float."""
    try:
        [float(part) for part in parts]
    except ValueError:
        return False
    return True


def _parse_settings(items: list[str], flag: str = "--set",
                    example: str = "squat_amplitude_m=0") -> dict:
    """``KEY=VALUE`` overrides; values parsed as bool, int, float or left as text."""
    out: dict = {}
    for item in items:
        if "=" not in item:
            raise ConfigError(f"bad {flag} {item!r}; expected KEY=VALUE, e.g. {example}")
        key, text = item.split("=", 1)
        if not key.strip():
            raise ConfigError(f"bad {flag} {item!r}: no KEY before the '='; expected "
                              f"KEY=VALUE, e.g. {example}")
        value: object = text
        if text.lower() in ("true", "false"):
            value = text.lower() == "true"
        elif text.lower() == "none":
            value = None
        elif text.strip().startswith("["):  # a list, e.g. swc.swing_gains=[3000,60]
            try:
                value = json.loads(text)
            except ValueError:
                raise ConfigError(f"bad {flag} {item!r}: {text!r} is not a JSON list of "
                                  f"finite numbers, e.g. [3000, 60] (nan and inf are not "
                                  f"allowed)") from None
        elif text.strip().startswith("{"):  # options, e.g. swc.placement_options={"a": 1}
            try:
                value = json.loads(text)
            except ValueError:
                raise ConfigError(f"bad {flag} {item!r}: {text!r} is not a JSON object, e.g. "
                                  f'{{"brake_gain": 2}} (quote the names)') from None
        else:
            for kind in (int, float):
                try:
                    value = kind(text)
                    break
                except ValueError:
                    continue
            grouped = _grouped_number(text) if value is not text else None
            if grouped:  # Python's digit grouping: 1_0 is 10
                raise ConfigError(f"bad {flag} {item!r}: {grouped}{key.strip()}="
                                  f"{text.strip().replace('_', '')}")
            if value is text and "," in text and _all_numbers(text.split(",")):
                raise ConfigError(f"bad {flag} {item!r}: a list is written in brackets, "
                                  f"e.g. {key.strip()}=[{text}]")
        key = key.strip()
        if key in out and out[key] != value:
            raise ConfigError(f"{flag} {key} is given twice, as {out[key]!r} and {value!r}; "
                              f"give it once")
        out[key] = value
    return out


def _parse_variants(items: list[str], fixed: dict) -> tuple[tuple[tuple[str, object], ...], ...]:
    """``compare --vary KEY=VALUE`` items as a grid's variants: the values of one KEY are an
    axis, in the order given, and the axes of the KEYs cross (the first KEY's varies
    slowest); each value parsed as ``--set``'s (:func:`_parse_settings`). A ``ConfigError``
    for a KEY that ``--set`` (``fixed``) gives too, or a KEY=VALUE given twice."""
    axes: dict[str, list] = {}
    for item in items:
        (key, value), = _parse_settings([item], "--vary", "swc.placement=mirror").items()
        if key in fixed:
            raise ConfigError(f"--set and --vary both give {key}: --set gives every cell one "
                              f"value, --vary each cell one of its values; drop --set {key} "
                              f"and give each value as --vary {key}=VALUE (the --set one too, "
                              f"if it is to run)")
        values = axes.setdefault(key, [])
        if value in values:
            raise ConfigError(f"--vary {item.strip()} is given twice (as {key}="
                              f"{values[values.index(value)]!r} before); give each value of "
                              f"{key} once")
        values.append(value)
    return tuple(tuple(zip(axes, values, strict=True))
                 for values in itertools.product(*axes.values())) if axes else ()


def _distributor_options(args: argparse.Namespace) -> dict:
    """``--distributor-option KEY=VALUE`` items as keyword arguments."""
    return _parse_settings(args.distributor_option, "--distributor-option", "faces=8")


def _refuse_conflicting_force_terms(args: argparse.Namespace, scenario_opts: dict) -> None:
    """A ``ConfigError`` for flags of ``run`` that ask opposite things of the GAF: f_u = 0
    (``--gcomp-only``) with a CoM force term added, or the feedforward on and off at once."""
    if args.feedforward and scenario_opts.get("com_feedforward") is False:
        raise ConfigError("--feedforward and --set com_feedforward=false ask opposite things; "
                          "give one")
    if args.gcomp_only:
        added = [flag for flag, on in (
            ("--feedforward", args.feedforward),
            ("--set com_feedforward=true", scenario_opts.get("com_feedforward") is True),
            ("--com-integral-gain", args.com_integral_gain is not None)) if on]
        if added:
            raise ConfigError(f"--gcomp-only is gravity compensation and damping only "
                              f"(f_u = 0), but {' and '.join(added)} would add a CoM force term; "
                              f"drop one")


def _check_feedforward_setting(name: str) -> None:
    """A ``ConfigError`` for ``--feedforward`` on a scenario whose settings have no
    ``com_feedforward`` (the flag sets it), instead of an error naming a setting not given."""
    if _lacks_setting(name, "com_feedforward"):
        having = [n for n in scenarios.available() if not _lacks_setting(n, "com_feedforward")]
        raise ConfigError(f"--feedforward sets a scenario's com_feedforward (m c''_ref added to "
                          f"the GAF), which {name} does not have; scenarios that do: "
                          f"{', '.join(having)}. Drop --feedforward")


def _lacks_setting(name: str, setting: str) -> bool:
    """Whether scenario ``name``'s settings are a dataclass without the field ``setting``."""
    import dataclasses

    config = scenarios.make_scenario(name).config
    return dataclasses.is_dataclass(config) and setting not in {
        f.name for f in dataclasses.fields(config)}


def _remove_stale_log(out: Path, streamed: bool, energy: bool = False) -> None:
    """What an earlier run left in ``out`` that this one does not write (the other form of
    its log: ``log.npz`` beside a streamed ``series/``, or a streamed ``series/`` beside a
    new ``log.npz``; its ``energy.png`` when this run draws none), so that the directory
    holds one run."""
    import shutil

    if not energy:
        (out / "energy.png").unlink(missing_ok=True)
    if streamed:
        (out / "log.npz").unlink(missing_ok=True)
    elif (out / "series" / ROWS_FILE).is_file():  # a streamed log of qpforce's own
        shutil.rmtree(out / "series")


def _output_directory(path: str, flag: str = "--out") -> Path:
    """``path`` as a directory to write into (made later if missing); a ``ConfigError`` when a
    file stands where it or one of its parents should be, or for an empty path, which would
    write into the current directory (``flag``: the option it came from)."""
    if not path.strip():
        raise ConfigError(f"{flag} needs a directory to write into, got an empty path {path!r} "
                          f"(read as the current directory); give one, e.g. {flag} runs/mine, "
                          f"or {flag} . for the current directory")
    out = Path(path)
    problem = directory_problem(out)
    if problem is not None:
        raise ConfigError(f"{flag}: {str(out)!r} cannot be a directory, {problem}; give "
                          f"another path")
    return out


def _refuse_empty_file(path: str | None, flag: str, what: str, example: str,
                       without: str) -> None:
    """A ``ConfigError`` for an empty file path given to ``flag`` (``what``: what it would
    hold; ``without``: what leaving ``flag`` out does), which would otherwise be read as the
    current directory or taken as not given."""
    if path is not None and not path.strip():
        raise ConfigError(f"{flag} needs a file to write {what} into, got an empty path "
                          f"{path!r}; give one, e.g. {flag} {example}, or leave {flag} out "
                          f"{without}")


def _read_json(path: str, option: str):
    """The JSON file ``path`` names; a ``ConfigError`` if it is missing or not JSON."""
    try:
        return json.loads(Path(path).read_text())
    except OSError as exc:
        raise ConfigError(f"{option}: cannot read {path!r} ({exc.strerror or exc})") from None
    except ValueError as exc:
        raise ConfigError(f"{option}: {path!r} is not JSON ({exc})") from None


def _split_names(text: str, option: str) -> tuple[str, ...]:
    """'pinv, qp-pyramid/daqp' -> ('pinv', 'qp-pyramid/daqp'): comma-separated names; a
    ``ConfigError`` naming ``option`` for a list without a name or with one twice."""
    names = tuple(name.strip() for name in text.split(",") if name.strip())
    if not names:
        raise ConfigError(f"{option} needs at least one name (comma-separated), got {text!r}")
    refuse_repeats(option, names)
    return names


def _cmd_distributors(args: argparse.Namespace) -> int:
    from .solvers.backends import available_backends, install_hint

    for entry in solvers.entries():
        print(f"{entry.name:<16} {entry.description}")
        if args.verbose:
            opts = ", ".join(f"{k}={v!r}" for k, v in entry.options.items())
            print(f"{'':<16} options: {opts or 'none'}")
        if "solver" not in entry.options:  # no backend to choose (pinv, a user's own)
            continue
        backends = available_backends(cones=entry.name == "socp-cone")
        for backend, ok in backends.items():
            state = "available" if ok else f"not installed ({install_hint(backend)})"
            print(f"  {entry.name + '/' + backend:<40} {state}")
    return 0


def _cmd_strategies(_: argparse.Namespace) -> int:
    from .control.placement import placement_registry
    from .control.torso_reference import torso_reference_registry

    for registry, field in ((placement_registry(), "placement"),
                            (torso_reference_registry(), "torso")):
        print(f"{registry.kind}s (--set swc.{field}=NAME, options --set "
              f"'swc.{field}_options={{\"OPTION\": VALUE}}'):")
        for name in registry.available():
            print(f"  {name:<16} {registry.summary(name)}")
            options = ", ".join(f"{k}={v!r}" for k, v in registry.defaults(name).items())
            print(f"  {'':<16} options: {options or 'none'}")
    return 0


def _cmd_scenarios(_: argparse.Namespace) -> int:
    for entry in scenarios.entries():
        print(f"{entry.name:<16} {entry.description}")
    return 0


def _cmd_bench(args: argparse.Namespace) -> int:
    from .comparisons.bench import DEFAULT_DISTRIBUTORS, format_table, run_bench, write_json

    names = list(_split_names(args.distributors, "--distributors")) \
        if args.distributors is not None else list(DEFAULT_DISTRIBUTORS)
    if args.json is not None:  # refused before the minutes of timing, not after
        _refuse_empty_file(args.json, "--json", "the results", "bench.json",
                           "to print them only")
        check_output_path(args.json, "--json", "", "bench.json")
    result = run_bench(names, args.problems, args.duration, args.robot,
                       with_yardstick=not args.no_yardstick, loop=not args.no_loop,
                       progress=True, rounds=args.rounds)
    print(format_table(result))
    if args.json is not None:
        write_json(result, args.json)
        print(f"wrote {args.json}")
    return 0


def _cmd_compare(args: argparse.Namespace) -> int:
    from .comparisons import Grid, report, run

    if args.mu is not None and not args.mu.strip():
        raise ConfigError("--mu needs at least one friction coefficient or 'model', e.g. "
                          "--mu 0.5,model; got ''")
    mus = tuple(None if m.strip() in ("", "model") else _float_list("--mu", m, "0.5,model")[0]
                for m in args.mu.split(",")) if args.mu else (None,)
    # the model's friction by the name the user gives it (an empty entry is the model's too)
    refuse_repeats("--mu", tuple("model" if mu is None else mu for mu in mus),
                   " (an empty entry is the model's friction as well)" if "" in
                   [m.strip() for m in (args.mu or "").split(",")] else "")
    if args.seeds < 1:
        raise ConfigError(f"--seeds is how many seeds to run (0..N-1, seed 0 the nominal "
                          f"run): give N >= 1, got {args.seeds}")
    pushes = tuple(Push.parse(p) for p in args.push) or (None,)
    gains = args.gains or (robots.get_spec(args.robot).gain_preset if args.robot else "paper")
    _output_directory(args.out)
    settings = _parse_settings(args.set)
    grid = Grid(_split_names(args.scenarios, "--scenarios"),
                _split_names(args.distributors, "--distributors"),
                tuple(range(args.seeds)), mus, pushes, args.duration, gains, args.robot,
                conditions=args.conditions, settings=settings,
                distributor_options=_distributor_options(args),
                variants=_parse_variants(args.vary, settings))
    robot = robots.load(args.robot) if args.robot else None
    for name, cell_settings in itertools.product(grid.scenarios, grid.cell_settings()):
        # fail fast on a typo, before any cell runs
        scenario = scenarios.make_scenario(name, **dict(cell_settings))
        if robot is not None:  # and on a robot the scenario cannot stand (e.g. no hands)
            scenario.initial_state(robot)
        if "tsid" in grid.distributors:  # and on cells the TSID baseline cannot run
            from .comparisons.tsid_baseline import check_tsid_scenario

            check_tsid_scenario(scenario)
    if "tsid" in grid.distributors and grid.conditions != "realistic":
        raise ConfigError(f"the TSID baseline runs on the realistic plant only, not "
                          f"{grid.conditions!r}: drop tsid or --conditions")
    results = run(grid, args.out, jobs=args.jobs, engine=args.engine,
                  rerun_errors=args.rerun_errors)
    print(f"{len(results.rows)} cells ({results.ran} run, {results.skipped} already done); "
          f"table: {results.table_path()}")
    if not args.no_report:
        md, html_path = report(results)
        print(f"report: {md}, {html_path}")
    failed = sum(row.get("status") == "error" for row in results.rows)
    if failed:
        print(f"{failed} of {len(results.rows)} cells failed (their errors are in the table; "
              f"--rerun-errors runs them again)", file=sys.stderr)
    return 1 if failed else 0


def _cmd_push_study(args: argparse.Namespace) -> int:
    from .comparisons.push_study import format_table, run_push_study

    _output_directory(args.out)
    forces = _float_list("--forces", args.forces, distinct=True)
    if forces:  # a survival grid: the bisection's settings have nothing to do
        given = [flag for flag, value in (("--max-force", args.max_force),
                                          ("--resolution", args.resolution))
                 if value is not None]
        if given:
            raise ConfigError(f"{' and '.join(given)} set the bisection, which --forces "
                              f"replaces by a survival grid: drop {' and '.join(given)} or "
                              f"--forces")
    bisection = {key: value for key, value in (("max_force_N", args.max_force),
                                               ("resolution_N", args.resolution))
                 if value is not None}
    settings = _parse_settings(args.set)
    robot = args.robot or scenarios.make_scenario(args.scenario, **settings).default_robot
    gains = args.gains or robots.get_spec(robot).gain_preset
    study = PushStudy(args.scenario, _split_names(args.distributors, "--distributors"),
                      args.directions, push_time_s=args.push_time,
                      push_duration_s=args.push_duration, settle_s=args.settle,
                      gains=gains, robot=robot, **bisection,
                      settings=tuple(settings.items()),
                      forces_N=forces,
                      push_times_s=_float_list("--push-times", args.push_times, "5.0,5.1",
                                                distinct=True),
                      jobs=args.jobs,
                      conditions=args.conditions,
                      distributor_options=tuple(_distributor_options(args).items()),
                      plant=tuple(_parse_settings(args.plant, "--plant", "slope_deg=5").items()),
                      plant_mass_scale=args.plant_mass_scale, criterion=args.criterion,
                      mu=args.mu)
    result = run_push_study(study, args.out)
    print(format_table(result))
    print(f"wrote {Path(args.out) / 'push_study.json'}, {Path(args.out) / 'push_study.png'}")
    return 0


def _cmd_robustness(args: argparse.Namespace) -> int:
    from .comparisons.robustness import (
        FAULTS,
        SCENARIOS,
        format_table,
        merge_results,
        run_study,
        write,
    )

    def names(text: str | None, default: dict | tuple, option: str) -> tuple[str, ...]:
        return tuple(default) if text is None else _split_names(text, option)

    _output_directory(args.out)
    if args.merge:
        sweep = [flag for flag, value in (
            ("--faults", args.faults), ("--scenarios", args.scenarios),
            ("--distributors", args.distributors), ("--set", args.set or None),
            ("--duration-scale", args.duration_scale), ("--jobs", args.jobs))
            if value is not None]
        if sweep:
            raise ConfigError(f"--merge only merges the studies' robustness.json, it runs "
                              f"nothing: {' and '.join(sweep)} would be ignored; drop "
                              f"{' and '.join(sweep)}, or run the sweep without --merge")
        result = merge_results([_read_json(p, "--merge") for p in args.merge], args.merge)
    else:
        study = RobustnessStudy(names(args.faults, FAULTS, "--faults"),
                                names(args.scenarios, SCENARIOS, "--scenarios"),
                                names(args.distributors, RobustnessStudy.distributors,
                                      "--distributors"),
                                RobustnessStudy.duration_scale if args.duration_scale is None
                                else args.duration_scale,
                                os.cpu_count() or 1 if args.jobs is None else args.jobs,
                                tuple(_parse_settings(args.set).items()))
        result = run_study(study, progress=not args.quiet)
    paths = write(result, Path(args.out))
    print(format_table(result))
    print("wrote " + ", ".join(str(p) for p in paths))
    return 0


def _cmd_robot_check(args: argparse.Namespace) -> int:
    from .robots.check import check_robot

    report = check_robot(robots.load(args.robot))
    print(report.format())
    return 0 if report.ok else 1


def _cmd_robot_init(args: argparse.Namespace) -> int:
    from .robots.init import init_description

    _refuse_empty_file(args.out, "--out", "the description", "robot.qpforce.toml",
                       f"for {Path(args.urdf).with_suffix('.qpforce.toml')}")
    out = Path(args.out) if args.out is not None else Path(args.urdf).with_suffix(".qpforce.toml")
    out = init_description(args.urdf, out, overwrite=args.force)
    print(out.read_text())
    print(f"wrote {out}; review it, then: qpforce robot check {out}")
    return 0


def _float_list(option: str, text: str | None, example: str = "1000,1500",
                distinct: bool = False) -> tuple[float, ...]:
    """'1000,1500' -> (1000.0, 1500.0); None (the option not given) -> (); ``distinct``: a
    value given twice is refused."""
    if text is None:
        return ()
    grouped = next((g for x in text.split(",") if (g := _grouped_number(x))), None)
    if grouped:
        raise ConfigError(f"{option}: {grouped}{option} {text.replace('_', '')}")
    try:
        values = tuple(float(x) for x in text.split(","))
    except ValueError:
        raise ConfigError(f"{option} takes comma-separated numbers, e.g. {option} {example}; "
                          f"got {text!r}") from None
    if distinct:
        refuse_repeats(option, values)
    return values


def _add_conditions(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--conditions", default="realistic",
                        choices=plant_conditions.available(),
                        help="simulation conditions: realistic (the shipped model: joint ranges, "
                             "torque limits, MuJoCo contacts), paper (Sec. V-A: no joint or "
                             "torque limits, spring-damper sole corners without slip; --mu "
                             "bounds their friction), or the realistic plant without its "
                             "torque limits (ideal-motors), joint ranges (no-joint-limits) or "
                             "both (unlimited)")


class _DefaultsFormatter(argparse.HelpFormatter):
    """Help that shows each option's default, unless it has none worth showing."""

    def _get_help_string(self, action: argparse.Action) -> str:
        text = action.help or ""
        if "default" in text or action.default in (None, [], False, argparse.SUPPRESS) \
                or not action.option_strings:
            return text
        return f"{text} (default: {action.default})"


def _scenario_durations() -> str:
    """The registered scenarios' default durations, for --duration's help; a scenario that
    cannot be built without settings (a plugin's) is listed without one instead of stopping
    every command."""
    durations = []
    for name in scenarios.available():
        try:
            durations.append(f"{name} {scenarios.make_scenario(name).default_duration_s:g} s")
        except Exception:  # noqa: BLE001 - its own run reports what is wrong with it
            durations.append(f"{name} (its own)")
    return ", ".join(durations)


class _StoreOnce(argparse._StoreAction):
    """An option's value, refused when the option is given twice (argparse would keep the
    last one without a word: ``--duration 5 --duration 10`` ran 10 s)."""

    def __call__(self, parser, namespace, values, option_string=None):
        given = namespace.__dict__.setdefault(_GIVEN, set())
        if option_string is not None and self.dest in given:
            parser.error(f"{'/'.join(self.option_strings)} given twice: give it once (the "
                         f"options that add up, such as --set and --push, may repeat)")
        given.add(self.dest)
        super().__call__(parser, namespace, values, option_string)


_GIVEN = "_qpforce_options_given"


class _Parser(argparse.ArgumentParser):
    """The CLI's parser (and its subcommands'): an option that takes one value is refused
    when repeated."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self.register("action", None, _StoreOnce)
        self.register("action", "store", _StoreOnce)

    def add_argument(self, *args, **kwargs):
        kind = kwargs.get("type")
        if kind in _STRICT_TYPES:  # no digit grouping: --duration 1_0 was 10 s
            kwargs["type"] = _STRICT_TYPES[kind]
        return super().add_argument(*args, **kwargs)

    def error(self, message: str):
        if "unrecognized arguments" in message and "--plugin" in message:
            message += ("; --plugin goes before the command, e.g. qpforce --plugin "
                        "my_plugin.py run ...")
        super().error(message)


def _subcommand(sub, name: str, help: str) -> argparse.ArgumentParser:
    """A subcommand whose help shows the defaults."""
    return sub.add_parser(name, help=help, formatter_class=_DefaultsFormatter)


def _robot_help(default: str) -> str:
    """The --robot option's help: the shipped robots or a description file, and the default."""
    return (f"one of: {', '.join(robots.available())}, or a robot description (ROBOT.toml, or "
            f"ROBOT.xml/.urdf with ROBOT.qpforce.toml beside it); default: {default}")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(  # no abbreviations: --plug would parse, but load no plugin
        prog="qpforce", description="Passivity-based full-body force control (Hyon & Cheng 2006)",
        allow_abbrev=False)
    parser.add_argument("--plugin", action="append", default=[], metavar="MODULE_OR_FILE",
                        help="import a plugin first, a module name or a .py file, whose import "
                             "registers distributors, scenarios, robots or SWC strategies "
                             "(repeatable; before the command; docs/extending.md)")
    sub = parser.add_subparsers(dest="command", required=True)
    run = _subcommand(sub, "run",
                      help="run a paper scenario in MuJoCo; writes metrics, log, figure")
    run.add_argument("scenario", help=f"one of: {', '.join(scenarios.available())}")
    run.add_argument("--distributor", default="pinv",
                     help="contact-force distributor: pinv, qp-unilateral, qp-pyramid, "
                          "socp-cone, optionally /BACKEND (e.g. qp-pyramid/proxqp); see "
                          "'qpforce distributors'")
    run.add_argument("--distributor-option", action="append", default=[], metavar="KEY=VALUE",
                     help="distributor option, e.g. faces=8, pyramid=outer, torque_limits=true")
    run.add_argument("--robot", default=None, help=_robot_help("the scenario's robot (model1 "
                                                               "for the paper's)"))
    run.add_argument("--gains", default=None, choices=sorted(GAIN_PRESETS),
                     help="gain preset: the paper's (Sec. V-A) or stiffer horizontal CoM gains "
                          "(default: the robot's, paper unless its description names another)")
    run.add_argument("--duration", type=float, default=None,
                     help=f"simulated time [s] (default: the scenario's: {_scenario_durations()})")
    run.add_argument("--push", action="append", default=[], metavar="T:FX,FY,FZ:DUR",
                     help="push on the floating base (the pelvis): start [s], force [N] (world), "
                          "duration [s]")
    run.add_argument("--plant-mass-scale", type=float, default=1.0,
                     help="scale every body mass of the simulated plant only")
    run.add_argument("--mu", type=float, default=None,
                     help="ground friction (plant and controller)")
    run.add_argument("--friction-margin", type=float, default=None, metavar="F",
                     help="give the distributor F * mu (0 < F <= 1; default 1)")
    run.add_argument("--com-integral-gain", default=None, metavar="KX,KY,KZ",
                     help="an integral term on the CoM error [N/(m s)] per axis, e.g. 0,0,5000 "
                          "against a plant heavier or lighter than the model (default: none)")
    run.add_argument("--no-base-attitude", action="store_true",
                     help="switch off the base roll/pitch term (paper-pure)")
    run.add_argument("--feedforward", action="store_true",
                     help="add the reference CoM acceleration m c''_ref to the GAF")
    run.add_argument("--gcomp-only", action="store_true",
                     help="gravity compensation and damping only (f_u = 0, no attitude terms)")
    run.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                     help="override a scenario setting, e.g. --set squat_amplitude_m=0")
    run.add_argument("--fault", action="append", default=[], metavar="KEY=VALUE",
                     help="inject a fault between plant and controller, e.g. latency_ticks=5, "
                          "joint_position_noise_rad=0.001, base_attitude_noise_rad=0.002, "
                          "torque_noise_Nm=1, actuator_bandwidth_hz=50, seed=1 "
                          "(qpforce.sim.faults.Faults)")
    run.add_argument("--plant", action="append", default=[], metavar="KEY=VALUE",
                     help="make the plant differ from the controller's model or flat ground, "
                          "e.g. slope_deg=5, step_height_m=-0.01, step_x_m=0.5, "
                          "friction_patch_mu=0.3, ground_time_constant_s=0.02, "
                          "com_offset_m=[0.03,0,0], inertia_scale=1.5 "
                          "(qpforce.sim.variations.PlantVariation)")
    run.add_argument("--controller-latency-s", type=float, default=None, metavar="S",
                     help="the latency the controller expects [s] (limits the base attitude "
                          "PD), shorter than the run; default: the injected latency_ticks x "
                          "the time step")
    run.add_argument("--energy", action="store_true",
                     help="also plot the passivity budget (meaningful with fixed references)")
    run.add_argument("--out", default="runs/latest", help="output directory")
    run.add_argument("--stream-log", action="store_true",
                     help="write the log's series to OUT/series/*.npy as the run goes instead of "
                          "holding them in memory (long runs; no log.npz then)")
    run.add_argument("--video", default=None, metavar="FILE.mp4",
                     help="render an offscreen H.264 video (.mp4, .m4v, .mkv or .mov) with "
                          "CoM, ZMP and contact-force markers (MUJOCO_GL=egl or osmesa; pip "
                          "install 'qpforce[video]')")
    run.add_argument("--rerun", default=None, metavar="FILE.rrd",
                     help="log the run to a Rerun recording: bodies, CoM, ZMPs, contact forces, "
                          "pushes, metrics (pip install 'qpforce[rerun]'; open: rerun FILE.rrd)")
    run.add_argument("--rerun-viewer", action="store_true",
                     help="log the run live to a spawned Rerun viewer (needs a display)")
    run.add_argument("--video-size", default=None, metavar="WxH",
                     help=f"video frame size (with --video; default {DEFAULT_VIDEO_SIZE})")
    run.add_argument("--video-fps", type=int, default=None,
                     help=f"video frames per simulated s, at most {MAX_FPS} (one per control "
                          f"tick; with --video; default {DEFAULT_VIDEO_FPS})")
    run.add_argument("--viewer", action="store_true",
                     help="show the run in MuJoCo's interactive viewer (needs a display)")
    run.add_argument("--quiet", action="store_true", help="no progress output")
    run.add_argument("--fail-on-fall", action="store_true", help="exit 1 if the robot fell")
    _add_conditions(run)
    run.set_defaults(func=_cmd_run)
    d = _subcommand(sub, "distributors", help="list the distributors (formulation/backend)")
    d.add_argument("--verbose", action="store_true", help="also list each one's options")
    d.set_defaults(func=_cmd_distributors)
    st = _subcommand(sub, "strategies", help="list SWC's foot placement laws and torso "
                                               "reference rules, with their options")
    st.set_defaults(func=_cmd_strategies)
    s = _subcommand(sub, "scenarios", help="list the scenarios")
    s.set_defaults(func=_cmd_scenarios)
    b = _subcommand(sub, "bench", help="distributor solve times on recorded problems; the tick")
    b.add_argument("--distributors", default=None,
                   help="comma-separated names (default: pinv and the QP/SOCP fast paths)")
    b.add_argument("--problems", default="squat", choices=["squat", "random"],
                   help="problem sequence: recorded from a squat run, or random wrenches")
    b.add_argument("--robot", default="model1", help="robot of the recorded problems")
    b.add_argument("--duration", type=float, default=3.0,
                   help="seconds of squat to record (x 1000 problems)")
    b.add_argument("--no-yardstick", action="store_true",
                   help="skip the qpsolvers.solve_qp comparison")
    b.add_argument("--no-loop", action="store_true", help="skip the closed-loop tick timing")
    b.add_argument("--rounds", type=int, default=1,
                   help="repeat the measurement; the ratios are the medians over the rounds")
    b.add_argument("--json", default=None,
                   help="write the results to this JSON file (its missing folders made)")
    b.set_defaults(func=_cmd_bench)
    c = _subcommand(sub, "compare", help="scenarios x distributors grid, results table, report")
    c.add_argument("--scenarios", default="squat,reach", help="comma-separated scenario names")
    c.add_argument("--distributors", default="pinv,qp-pyramid/proxqp,socp-cone",
                   help="comma-separated distributors ('tsid' for the TSID baseline)")
    c.add_argument("--seeds", type=int, default=1, help="seeds 0..N-1 (0 is nominal)")
    c.add_argument("--mu", default=None,
                   help="comma-separated ground frictions ('model': the robot's own, Model "
                        "I's 1.0; under --conditions paper no friction bound)")
    c.add_argument("--push", action="append", default=[], metavar="T:FX,FY,FZ:DUR",
                   help="push sweep: one grid axis value per --push")
    c.add_argument("--duration", type=float, default=None, help="override every duration [s]")
    c.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="a setting of every scenario, e.g. --set swc.placement=capture-point "
                        "(the cells are keyed by it)")
    c.add_argument("--vary", action="append", default=[], metavar="KEY=VALUE",
                   help="a setting axis: each value of a KEY runs in cells of its own, "
                        "different KEYs cross, e.g. --vary swc.placement=mirror --vary "
                        "swc.placement=capture-point")
    c.add_argument("--distributor-option", action="append", default=[], metavar="KEY=VALUE",
                   help="an option of every distributor, e.g. moment_scale_m=0.8")
    c.add_argument("--gains", default=None, choices=sorted(GAIN_PRESETS),
                   help="gain preset (default: the robot's, paper unless its description "
                        "names another)")
    c.add_argument("--out", default="runs/compare", help="output directory (resumable)")
    c.add_argument("--robot", default=None,
                   help="robot of every cell: " + _robot_help("each scenario's own robot"))
    c.add_argument("--jobs", type=int, default=1,
                   help="cells at once (1 keeps the timing fair; more distorts it)")
    c.add_argument("--engine", default="local", choices=["local", "ray"],
                   help="local processes, or Ray (pip install 'qpforce[ray]')")
    c.add_argument("--rerun-errors", action="store_true",
                   help="run cells that raised again (the command exits 1 while any cell of "
                        "the grid has an error)")
    c.add_argument("--no-report", action="store_true", help="only the results table")
    _add_conditions(c)
    c.set_defaults(func=_cmd_compare)
    ps = _subcommand(sub, "push-study", help="largest push survived against direction (polar)")
    ps.add_argument("--scenario", default="squat", help="scenario to push")
    ps.add_argument("--distributors", default="pinv,qp-pyramid/daqp",
                    help="comma-separated distributor names")
    ps.add_argument("--directions", type=int, default=8,
                    help="push directions, evenly spaced from +x")
    ps.add_argument("--max-force", type=float, default=None,
                    help=f"the bisection's upper bound [N] (default {PushStudy.max_force_N:g})")
    ps.add_argument("--push-time", type=float, default=3.0, help="push start [s]")
    ps.add_argument("--push-duration", type=float, default=0.1, help="[s]")
    ps.add_argument("--settle", type=float, default=3.0, help="time after the push [s]")
    ps.add_argument("--resolution", type=float, default=None,
                    help=f"the bisection's resolution [N] (default {PushStudy.resolution_N:g})")
    ps.add_argument("--robot", default=None, help=_robot_help("the scenario's robot (model1 "
                                                              "for the paper's)"))
    ps.add_argument("--gains", default=None, choices=sorted(GAIN_PRESETS),
                    help="gain preset (default: the robot's, paper unless its description "
                         "names another)")
    ps.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="scenario setting, e.g. --set speed_mps=0.5 --set pushes=none")
    ps.add_argument("--plant", action="append", default=[], metavar="KEY=VALUE",
                    help="every run on a plant off the controller's model or flat ground, e.g. "
                         "com_offset_m=[0.05,0,0] (qpforce.sim.variations.PlantVariation)")
    ps.add_argument("--plant-mass-scale", type=float, default=1.0,
                    help="scale every body mass of the simulated plant only")
    ps.add_argument("--forces", metavar="N,N,...",
                    help="survival grid instead of bisection: these magnitudes [N], each run at "
                         "every --push-times; the table gives the fraction survived")
    ps.add_argument("--push-times", metavar="S,S,...",
                    help="push starts of the survival grid [s] (default: --push-time)")
    ps.add_argument("--jobs", type=int, default=os.cpu_count() or 1,
                    help="runs at once (processes; the runs time nothing, so every core)")
    ps.add_argument("--criterion", default="upright", choices=list(SURVIVAL_CRITERIA),
                    help="what counts as surviving: upright (no fall by the end) or uncrossed "
                         "(no fall, and the feet never crossed: no step through the other leg)")
    ps.add_argument("--out", default="runs/push-study", help="output directory")
    ps.add_argument("--distributor-option", action="append", default=[], metavar="KEY=VALUE",
                    help="an option given to every distributor of the study (each must "
                         "take it), e.g. --distributors qp-unilateral/daqp "
                         "--distributor-option moment_scale_m=0.8")
    ps.add_argument("--mu", type=float, default=None,
                    help="ground friction (plant and controller; default: the model's, and "
                         "none on the paper's corner ground)")
    _add_conditions(ps)
    ps.set_defaults(func=_cmd_push_study)
    rb = _subcommand(sub, "robustness",
                     help="survival and tracking per fault x level x distributor x scenario")
    rb.add_argument("--faults", default=None, metavar="NAME,...",
                    help="faults to sweep (default: all; see qpforce.comparisons.robustness."
                         "FAULTS: latency, encoder-noise, attitude-noise, gyro-noise, "
                         "torque-noise, actuator-lag, contact-dropout, mass-heavy, mass-light, "
                         "com-offset, inertia, slope, step-down, step-up, friction-patch, "
                         "soft-ground)")
    rb.add_argument("--scenarios", default=None, metavar="NAME,...",
                    help="squat, reach, walk (0.5 m/s), table-lean (default: all)")
    rb.add_argument("--distributors", default=None,
                    help=f"comma-separated distributor names (default: "
                         f"{','.join(RobustnessStudy.distributors)})")
    rb.add_argument("--duration-scale", type=float, default=None,
                    help=f"shorten every run by this factor, in (0, 1] (a quick look; "
                         f"default: {RobustnessStudy.duration_scale:g})")
    rb.add_argument("--jobs", type=int, default=None,
                    help="chains at once (processes; the runs time nothing; default: every "
                         "core)")
    rb.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="a setting of every swept scenario, e.g. --scenarios walk --set "
                         "swc.torso=world")
    rb.add_argument("--out", default="runs/robustness", help="output directory")
    rb.add_argument("--quiet", action="store_true", help="no progress bar")
    rb.add_argument("--merge", nargs="+", metavar="JSON", default=None,
                    help="instead of running: one table and figure from several studies' "
                         "robustness.json (e.g. one distributor each)")
    rb.set_defaults(func=_cmd_robustness)
    rc = _subcommand(sub, "robot", help="robot descriptions: check one, draft one")
    rc_sub = rc.add_subparsers(dest="robot_command", required=True)
    check = _subcommand(rc_sub, "check", help="mass, heights, joint-limit margins of the "
                        "standing and squat postures, torso axes, sole corners; exit 1 on errors")
    check.add_argument("robot", help="a robot name or description (ROBOT.toml, or ROBOT.xml/"
                                     ".urdf with ROBOT.qpforce.toml beside it)")
    check.set_defaults(func=_cmd_robot_check)
    init = _subcommand(rc_sub, "init", help="draft a description from a URDF (feet from the "
                       "lowest geometry, sagittal joints from their axes, torso from the tree)")
    init.add_argument("urdf", help="the robot's URDF, as published (package:// meshes resolved)")
    init.add_argument("--out", default=None,
                      help="the description to write (default: URDF.qpforce.toml beside it)")
    init.add_argument("--force", action="store_true",
                      help="replace a description that exists (refused otherwise)")
    init.set_defaults(func=_cmd_robot_init)
    return parser


_NEGATIVE_VALUE = re.compile(r"^-[\d.]")


def _value_options(parser: argparse.ArgumentParser) -> set[str]:
    """The long options of ``parser`` and its subcommands that take a value."""
    out: set[str] = set()
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sub in action.choices.values():
                out |= _value_options(sub)
        elif action.option_strings and action.nargs != 0:
            out |= {o for o in action.option_strings if o.startswith("--")}
    return out


def _attach_negative_values(argv: list[str], options: set[str]) -> list[str]:
    """``--push -1:100,0,0:0.1`` as ``--push=-1:100,0,0:0.1``: argparse takes a value that
    starts with '-' and is not a plain number for an option, and says "expected one
    argument" instead of what is wrong with the value."""
    out: list[str] = []
    i = 0
    while i < len(argv):
        token = argv[i]
        if token in options and i + 1 < len(argv) and _NEGATIVE_VALUE.match(argv[i + 1]):
            out.append(f"{token}={argv[i + 1]}")
            i += 2
            continue
        out.append(token)
        i += 1
    return out


def _leading_plugins(argv: list[str]) -> list[str]:
    """The ``--plugin`` values before the command (``qpforce --plugin X run ...``), read
    before the parser is built, so that what the plugins register is in its choices."""
    plugins, i = [], 0
    if argv and argv[0].startswith("--p") and argv[0].split("=")[0] != "--plugin" \
            and "--plugin".startswith(argv[0].split("=")[0]):
        raise ConfigError(f"unknown option {argv[0].split('=')[0]}: the option before the "
                          f"command is --plugin, written out (e.g. qpforce --plugin "
                          f"my_plugin.py run ...)")
    while i < len(argv) and argv[i].startswith("--plugin"):
        if argv[i] == "--plugin" and i + 1 < len(argv):
            plugins.append(argv[i + 1])
            i += 2
        elif argv[i].startswith("--plugin="):
            plugins.append(argv[i].split("=", 1)[1])
            i += 1
        else:
            break
    return plugins


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    formatwarning = warnings.formatwarning
    warnings.formatwarning = _format_warning  # one line, as the errors are (a plugin's too)
    try:
        plugins.load_entry_point_plugins()
        for plugin in _leading_plugins(argv):
            plugins.load_plugin(plugin)
        parser = build_parser()
        args = parser.parse_args(_attach_negative_values(argv, _value_options(parser)))
        args.__dict__.pop(_GIVEN, None)
        return int(args.func(args))
    except QPForceError as exc:
        print(f"qpforce: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:  # Ctrl-C: said as the errors are, not as a traceback
        print(f"{_own_line()}qpforce: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # the output's reader left (e.g. "| head -1"): not an error
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())  # no second error when Python flushes stdout
        return 0
    finally:
        warnings.formatwarning = formatwarning


def _format_warning(message, category, filename, lineno, line=None) -> str:
    """A warning as the command line shows it: ``qpforce: warning: ...`` on one line, not
    Python's file, line number and source line of the library's call; on a line of its own
    when a progress bar is being drawn."""
    return f"{_own_line()}qpforce: warning: {message}\n"


def _own_line() -> str:
    """A line break when a progress bar is being drawn (what follows starts a line of its
    own), else nothing."""
    from .sim.progress import bar_on_screen

    return "\n" if bar_on_screen() else ""


if __name__ == "__main__":
    sys.exit(main())
