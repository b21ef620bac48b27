"""``qpforce bench``: distributor solve times on a recorded per-tick problem sequence, and the
control tick in the closed loop.

Everything is measured in one process and one run: the problem sequence is recorded from a
real closed-loop run of a scenario (every tick's ContactProblem), then each distributor
solves the whole sequence in order (warm starts see the same drift as in the loop). Each QP
fast path is compared with the same formulation through ``qpsolvers.solve_qp`` on the same
backend (the uniform path), as a ratio.
"""

from __future__ import annotations

import platform
import time
from pathlib import Path

import numpy as np

from .. import robots, solvers
from ..analysis.metrics import timing_stats
from ..checks import is_integer, is_real
from ..control.balance import BalanceController
from ..control.kinematics import Kinematics
from ..jsonvalues import json_text
from ..paths import atomic_write_text
from ..scenarios import make_scenario
from ..sim.loop import simulate
from ..sim.plant import CONTROL_TICK_S, MujocoPlant, Push
from ..solvers.interface import Distributor, DistributorBase, zmp_truncation_of
from ..solvers.problem import ContactProblem, DistributionStatus
from .runner import processor_name

DEFAULT_DISTRIBUTORS = ("pinv", "qp-unilateral/proxqp", "qp-pyramid/proxqp", "qp-pyramid/daqp",
                        "qp-pyramid/osqp", "socp-cone/clarabel")
FAST_PATHS = ("proxqp", "daqp", "osqp")


class _Recorder(DistributorBase):
    """Wraps a distributor and keeps a copy of every problem it is asked."""

    def __init__(self, inner: Distributor):
        self.inner = inner
        self.name = inner.name
        self.needs_torque_map = inner.needs_torque_map
        self.admissible_zmp_region = inner.admissible_zmp_region
        self.zmp_truncation = zmp_truncation_of(inner)
        self.problems: list[ContactProblem] = []

    def distribute(self, problem):
        self.problems.append(problem)
        return self.inner.distribute(problem)


def record_problems(scenario: str = "squat", duration_s: float = 3.0, robot: str = "model1",
                    pushes: list[Push] | None = None) -> list[ContactProblem]:
    """Every tick's ContactProblem of a closed-loop run with the closed form."""
    rec = _Recorder(solvers.make("pinv"))
    simulate(robots.load(robot), make_scenario(scenario), rec, duration_s, pushes=pushes)
    return rec.problems


def random_problems(n: int = 2000, seed: int = 0, mu: float = 0.6, robot: str = "model1"
                    ) -> list[ContactProblem]:
    """Double-support problems on ``robot``'s soles as it stands (the squat's initial state):
    random wrenches (on Model I's 75 kg F_z uniform in 300-1200 N and each horizontal
    component within +-150 N, scaled to the robot's weight; a yaw moment within +-10 N m)
    and a ZMP uniform over the soles' bounding box (world, N, N m, m)."""
    model = robots.load(robot)
    q, v = make_scenario("squat").initial_state(model)
    kin = Kinematics(model)
    kin.update(q, v)
    pts = np.concatenate([kin.site_positions[model.group_slices[g]] for g in model.foot_groups])
    com = np.array(kin.com, dtype=float)
    scale = model.mass_kg / 75.0  # Model I's weight the reference
    low, high = pts[:, :2].min(axis=0), pts[:, :2].max(axis=0)
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        force = np.array([*rng.uniform(-150.0 * scale, 150.0 * scale, 2),
                          rng.uniform(300.0 * scale, 1200.0 * scale)])
        zmp = rng.uniform(low, high)
        out.append(ContactProblem(pts, com, force, np.array([0.0, 0.0, rng.uniform(-10, 10)]),
                                  zmp, mu=mu))
    return out


