"""Every distributor on random contact problems, checked by an independent computation.

    python scripts/crosscheck_distributors.py [--problems 500] [--seed 0]
        [--distributors pinv,qp-pyramid/daqp,socp-cone] [--json OUT.json]

Problems: 1-4 rectangular soles, flat, at several heights or tilted up to 69 deg; mu 0.1-1.5,
f_min 0 or 5 N; about 80 % ask for the wrench of forces inside 60 % of the inner 4-face
pyramid (feasible for every formulation; half of the flat ones by their ZMP), the others (+z
normals) for F_z < 0 or 1.5-3 mu F_z sideways. Checked by numpy code of its own (no qpforce
function): net force and moment summed from the forces, each constraint's residual in the
contact frame (t1 = world x on the contact plane), the distance to the optimum of the QP of
docs/distributors.md built here and solved by quadprog (the cone: a log barrier polished by
sequential QPs) with a KKT bound on its error, pinv's to eqs. 10, 11, 18. Exit code 1 if an
OPTIMAL answer misses its wrench (QPs: ``wrench_tolerance`` 1e-3 of |F|, the moment's of |F|
x 0.1 m; pinv 1e-8), an answer but FAILED violates a constraint by more than 1e-6 |F|, a
force is not finite or a distributor raises (but pinv's documented refusals on flat ground).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
import warnings
from collections.abc import Sequence

import numpy as np
import quadprog
from scipy.linalg import block_diag
from scipy.spatial import ConvexHull
from scipy.spatial.transform import Rotation

from qpforce import InvalidProblemError, ZMPOutsideSupportError, solvers
from qpforce.solvers import ContactProblem
from qpforce.solvers.backends import available_backends

WEIGHT, MOMENT_SCALE_M, MU_CAP = 1e4, 0.1, 1e3  # the formulation's defaults (docs)
QP_WRENCH_TOL, PINV_WRENCH_TOL = 1e-3, 1e-8  # fractions of |F| (moment: of |F| x 0.1 m)
CONSTRAINT_TOL = 1e-6  # of |F|: the tests' bound on the residuals (docs)
REFERENCE_TOL = 1e-6  # of |F|: the most an independent optimum may be off to be compared with
STATUSES = ("OPTIMAL", "RELAXED", "INACCURATE", "FAILED")


def default_distributors() -> list[str]:
    backends = [name for name, ok in available_backends().items() if ok]
    return ["pinv", *(f"{f}/{b}" for f in ("qp-unilateral", "qp-pyramid") for b in backends),
            "socp-cone"]


def frames(normals: np.ndarray) -> np.ndarray:
    """(alpha, 3, 3), columns t1, t2, n: t1 = world x on the contact plane (y if n ~ x)."""
    out = np.empty((len(normals), 3, 3))
    for j, n in enumerate(normals):
        seed = np.eye(3)[0 if abs(n[0]) < 0.9 else 1]
        t1 = (seed - seed @ n * n) / np.linalg.norm(seed - seed @ n * n)
        out[j] = np.column_stack([t1, np.cross(n, t1), n])
    return out


def random_problem(rng: np.random.Generator) -> dict:
    n_soles = int(rng.integers(1, 5))
    layout = "flat" if n_soles == 1 else str(rng.choice(["flat", "heights", "tilted"]))
    points, normals, ground = [], [], rng.uniform(-0.1, 0.1)
    for k in range(n_soles):
        lx, ly = rng.uniform(0.025, 0.15), rng.uniform(0.015, 0.075)
        corners = np.array([[lx, ly, 0], [lx, -ly, 0], [-lx, -ly, 0], [-lx, ly, 0]])
        rot = Rotation.from_rotvec([0, 0, rng.uniform(-np.pi, np.pi)]).as_matrix()
        centre = np.array([*rng.uniform(-0.4, 0.4, 2), ground])
        if layout != "flat" and k > 0:  # the first sole on the ground, the others above
            centre[2] += rng.uniform(0.05, 0.9)
        if layout == "tilted" and k > 0:
            axis = np.array([*rng.normal(size=2), 0.0])  # tilted 0.1-1.2 rad
            rot = Rotation.from_rotvec(axis / np.linalg.norm(axis) * rng.uniform(0.1, 1.2)
                                       ).as_matrix() @ rot
        points += [centre + rot @ c for c in corners]
        normals += [rot[:, 2]] * 4
    points, normals = np.array(points), np.array(normals)
    com = np.array([*points[:, :2].mean(0) + rng.uniform(-0.1, 0.1, 2),
                    points[:, 2].max() + rng.uniform(0.4, 1.0)])
    mu, fmin = float(rng.uniform(0.1, 1.5)), float(rng.choice([0.0, 0.0, 5.0]))
    feasible = layout == "tilted" or rng.uniform() < 0.75
    fn = rng.uniform(0, 1, len(points)) ** 2  # forces in 60 % of the inner 4-face pyramid
    fn = fmin + fn / fn.sum() * rng.uniform(50, 1500)
    ft = rng.uniform(-1, 1, (len(points), 2)) * 0.6 * mu * math.cos(math.pi / 4) * fn[:, None]
    forces = np.einsum("jik,jk->ji", frames(normals), np.column_stack([ft, fn]))
    force, moment = forces.sum(0), np.cross(points - com, forces).sum(0)
    if not feasible and rng.uniform() < 0.5:
        force[2] *= -rng.uniform(0.05, 1.0)
    elif not feasible:
        heading = rng.uniform(-np.pi, np.pi)
        force[:2] = rng.uniform(1.5, 3.0) * mu * force[2] * np.array([np.cos(heading),
                                                                       np.sin(heading)])
    kw = {"mu": mu, "min_normal_force_N": fmin,
          "normals_in_world": normals if layout == "tilted" else None}
    problem = ContactProblem(points, com, force, moment, **kw)
    if layout == "flat" and force[2] > 0 and rng.uniform() < 0.5:
        h = com[2] - ground
        zmp = com[:2] - np.array([h * force[0] + moment[1], h * force[1] - moment[0]]) / force[2]
        problem = ContactProblem(points, com, force, np.array([0, 0, moment[2]]), zmp, **kw)
    # its lazily computed properties now: no distributor is timed computing them
    _ = problem.contact_frames, problem.support_polygon, problem.moment, problem.zmp
    return {"problem": problem, "points": points, "normals": normals, "com": com,
            "force": force, "moment": moment, "mu": mu, "fmin": fmin, "layout": layout,
            "feasible": feasible, "ground": ground}


def wrench_matrix(points: np.ndarray, com: np.ndarray) -> np.ndarray:
    """G (6, 3 alpha): stacked forces -> (sum f, sum (p - c) x f), by cross products."""
    return np.array([np.concatenate([e, np.cross(p - com, e)]) for p in points
                     for e in np.eye(3)]).T


def closed_form(c: dict, project: bool = True) -> np.ndarray:
    """The paper's closed form (flat: eqs. 10-11 on the ZMP, eq. 18's yaw forces), its
    parallel-force form at several heights, the minimum-norm wrench when tilted."""
    pts, com, force, moment = c["points"], c["com"], c["force"], c["moment"]
    g = wrench_matrix(pts, com)
    if c["layout"] == "tilted":
        return (np.linalg.pinv(g) @ np.concatenate([force, moment])).reshape(-1, 3)
    if c["layout"] == "flat":
        if force[2] <= 0:
            return np.zeros_like(pts)
        h = com[2] - c["ground"]
        zmp = com[:2] - np.array([h * force[0] + moment[1], h * force[1] - moment[0]]) / force[2]
        hull = ConvexHull(pts[:, :2])
        if project and np.any(hull.equations[:, :2] @ zmp + hull.equations[:, 2] > 0):
            v = pts[hull.vertices, :2]  # outside: the nearest point of the polygon's edges
            zmp = min((a + np.clip((zmp - a) @ (b - a) / ((b - a) @ (b - a)), 0, 1) * (b - a)
                       for a, b in zip(v, np.roll(v, -1, axis=0), strict=True)),
                      key=lambda e: np.linalg.norm(zmp - e))
        az = np.vstack([pts[:, 0], pts[:, 1], np.ones(len(pts))])
        w = az.T @ np.linalg.solve(az @ az.T, np.array([*zmp, 1.0]))  # right pseudo-inverse
    else:
        a = np.vstack([np.ones(len(pts)), np.cross(pts - com, force)[:, :2].T])
        w = np.linalg.pinv(a) @ np.array([1.0, moment[0], moment[1]])
    forces = np.outer(w, force)
    rest = moment - np.cross(pts - com, forces).sum(0)
    if c["layout"] == "flat":  # eq. 18: the yaw moment alone
        rest[:2] = 0.0
    return forces + (np.linalg.pinv(g) @ np.concatenate([np.zeros(3), rest])).reshape(-1, 3)


def constraint_rows(c: dict, kind: str, turn: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Rows R x >= r in the contact frames: n . x >= f_min / s and, for the pyramid, the
    faces (cos t, sin t, -mu cos(pi / 4)) . x_local <= 0, t = k pi / 2; for the cone 8 faces
    (cos t, sin t, -mu), t = turn[j] + k pi / 4 (each holds on the whole cone)."""
    mu, n_pts = min(c["mu"], MU_CAP), len(c["points"])
    faces, mu_k = {"pyramid": (4, mu * math.cos(math.pi / 4)), "cone": (8, mu)}.get(kind, (0, 0))
    rows = np.zeros((n_pts * (1 + faces), 3 * n_pts))
    for j, fr in enumerate(frames(c["normals"])):
        angles = turn[j] + 2 * np.pi * np.arange(faces) / faces
        block = rows[j * (1 + faces):(j + 1) * (1 + faces), 3 * j:3 * j + 3]
        block[0] = fr[:, 2]
        block[1:] = mu_k * fr[:, 2] - np.outer(np.cos(angles), fr[:, 0]) \
            - np.outer(np.sin(angles), fr[:, 1])
    rhs = np.zeros(len(rows))
    rhs[::1 + faces] = c["fmin"] / max(np.linalg.norm(c["force"]), 1.0)
    return rows, rhs


