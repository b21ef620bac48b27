"""Run the README's closed-loop scenarios and write their metrics without the timing keys.

    python scripts/snapshot_metrics.py OUT.json [--quick]
    python scripts/snapshot_metrics.py --compare BEFORE.json AFTER.json [--tol 1e-9]

A refactor proves itself by two snapshots, before and after, whose every non-timing number
agrees to ``--tol`` (relative). ``--quick`` shortens the runs (same scenarios, 3-6 s).
"""

from __future__ import annotations

import argparse
import json
import math
import sys

TIMING_KEYS = ("solve_time_us", "tick_time_us", "kinematics_time_us", "loop_time_us",
               "real_time_factor",
               "wall_time_s", "versions", "machine", "created")

RUNS = [  # (name, scenario, distributor, robot, duration_s, quick_duration_s, kwargs)
    ("squat_pinv", "squat", "pinv", "model1", 10.0, 3.0, {}),
    ("squat_qp-unilateral_proxqp", "squat", "qp-unilateral/proxqp", "model1", 10.0, 3.0, {}),
    ("squat_qp-pyramid_daqp", "squat", "qp-pyramid/daqp", "model1", 10.0, 3.0, {}),
    ("squat_socp-cone", "squat", "socp-cone", "model1", 10.0, 3.0, {}),
    ("reach_pinv", "reach", "pinv", "model1", 15.0, 6.0, {}),
    ("driven-walk_pinv", "driven-walk", "pinv", "model1", 25.0, 6.0, {}),
    ("driven-walk_qp-unilateral_daqp", "driven-walk", "qp-unilateral/daqp", "model1", 25.0,
     6.0, {}),
    ("driven-walk_paper_pinv", "driven-walk", "pinv", "model1", 25.0, 6.0,
     {"conditions": "paper"}),
    ("speed-walk_pinv", "speed-walk", "pinv", "model1", 12.0, 5.0, {}),
    ("table-lean_qp-pyramid_daqp", "table-lean", "qp-pyramid/daqp", "model2", 10.0, 4.0, {}),
    ("squat_model2_pinv", "squat", "pinv", "model2", 10.0, 3.0, {}),
    ("squat_g1_pinv", "squat", "pinv", "g1", 10.0, 3.0, {}),
]


def _strip(value):
    if isinstance(value, dict):
        return {k: _strip(v) for k, v in value.items() if k not in TIMING_KEYS}
    if isinstance(value, list):
        return [_strip(v) for v in value]
    return value


def snapshot(out_path: str, quick: bool) -> None:
    import qpforce
    from qpforce import metrics, robots, scenarios, solvers

    result = {}
    for name, scenario, distributor, robot_name, duration, quick_duration, kwargs in RUNS:
        try:
            robot = robots.load(robot_name)
        except qpforce.QPForceError as exc:  # e.g. the G1's optional package missing
            result[name] = {"skipped": str(exc)}
            continue
        log = qpforce.simulate(robot, scenarios.make_scenario(scenario),
                               solvers.make(distributor),
                               quick_duration if quick else duration, **kwargs)
        result[name] = _strip(json.loads(json.dumps(metrics.compute_metrics(log),
                                                    default=str)))
        print(f"{name}: fell={result[name].get('fell')}", file=sys.stderr)
    with open(out_path, "w") as f:
        json.dump(result, f, indent=1, sort_keys=True)


def _diff(a, b, path: str, tol: float, out: list[str]) -> None:
    if isinstance(a, dict) and isinstance(b, dict):
        for key in sorted(set(a) | set(b)):
            if key not in a or key not in b:
                out.append(f"{path}/{key}: only in {'after' if key in b else 'before'}")
            else:
                _diff(a[key], b[key], f"{path}/{key}", tol, out)
    elif isinstance(a, list) and isinstance(b, list) and len(a) == len(b):
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            _diff(x, y, f"{path}[{i}]", tol, out)
    elif isinstance(a, (int, float)) and isinstance(b, (int, float)) \
            and not isinstance(a, bool) and not isinstance(b, bool):
        if not (a == b or (math.isnan(a) and math.isnan(b))
                or abs(a - b) <= tol * max(abs(a), abs(b))):
            out.append(f"{path}: {a!r} -> {b!r}")
    elif a != b:
        out.append(f"{path}: {a!r} -> {b!r}")


def compare(before_path: str, after_path: str, tol: float) -> int:
    with open(before_path) as f:
        before = json.load(f)
    with open(after_path) as f:
        after = json.load(f)
    differences: list[str] = []
    _diff(before, after, "", tol, differences)
    for line in differences:
        print(line)
    print(f"{len(before)} runs, {len(differences)} differences beyond {tol:g}")
    return 1 if differences else 0


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("paths", nargs="+")
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--compare", action="store_true")
    parser.add_argument("--tol", type=float, default=1e-9)
    args = parser.parse_args()
    if args.compare:
        return compare(args.paths[0], args.paths[1], args.tol)
    snapshot(args.paths[0], args.quick)
    return 0


if __name__ == "__main__":
    sys.exit(main())