def as_the_loop_builds_it(problem: ContactProblem) -> ContactProblem:
    """A fresh copy of ``problem`` with what the controller hands a distributor and nothing
    computed yet: the support polygon (cached per contact set), the ground height and the
    flatness test (from one read of the heights) and whether the ZMP was truncated into the
    support. The ZMP and the moment are the distributor's to compute, in the loop as here,
    so each distributor timed pays for them itself."""
    torque = None if problem.joint_torque_map is None else (
        problem.joint_torque_map, problem.joint_torque_offset_Nm, problem.joint_torque_limits_Nm)
    return ContactProblem.unchecked(
        problem.points_in_world, problem.com_in_world, problem.force_in_world,
        problem.moment_about_com_in_world, problem.desired_zmp_in_world, problem.mu,
        problem.min_normal_force_N, support=problem.support_polygon, torque_terms=torque,
        normals_in_world=problem.normals_in_world, ground_height_m=problem.ground_height_m,
        zmp_inside_support=problem.zmp_inside_support,
        coplanar=problem.is_flat_ground if problem.normals_in_world is None else None)


def time_distributor(name: str, problems: list[ContactProblem], repeats: int = 1) -> dict:
    """Per-solve wall time [us] of ``name`` over the sequence (after one warm-up pass), each
    problem fresh as the control loop builds it (:func:`as_the_loop_builds_it`)."""
    dist = solvers.make(name)
    for p in problems[: min(50, len(problems))]:
        dist.distribute(as_the_loop_builds_it(p))
    problems = [as_the_loop_builds_it(p) for _ in range(repeats) for p in problems]
    times = np.empty(len(problems))
    failures = 0
    for k, p in enumerate(problems):
        t0 = time.perf_counter_ns()
        d = dist.distribute(p)
        times[k] = (time.perf_counter_ns() - t0) / 1e3
        failures += d.status == DistributionStatus.FAILED
    stats = timing_stats(times)
    return {"name": name, "median_us": stats["median"], "p99_us": stats["p99"],
            "max_us": stats["max"], "failures": int(failures), "solves": int(len(times))}


def time_backends_only(name: str, problems: list[ContactProblem]) -> dict:
    """The solver call alone (formulation built beforehand): a fast path vs qpsolvers on the
    same backend, on the same scaled QPs; medians [us] and their ratio."""
    base, _, backend = name.partition("/")
    fast = solvers.make(name)
    uniform = solvers.make(f"{base}/qpsolvers:{backend}")
    qps = []
    for p in problems:
        qp = fast.formulate(p)
        qp.H, qp.g = qp.H.copy(), qp.g.copy()
        qps.append(qp)
    out = {}
    for label, dist in (("fast", fast), ("qpsolvers", uniform)):
        for qp in qps[:50]:
            dist.backend.solve(qp)
        times = np.empty(len(qps))
        for i, qp in enumerate(qps):
            t0 = time.perf_counter_ns()
            dist.backend.solve(qp)
            times[i] = (time.perf_counter_ns() - t0) / 1e3
        out[f"{label}_median_us"] = float(np.median(times))
        out[f"{label}_p99_us"] = float(np.percentile(times, 99))
    out["speedup"] = out["qpsolvers_median_us"] / out["fast_median_us"]
    return out