def cone_barrier(h: np.ndarray, q: np.ndarray, mu: float, fmin: float
                 ) -> tuple[np.ndarray, np.ndarray]:
    """Near the minimum of 1/2 y'Hy - q'y on |(y_3j, y_3j+1)| <= mu y_3j+2, y_3j+2 >= fmin,
    and the cone's multipliers: a log barrier, Newton steps with backtracking, t = 1e-4..1e8
    (beyond, forces at the cone's apex make the Newton systems singular in floating point)."""
    n = len(q) // 3

    def merit(y: np.ndarray, t: float) -> float:
        g, z = mu * mu * y[2::3] ** 2 - y[0::3] ** 2 - y[1::3] ** 2, y[2::3] - fmin
        return math.inf if np.any(g <= 0) or np.any(z <= 0) else \
            t * (0.5 * y @ h @ y - q @ y) - np.log(g).sum() - np.log(z).sum()

    y = np.tile([0.0, 0.0, fmin + 1.0], n)
    for t in 10.0 ** np.arange(-4, 9):
        for _ in range(50):
            a, b, z = y[0::3], y[1::3], y[2::3]
            g = mu * mu * z * z - a * a - b * b
            dg = np.stack([-2 * a, -2 * b, 2 * mu * mu * z], 1)  # grad of g per point
            grad = t * (h @ y - q) - (dg / g[:, None]).reshape(-1)
            hess = t * h + block_diag(*(dg[:, :, None] * dg[:, None, :] / g[:, None, None] ** 2
                                        - np.diag([-2.0, -2.0, 2 * mu * mu]) / g[:, None, None]))
            grad[2::3] -= 1 / (z - fmin)
            hess[np.arange(2, 3 * n, 3), np.arange(2, 3 * n, 3)] += 1 / (z - fmin) ** 2
            step = -np.linalg.solve(hess, grad)
            if -step @ grad < 1e-8:
                break
            alpha, now = 1.0, merit(y, t)
            while alpha > 1e-9 and not merit(y + alpha * step, t) <= now + alpha * step @ grad / 4:
                alpha /= 2
            y = y + alpha * step
    g = mu * mu * y[2::3] ** 2 - y[0::3] ** 2 - y[1::3] ** 2
    return y, 2 * mu * y[2::3] / (t * g)