def run_bench(distributors: list[str] | None = None, problems: str = "squat",
              duration_s: float = 3.0, robot: str = "model1", with_yardstick: bool = True,
              loop: bool = True, progress: bool = False, rounds: int = 1) -> dict:
    """Solve-time table over recorded problems, the qpsolvers yardstick, the closed loop.

    With ``loop``, each distributor's closed-loop run follows its timing on the recorded
    problems at once (and is bracketed by the kinematics and MuJoCo references), so that the
    ratios compare figures measured together on a machine whose speed drifts.

    ``rounds`` > 1 repeats the whole measurement: the tables are the first round's, every
    ratio is the median over the rounds (``ratios``), each round's in ``ratios_per_round``."""
    from ..errors import ConfigError

    if not (is_integer(rounds) and rounds >= 1):
        raise ConfigError(f"rounds must be an integer >= 1, got {rounds!r}")
    if not (is_real(duration_s) and CONTROL_TICK_S <= duration_s < float("inf")):
        raise ConfigError(f"duration must be a finite time of at least one control tick "
                          f"({CONTROL_TICK_S:g} s: the problems recorded or drawn, one per "
                          f"tick), got {duration_s!r}")
    if rounds > 1:
        runs = []
        for k in range(rounds):
            if progress:
                print(f"round {k + 1} of {rounds}", flush=True)
            runs.append(run_bench(distributors, problems, duration_s, robot, with_yardstick,
                                  loop, progress))
        result = runs[0]
        if loop:
            result["ratios_per_round"] = [r["ratios"] for r in runs]
            result["ratios"] = _median_ratios(result["ratios_per_round"])
        return result
    names = list(distributors or DEFAULT_DISTRIBUTORS)
    for name in names:  # fail on a typo before recording thousands of problems
        solvers.make(name)
    if problems not in ("squat", "random"):
        raise ConfigError(f"unknown problem set {problems!r}; use 'squat' or 'random'")
    _check_problem_memory(duration_s, robot if problems == "squat" else None)
    if problems == "squat":
        seq = record_problems("squat", duration_s, robot)
    else:
        seq = random_problems(max(int(round(duration_s / CONTROL_TICK_S)), 1), robot=robot)
    rows, loops = [], []
    for name in names:
        if progress:
            print(f"  timing {name} on {len(seq)} problems", flush=True)
        row = time_distributor(name, seq)
        base, _, backend = name.partition("/")
        if with_yardstick and backend in FAST_PATHS:
            yard = time_distributor(f"{base}/qpsolvers:{backend}", seq)
            row["yardstick"] = yard
            row["speedup_vs_qpsolvers"] = yard["median_us"] / row["median_us"]
            row["solver_only"] = time_backends_only(name, seq)
        rows.append(row)
        if loop:
            if progress:
                print(f"  closed loop with {name}", flush=True)
            loops.extend(closed_loop_timing([name], robot, duration_s))
    result = {"problems": problems, "n_problems": len(seq), "robot": robot,
              "machine": {"python": platform.python_version(), "machine": platform.machine(),
                          "processor": processor_name(), "numpy": np.__version__},
              "distributors": rows}
    if loop:
        result["closed_loop"] = loops
        if robot == "model1":  # the walks are Model I's
            if progress:
                print("  closed loop: the driven walk with pinv", flush=True)
            result["walk_loop"] = walk_loop_timing(robot, duration_s)
        result["ratios"] = loop_ratios(result, robot, duration_s)
    return result


BYTES_PER_PROBLEM = 4096
"""What one benched contact problem holds in memory, with its fresh copy for the timing
[bytes] (about 1.4-1.7 kB each, measured with tracemalloc on Model I's soles)."""


def _check_problem_memory(duration_s: float, recorded_on: str | None) -> None:
    """A ``ConfigError`` before anything is built if the bench's problems (one per control
    tick of ``duration_s``; with ``recorded_on``, the robot whose squat records them, that
    run's log too) cannot fit in the machine's memory."""
    from ..errors import ConfigError
    from ..sim.loop import LOG_MEMORY_FACTOR, log_bytes_per_tick, machine_memory_bytes

    memory = machine_memory_bytes()
    if memory is None:
        return
    per_tick = BYTES_PER_PROBLEM
    if recorded_on is not None:
        per_tick += LOG_MEMORY_FACTOR * log_bytes_per_tick(robots.load(recorded_on))
    need = duration_s / CONTROL_TICK_S * per_tick
    if need > memory:
        gib = 2.0 ** 30
        raise ConfigError(f"a {duration_s:g} s bench holds about {need / gib:.3g} GiB of contact "
                          f"problems (one per {CONTROL_TICK_S * 1e3:g} ms tick), more than this "
                          f"machine's {memory / gib:.3g} GiB of memory: give a shorter --duration")


def _median_ratios(per_round: list[dict]) -> dict:
    """The entry-wise median of nested ratio dicts with the same keys."""
    first = per_round[0]
    out = {}
    for key, value in first.items():
        values = [r[key] for r in per_round if key in r]
        out[key] = _median_ratios(values) if isinstance(value, dict) \
            else float(np.median(values))
    return out


def _standing_plant(robot: str):
    """(the robot's model, a plant at the squat's initial state)."""
    model = robots.load(robot)
    plant = MujocoPlant(model)
    plant.reset(*make_scenario("squat").initial_state(model))
    return model, plant


def squat_under_control(robot: str = "model1", ticks: int = 1500):
    """(the robot's model, the squat scenario, its pinv controller, a plant driven by it for
    ``ticks`` ticks from the squat's initial state): a closed loop to time parts of, outside
    the simulation loop."""
    from ..control.balance import ControllerConfig

    model, scenario = robots.load(robot), make_scenario("squat")
    controller = scenario.make_controller(model, solvers.make("pinv"),
                                          scenario.controller_config(ControllerConfig()))
    plant = MujocoPlant(model)
    plant.reset(*scenario.initial_state(model))
    for k in range(ticks):
        plant.step(controller.compute(plant.state(), scenario.reference(k * plant.dt)))
    return model, scenario, controller, plant


def mujoco_step_us(robot: str = "model1", ticks: int = 2000) -> dict:
    """MuJoCo's step alone on the standing robot (zero torques, the squat's initial state),
    per tick [us]: the floor under any simulation loop."""
    model, plant = _standing_plant(robot)
    tau = np.zeros(model.n_joints)
    times = np.empty(ticks)
    for i in range(ticks):
        t0 = time.perf_counter_ns()
        plant.step(tau)
        times[i] = (time.perf_counter_ns() - t0) / 1e3
    return timing_stats(times)


def kinematics_alone_us(robot: str = "model1", iterations: int = 2000) -> dict:
    """pinocchio's kinematics update (:class:`~qpforce.control.kinematics.Kinematics`) alone,
    in a tight loop at the squat's initial state [us]."""
    model, plant = _standing_plant(robot)
    state = plant.state()
    ctrl = BalanceController(model, solvers.make("pinv"))
    times = np.empty(iterations)
    for i in range(iterations):
        t0 = time.perf_counter_ns()
        ctrl.kin.update(state.q, state.v)
        times[i] = (time.perf_counter_ns() - t0) / 1e3
    return timing_stats(times)


def loop_ratios(result: dict, robot: str = "model1", duration_s: float = 3.0) -> dict:
    """The closed loop's overheads as ratios of medians measured in this run (comparable
    across machines). Each closed-loop run is bracketed by measurements of pinocchio's
    kinematics alone and of MuJoCo's step alone, so that a machine whose speed drifts
    (shared hosts do, by up to 2x within seconds) compares figures taken together:

    - ``tick_over_kinematics``: the pinv tick / pinocchio's kinematics alone (tight loop,
      measured just before and after the run);
    - ``tick_over_kinematics_in_tick``: the pinv tick / the same tick's own kinematics update
      (``kinematics_time_us``: the same work under the loop's cache conditions);
    - ``loop_over_tick``: wall time per simulated tick / the tick; ``loop_over_tick_plus_step``:
      the same over tick + MuJoCo's step; ``mujoco_step_us``; ``loop_median_over_tick``: the
      median of the loop's per-tick wall times (``loop_time_us``) / the tick's median (the
      wall time's mean carries whatever else the host ran: on a shared host with CPU steal
      the two differ by 10-25 %);
    - per distributor ``in_loop_over_bench`` (its solve in the loop / on the recorded
      problems) and, for the fast paths, ``call_over_solver`` (the whole distribute call / the
      solver call alone);
    - ``walk`` (Model I): the driven walk's pinv tick (SWC and the balance layer) over the
      squat's, and its loop over its tick (mean and median), over its walking ticks;
    - with TSID installed, ``tsid_over_qpforce`` per scenario (TSID's tick / pinv's, same
      plant and references, runs alternating, each ``duration_s`` long)."""
    loops = {r["name"]: r for r in result["closed_loop"]}
    reference = loops.get("pinv") or next(r for r in result["closed_loop"] if "loop_us" in r)
    tick = reference["tick_us"]["median"]
    step = reference["mujoco_step_alone_us"]
    ratios: dict = {"mujoco_step_us": step, "distributors": {}}
    ratios["tick_over_kinematics"] = tick / reference["kinematics_alone_us"]
    ratios["tick_over_kinematics_in_tick"] = tick / reference["kinematics_us"]["median"]
    ratios["loop_over_tick"] = reference["loop_us"] / tick
    ratios["loop_over_tick_plus_step"] = reference["loop_us"] / (tick + step)
    if "loop_tick_us" in reference:  # medians of both: what the host's noise leaves alone
        ratios["loop_median_over_tick"] = reference["loop_tick_us"]["median"] / tick
    for row in result["distributors"]:
        entry = {}
        loop = loops.get(row["name"])
        if loop is not None:
            entry["in_loop_over_bench"] = loop["solve_us"]["median"] / row["median_us"]
        if "solver_only" in row:
            entry["call_over_solver"] = row["median_us"] / row["solver_only"]["fast_median_us"]
        ratios["distributors"][row["name"]] = entry
    walk = result.get("walk_loop")
    if walk is not None:
        walk_tick = walk["tick_us"]["median"]
        ratios["walk"] = {"tick_over_squat_tick": walk_tick / tick,
                          "loop_over_tick": walk["loop_us"] / walk_tick,
                          "loop_median_over_tick": walk["loop_tick_us"]["median"] / walk_tick}
    tsid = tsid_ratios(robot, duration_s)
    if tsid is not None:
        ratios["tsid_over_qpforce"] = tsid
    return ratios