def independent_optimum(c: dict, kind: str) -> tuple[np.ndarray, float]:
    """min 1/2 w |W_r (A x - b)|^2 + 1/2 |x - x_ref|^2 s.t. the constraints, x = f / s, by
    quadprog: the forces [N] and a bound on their distance from the optimum (fraction of |F|,
    H >= I): |H x - q - R' l| (H^-1 norm), l quadprog's multipliers. The cone: from the
    barrier's solution, sequential QPs on outer pyramids with a face along each f_t (the
    cone's tangent plane) and the cone's curvature nu / |f_t| across it added to H; every row
    holds on the whole cone, so the bound holds once the solution is in it (to 1e-13)."""
    s = max(np.linalg.norm(c["force"]), 1.0)
    weights = np.array([1, 1, 1, *[1 / MOMENT_SCALE_M**2] * 3]) * WEIGHT
    a, b = wrench_matrix(c["points"], c["com"]), np.concatenate([c["force"], c["moment"]]) / s
    h = a.T @ (weights[:, None] * a) + np.eye(a.shape[1])
    q = a.T @ (weights * b) + closed_form(c).reshape(-1) / s
    fr, mu, n = frames(c["normals"]), min(c["mu"], MU_CAP), len(c["points"])
    rot = block_diag(*fr)  # x = R y, y in the contact frames
    x, curvature, nu, turn, least = np.zeros_like(q), np.zeros_like(h), np.zeros(n), \
        np.zeros(n), 1e-6
    if kind == "cone":
        y, nu = cone_barrier(rot.T @ h @ rot, rot.T @ q, mu, c["fmin"] / s)
        x = rot @ y
    for _ in range(30):
        local = (rot.T @ x).reshape(-1, 3)
        tangential = np.hypot(local[:, 0], local[:, 1])
        # a face along each f_t (at the apex the barrier's tiny forces point where the
        # multiplier needs one), nu_j / |f_t,j| across it
        turned = tangential > (0.0 if least > 1e-9 else least)
        turn[turned] = np.arctan2(local[turned, 1], local[turned, 0])
        curvature[:] = 0.0
        for j in np.flatnonzero(tangential > least):
            across = -math.sin(turn[j]) * fr[j][:, 0] + math.cos(turn[j]) * fr[j][:, 1]
            curvature[3 * j:3 * j + 3, 3 * j:3 * j + 3] = \
                nu[j] / tangential[j] * np.outer(across, across)
        rows, rhs = constraint_rows(c, kind, turn)
        x, _, _, _, multipliers, _ = quadprog.solve_qp(h + curvature, q + curvature @ x,
                                                       rows.T, rhs)
        local = (rot.T @ x).reshape(-1, 3)
        residual = h @ x - q - rows.T @ multipliers
        shift = np.abs(rows @ x - rhs)[multipliers > 0].max(initial=0.0)
        inside = kind != "cone" or np.all(np.hypot(*local[:, :2].T) - mu * local[:, 2] <= 1e-13)
        bound = math.sqrt(residual @ np.linalg.solve(h, residual)) \
            if inside and shift <= 1e-12 else math.inf  # a shift beyond rounding: no bound
        if kind != "cone" or bound <= 1e-10:
            break
        nu, least = multipliers[1::9], 1e-9  # each point's face along its force
    return x.reshape(-1, 3) * s, bound