def tsid_ratios(robot: str = "model1", duration_s: float = 3.0, rounds: int = 2
                ) -> dict | None:
    """TSID's tick over pinv's in the squat and the reach (None without TSID): the two
    alternate ``rounds`` times and the medians of all their ticks are compared."""
    from .tsid_baseline import simulate_tsid, tsid_available

    if not tsid_available():
        return None
    model = robots.load(robot)
    out = {}
    for name in ("squat", "reach"):
        ours, theirs = [], []
        for _ in range(rounds):
            ours.append(simulate(model, make_scenario(name), solvers.make("pinv"),
                                 duration_s)["tick_time_us"])
            theirs.append(simulate_tsid(model, make_scenario(name), duration_s, [])
                          ["tick_time_us"])
        out[name] = float(np.median(np.concatenate(theirs)) / np.median(np.concatenate(ours)))
    return out


def closed_loop_timing(distributors: list[str], robot: str = "model1",
                       duration_s: float = 3.0) -> list[dict]:
    """Per distributor in the squat loop: the controller tick, its kinematics update, the
    solve inside it, the wall time per simulated tick (``loop_us``: controller, MuJoCo and
    logging) and the real-time factor, with pinocchio's kinematics alone and MuJoCo's step
    alone measured just before and after the run (their means)."""
    model = robots.load(robot)
    out = []
    for name in distributors:
        before_kin, before_step = kinematics_alone_us(robot), mujoco_step_us(robot)
        log = simulate(model, make_scenario("squat"), solvers.make(name), duration_s)
        after_kin, after_step = kinematics_alone_us(robot), mujoco_step_us(robot)
        kin = 0.5 * (before_kin["median"] + after_kin["median"])
        out.append({"name": name, "tick_us": timing_stats(log["tick_time_us"]),
                    "kinematics_us": timing_stats(log["kinematics_time_us"]),
                    "solve_us": timing_stats(log["solve_time_us"]),
                    "loop_us": log.wall_time_s / log.n * 1e6,
                    "loop_tick_us": timing_stats(log["loop_time_us"]),
                    "real_time_factor": duration_s / log.wall_time_s,
                    "kinematics_alone_us": kin,
                    "mujoco_step_alone_us": 0.5 * (before_step["median"]
                                                   + after_step["median"])})
    return out


WALK_MIN_S = 1.0
"""The bench's driven walk is timed over at least this much walking after SWC starts [s]."""


def walk_loop_timing(robot: str = "model1", duration_s: float = 3.0) -> dict:
    """The driven walk with pinv (SWC's per-tick work on top of the balance tick): its tick,
    its loop's wall time per tick (mean and median) over the walking ticks [us]."""
    scenario = make_scenario("driven-walk")
    start_s = float(scenario.config.swc_start_s)
    total_s = start_s + max(duration_s, WALK_MIN_S)
    log = simulate(robots.load(robot), scenario, solvers.make("pinv"), total_s)
    walking = log["t"] >= start_s
    loop = log["loop_time_us"][walking]
    return {"name": "driven-walk/pinv", "walking_ticks": int(walking.sum()),
            "tick_us": timing_stats(log["tick_time_us"][walking]),
            "loop_tick_us": timing_stats(loop), "loop_us": float(np.mean(loop)),
            "steps": int(log.counters.get("steps", 0)), "fell": bool(log.fell)}


def format_table(result: dict) -> str:
    lines = [f"distribution: {result['n_problems']} {result['problems']} problems "
             f"(per solve, us)",
             f"{'distributor':<32}{'median':>9}{'p99':>9}{'max':>10}{'fail':>6}"
             f"{'qpsolvers med':>15}{'fail':>6}{'speedup':>9}{'solver-only speedup':>21}"]
    for r in result["distributors"]:
        yard = r.get("yardstick")
        extra = ""
        if yard:
            so = r["solver_only"]
            extra = (f"{yard['median_us']:>15.1f}{yard['failures']:>6d}"
                     f"{r['speedup_vs_qpsolvers']:>8.1f}x"
                     f"{so['fast_median_us']:>9.1f} vs {so['qpsolvers_median_us']:.1f}"
                     f" = {so['speedup']:.1f}x")
        lines.append(f"{r['name']:<32}{r['median_us']:>9.1f}{r['p99_us']:>9.1f}"
                     f"{r['max_us']:>10.1f}{r['failures']:>6d}{extra}")
    for r in result.get("closed_loop", []):
        rtf = f"  RTF {r['real_time_factor']:.2f}" if "real_time_factor" in r else ""
        lines.append(f"closed loop {r['name']}: tick median {r['tick_us']['median']:.1f} us, "
                     f"p99 {r['tick_us']['p99']:.1f} us (kinematics in the tick "
                     f"{r['kinematics_us']['median']:.1f}, alone {r['kinematics_alone_us']:.1f}; "
                     f"loop {r['loop_us']:.1f} us per tick){rtf}")
    ratios = result.get("ratios")
    if ratios:
        lines.append(f"ratios: tick / kinematics {ratios['tick_over_kinematics']:.2f} "
                     f"(/ the tick's own {ratios['tick_over_kinematics_in_tick']:.2f}), "
                     f"loop / tick {ratios['loop_over_tick']:.2f}, loop / (tick + MuJoCo step "
                     f"{ratios['mujoco_step_us']:.1f} us) {ratios['loop_over_tick_plus_step']:.2f}"
                     + (f", loop median / tick {ratios['loop_median_over_tick']:.2f}"
                        if "loop_median_over_tick" in ratios else ""))
        for name, entry in ratios["distributors"].items():
            parts = [f"{k.replace('_', ' ')} {v:.2f}" for k, v in entry.items()]
            lines.append(f"  {name}: " + (", ".join(parts) or "-"))
        walk = ratios.get("walk")
        if walk:
            lines.append(f"  driven walk (pinv): tick / squat tick "
                         f"{walk['tick_over_squat_tick']:.2f}, loop / tick "
                         f"{walk['loop_over_tick']:.2f}, loop median / tick "
                         f"{walk['loop_median_over_tick']:.2f}")
        for scenario, value in ratios.get("tsid_over_qpforce", {}).items():
            lines.append(f"  TSID tick / qpforce tick, {scenario}: {value:.2f}")
        if "tsid_over_qpforce" not in ratios:  # said, not left out without a word
            lines.append("  TSID tick / qpforce tick: not measured, TSID is not installed "
                         "(bash scripts/install_tsid.sh)")
        if "ratios_per_round" in result:
            lines.append(f"  (medians over {len(result['ratios_per_round'])} rounds)")
    return "\n".join(lines)


def write_json(result: dict, path: str) -> None:
    """Write ``result`` to the JSON file ``path``, making its missing folders."""
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    atomic_write_text(Path(path), json_text(result))