def violation(c: dict, kind: str, forces: np.ndarray) -> float:
    """The largest constraint residual [N] in the contact frames (0 if none is violated)."""
    local = np.einsum("jik,ji->jk", frames(c["normals"]), forces)
    mu, worst = min(c["mu"], MU_CAP), float(np.max(c["fmin"] - local[:, 2]))
    if kind == "cone":
        worst = max(worst, float(np.max(np.hypot(*local[:, :2].T) - mu * local[:, 2])))
    elif kind == "pyramid":
        t = 2 * np.pi * np.arange(4) / 4
        faces = local[:, :1] * np.cos(t) + local[:, 1:2] * np.sin(t)
        worst = max(worst, float(np.max(faces - mu * math.cos(math.pi / 4) * local[:, 2:])))
    return max(worst, 0.0)


def check(c: dict, name: str, result, row: dict, optima: dict) -> list[str]:
    """Count one answer in ``row``; the checks it fails."""
    kind = name.split("/")[0].split("-")[-1]  # pinv, unilateral, pyramid, cone
    s = max(np.linalg.norm(c["force"]), 1.0)
    status, forces = result.status.name, np.asarray(result.forces_in_world, dtype=float)
    row[status] += 1
    if not np.all(np.isfinite(forces)):
        row["nan"] += 1
        return [f"{status} with non-finite forces"]
    row["feasible_not_optimal"] += c["feasible"] and status != "OPTIMAL" and kind != "pinv"
    if status == "FAILED":  # finite forces are all it promises
        return []
    failed = []
    moment_error = np.cross(c["points"] - c["com"], forces).sum(0) - c["moment"]
    if result.info.get("yaw_moment_unachievable"):
        moment_error[2] = 0.0
    error = max(np.linalg.norm(forces.sum(0) - c["force"]),
                np.linalg.norm(moment_error) / MOMENT_SCALE_M) / s
    tol = PINV_WRENCH_TOL if kind == "pinv" else QP_WRENCH_TOL
    if status == "OPTIMAL":
        row["wrench_error"] = max(row["wrench_error"], error)
        if error > tol * (1 + 1e-6):
            failed.append(f"OPTIMAL, wrench missed by {error:.3g} of |F| (tolerance {tol:g})")
    if kind == "pinv":
        reference, bound = closed_form(c, project=False), 0.0
    else:
        row["violation"] = max(row["violation"], v := violation(c, kind, forces) / s)
        if v > CONSTRAINT_TOL:
            failed.append(f"{status}, a constraint violated by {v:.3g} of |F|")
        if status == "INACCURATE":  # an iterate stopped short: no optimum to compare with
            return failed
        if kind not in optima:
            optima[kind] = independent_optimum(c, kind)
        reference, bound = optima[kind]
    if bound <= REFERENCE_TOL:  # else no optimum known to compare with
        distance = float(np.linalg.norm(forces - reference, axis=1).max() / s)
        row["distance"] = max(row["distance"], distance)
    return failed


def crosscheck(names: Sequence[str], n_problems: int, seed: int
               ) -> tuple[dict, list[str], list[float]]:
    """Per distributor its counts and worst numbers; the failed checks; the error bounds of
    the independent optima."""
    rng = np.random.default_rng(seed)
    made = {name: solvers.make(name) for name in names}
    rows = {name: {**dict.fromkeys(STATUSES, 0), "refused": 0, "feasible_not_optimal": 0,
                   "wrench_error": 0.0, "violation": 0.0, "distance": 0.0, "nan": 0,
                   "times_s": []} for name in names}
    failures: list[str] = []
    bounds: list[float] = []
    for index in range(n_problems):
        c, optima = random_problem(rng), {}
        for name, distributor in made.items():
            where = f"problem {index} ({c['layout']}) {name}"
            start = time.perf_counter()
            try:
                result = distributor.distribute(c["problem"])
            except (ZMPOutsideSupportError, InvalidProblemError) as exc:
                rows[name]["refused"] += 1
                if name != "pinv" or c["layout"] != "flat":
                    failures.append(f"{where}: raised {exc!r}")
                continue
            except Exception as exc:  # noqa: BLE001 - any other error is a finding
                failures.append(f"{where}: raised {exc!r}")
                continue
            rows[name]["times_s"].append(time.perf_counter() - start)
            failures += [f"{where}: {w}" for w in check(c, name, result, rows[name], optima)]
        bounds += [bound for _, bound in optima.values()]
    return rows, failures, bounds


def table(rows: dict) -> str:
    lines = ["| distributor | OPTIMAL | RELAXED | INACCURATE | FAILED | refused | feasible, not "
             "OPTIMAL | wrench error (OPTIMAL) | violation | from the optimum | NaN | median "
             "solve |", "|" + "---|" * 12]
    for name, r in rows.items():
        cells = [*(r[k] for k in (*STATUSES, "refused")),
                 "-" if name == "pinv" else r["feasible_not_optimal"],
                 *(f"{r[k]:.1e}" for k in ("wrench_error", "violation", "distance")), r["nan"],
                 f"{np.median(r['times_s']) * 1e6:.0f} us" if r["times_s"] else "-"]
        lines.append(f"| `{name}` | " + " | ".join(map(str, cells)) + " |")
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--problems", type=int, default=500)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--distributors", help="comma-separated names (default: every "
                        "available distributor and backend)")
    parser.add_argument("--json", help="write the table's numbers and the failures here")
    args = parser.parse_args(argv)
    names = args.distributors.split(",") if args.distributors else default_distributors()
    start = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # qpsolvers warns of every status but "Solved"
        rows, failures, bounds = crosscheck(names, args.problems, args.seed)
    certified = [b for b in bounds if b <= REFERENCE_TOL]
    print(f"{args.problems} problems, seed {args.seed}, {time.perf_counter() - start:.0f} s. "
          "Errors, violations, distances: fractions of |F| (moments: of |F| x 0.1 m); pinv's "
          "distance from the closed form, the QPs' from the independent optimum, itself "
          f"within {max(certified, default=0):.0e} of the optimum (KKT bound; "
          f"{len(bounds) - len(certified)} of {len(bounds)} without such a bound, left out)")
    print(table(rows))
    for line in failures[:20]:
        print("FAIL", line)
    print(f"{len(failures)} failed checks")
    if args.json:
        with open(args.json, "w") as out:
            json.dump({"problems": args.problems, "seed": args.seed, "failures": failures,
                       "reference_bounds": bounds, "distributors": {
                           name: {k: v for k, v in r.items() if k != "times_s"}
                           | {"median_solve_s": float(np.median(r["times_s"] or [np.nan]))}
                           for name, r in rows.items()}}, out, indent=1)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
