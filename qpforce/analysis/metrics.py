"""Metrics of a simulation log (the keys of ``metrics.json``)."""

from __future__ import annotations

import math

import numpy as np

from ..checks import is_real
from ..errors import ConfigError
from ..robots.description import FOOT_GROUPS
from ..sim.loop import SimulationLog


def require_log(log, what: str) -> None:
    """A ``ConfigError`` unless ``log`` is a :class:`SimulationLog` (``what``: the function
    given it), instead of an ``AttributeError`` at its first lookup."""
    if not isinstance(log, SimulationLog):
        raise ConfigError(f"{what} takes a SimulationLog (simulate's, or "
                          f"SimulationLog.load(path) for a saved one), got "
                          f"{type(log).__name__}: {log!r:.60}")


def require_ticks(log: SimulationLog, what: str) -> None:
    """A ``ConfigError`` unless ``log`` has a tick (``what``: the function given it)."""
    if not len(log["t"]):
        raise ConfigError(f"{what}: the log has no ticks: the run ended before its first "
                          f"(e.g. MuJoCo reset a non-finite initial state); nothing to measure "
                          f"or draw")


def timing_stats(values_us: np.ndarray) -> dict[str, float]:
    """median, p99 and max [us]."""
    if len(values_us) == 0:
        return {"median": float("nan"), "p99": float("nan"), "max": float("nan")}
    return {"median": float(np.median(values_us)), "p99": float(np.percentile(values_us, 99)),
            "max": float(np.max(values_us))}


def _max_tilt_rad(base_rpy: np.ndarray) -> float:
    """The largest angle between the pelvis's z axis and the world's [rad]: for roll-pitch-yaw
    (R = Rz Ry Rx), R_zz = cos(roll) cos(pitch), whatever branch the angles are on (past
    90 deg of pitch the angles flip to a roll of pi, which the largest |roll| read as pi)."""
    if not len(base_rpy):
        return 0.0
    cos_tilt = np.cos(base_rpy[:, 0]) * np.cos(base_rpy[:, 1])
    return float(np.max(np.arccos(np.clip(cos_tilt, -1.0, 1.0))))


def _min_active_normal(site_forces: np.ndarray) -> float | None:
    active = np.linalg.norm(site_forces, axis=-1) > 1e-9
    return float(site_forces[..., 2][active].min()) if active.any() else None


def _swing_rms(log: SimulationLog) -> dict | None:
    """RMS per axis of floating point (swing foot, hand) minus its reference, over all the
    ticks where a floating point is commanded."""
    err = (log["floating_position"] - log["floating_reference"]).reshape(-1, 3)
    err = err[np.all(np.isfinite(err), axis=1)]
    if len(err) == 0:
        return None
    rms = np.sqrt(np.mean(err**2, axis=0))
    return {"x": float(rms[0]), "y": float(rms[1]), "z": float(rms[2])}


def _rms(x: np.ndarray, axis: int | None = 0) -> np.ndarray:
    return np.sqrt(np.nanmean(np.square(x), axis=axis))


def friction_violation_ticks(site_forces: np.ndarray, mu: float | np.ndarray,
                             rel_tol: float = 1e-6,
                             site_normals: np.ndarray | None = None) -> int:
    """Ticks where some commanded force leaves the true cone |f_t| <= mu f_n (pulling forces,
    f_n < 0, included) about its contact's normal (``site_normals`` (n, sites, 3) unit
    vectors; None = world z); ``mu`` one coefficient or one per tick and site (n, sites,
    :func:`ground_mu`); inactive points (zero force) never count."""
    mu_values = np.asarray(mu, dtype=float)
    if not np.all(mu_values >= 0):  # NaN fails too; inf is a ground without a friction bound
        raise ConfigError(f"friction_violation_ticks: mu must be a number >= 0 (inf: no bound; "
                          f"one coefficient or one per tick and site), got {mu!r:.60}")
    if site_normals is None:
        tangential = np.linalg.norm(site_forces[..., :2], axis=-1)
        normal = site_forces[..., 2]
    else:
        normal = np.einsum("...i,...i->...", site_forces, site_normals)
        tangential = np.linalg.norm(site_forces - normal[..., None] * site_normals, axis=-1)
    magnitude = np.linalg.norm(site_forces, axis=-1)
    outside = (tangential - mu * normal > rel_tol * magnitude + 1e-9) & (magnitude > 1e-9)
    return int(np.any(outside, axis=1).sum())


def ground_mu(log: SimulationLog) -> float | np.ndarray:
    """The friction coefficient under each contact site at each tick: the plant's floor's,
    or a friction patch's (``PlantVariation.friction_patch_mu``) while the site's group's
    centre is over the patch's x range and on the floor (within 5 cm of z = 0: a hand on a
    table is not on the patch); (n, sites), or the floor's alone without a patch."""
    patch = (log.plant_variation or {}).get("friction_patch_mu")
    if patch is None:
        return log.plant_mu
    start_x, end_x = (log.plant_variation or {})["friction_patch_x_m"]
    n_sites = log["site_forces_commanded"].shape[1]
    edges = sorted(log.group_site_start[g] for g in log.groups) + [n_sites]
    centres = log["foot_position"]  # (n, groups, 3), the groups in the log's order
    x = centres[..., 0]
    over = (x >= start_x) & (x <= end_x) & (np.abs(centres[..., 2]) < 0.05)
    mu = np.full((len(x), n_sites), float(log.plant_mu))
    for gi, group in enumerate(log.groups):
        a = log.group_site_start[group]
        mu[over[:, gi], a:edges[edges.index(a) + 1]] = float(patch)
    return mu


def load_share(log: SimulationLog, after_s: float = 0.0) -> dict[str, dict[str, float]]:
    """Per contact group, its share of the total measured normal force (z; the normal of
    each group where the log has ``site_normals``): mean, min and max over the ticks after
    ``after_s`` where the total exceeds 10 % of the largest total (flight, falls excluded)
    and at least half the groups' summed magnitudes (a group pulling along its normal, a
    normal given the wrong way round, would otherwise divide by a total near zero)."""
    require_log(log, "load_share")
    require_ticks(log, "load_share")
    forces = log["forces_measured"]
    if "site_normals" in log.series:
        first = [log.group_site_start[g] for g in log.groups]
        normals = log["site_normals"][:, first]
        normal = np.einsum("tgi,tgi->tg", forces, normals)
    else:
        normal = forces[..., 2]
    total = normal.sum(axis=1)
    ok = (total > 0.1 * max(float(total.max()), 1e-9)) & (log["t"] >= after_s) \
        & (total >= 0.5 * np.abs(normal).sum(axis=1))
    if not ok.any():
        return {}
    share = normal[ok] / total[ok, None]
    return {g: {"mean": float(share[:, i].mean()), "min": float(share[:, i].min()),
                "max": float(share[:, i].max())} for i, g in enumerate(log.groups)}


def foot_slip(foot_position: np.ndarray, foot_contact: np.ndarray) -> float:
    """Largest horizontal travel [m] of a foot (its contact sites' centroid) summed over the
    ticks it stays in contact, between consecutive contact ticks."""
    worst = 0.0
    for g in range(foot_position.shape[1]):
        both = foot_contact[1:, g] & foot_contact[:-1, g]
        step = np.linalg.norm(np.diff(foot_position[:, g, :2], axis=0), axis=1)
        worst = max(worst, float(step[both].sum()))
    return worst


SUPPORT_LOST_SHARE = 0.05
"""A contact group counts as loaded while its commanded normal force is at least this share
of the run's median total commanded normal force (the weight, standing or walking)."""
SUPPORT_LOST_MIN_S = 0.02
"""... and as lost when it stays loaded and out of contact this long [s] (an exchange's
touchdown, a sole's chatter take a few ticks)."""


def support_lost_s(forces_commanded: np.ndarray, contact: np.ndarray, dt_s: float) -> float:
    """The time [s], summed over the contact groups, that a group the controller loaded
    (commanded normal force >= ``SUPPORT_LOST_SHARE`` of the run's median total) was off the
    ground, in stretches of at least ``SUPPORT_LOST_MIN_S``: a support that left the floor
    uncommanded (a foot flung by pulling corner forces, a sole tipped away, a fall). 0 in
    the shipped robots' unpushed scenarios. ``forces_commanded`` (n, groups, 3) [N, world],
    ``contact`` (n, groups) bool."""
    if not len(forces_commanded):
        return 0.0
    normal = forces_commanded[:, :, 2]
    total = np.nansum(np.clip(normal, 0.0, None), axis=1)
    threshold = SUPPORT_LOST_SHARE * float(np.median(total))
    if not threshold > 0.0:
        return 0.0
    lost = (normal >= threshold) & ~contact.astype(bool)
    least = int(math.ceil(SUPPORT_LOST_MIN_S / dt_s - 1e-9))
    ticks = 0
    for g in range(lost.shape[1]):
        edges = np.diff(np.concatenate(([0], lost[:, g].astype(np.int8), [0])))
        lengths = np.flatnonzero(edges == -1) - np.flatnonzero(edges == 1)
        ticks += int(lengths[lengths >= least].sum())
    return ticks * dt_s


SIDE_BY_SIDE_M = 0.15
"""Feet closer than this along the pelvis's forward axis stand side by side (a sole's length
on Model I): in the wrong order there, the shins pass through each other."""


def leg_crossing(log: SimulationLog, after_s: float = 0.0) -> dict[str, float] | None:
    """How far and how long the feet stood side by side in the wrong order, from ``after_s``
    until the end or the fall (a falling robot's flailing feet are not a step).

    In the pelvis's frame on the ground (yaw psi, world frame), the feet's centres p
    (``foot_position``) are s = (p_L - p_R) . (-sin psi, cos psi) apart across it and
    a = (p_L - p_R) . (cos psi, sin psi) along it [m]. Walking straight s is about the feet's
    width; s < 0 with |a| < ``SIDE_BY_SIDE_M`` has the left foot beside the right one on its
    right, the legs crossed through each other (the plant lets them: self-collision is
    off). ``SIDE_BY_SIDE_M`` is Model I's sole length, and feet overlapping in the right order
    are not counted: a lower bound on the legs' collisions. The yaw is the pelvis's ZYX yaw,
    which is undefined with the pelvis pitched beyond 90 deg (a fall). Returns
    {"leg_crossing_m": max(0, -min s) over those ticks, "legs_crossed_s": their time}; None
    unless the log has both feet (``left_foot``, ``right_foot``) and their series."""
    series = log.series
    if not all(g in log.groups for g in FOOT_GROUPS) \
            or any(k not in series for k in ("t", "foot_position", "base_rpy")):
        return None
    t = series["t"]
    window = t >= after_s
    if log.fell and log.fall_time_s is not None:
        window &= t < log.fall_time_s
    feet = series["foot_position"][window]
    left, right = (feet[:, log.groups.index(g), :2] for g in FOOT_GROUPS)
    yaw = series["base_rpy"][window, 2]
    dx, dy = left[:, 0] - right[:, 0], left[:, 1] - right[:, 1]
    across = dy * np.cos(yaw) - dx * np.sin(yaw)
    along = dx * np.cos(yaw) + dy * np.sin(yaw)
    crossed = (across < 0.0) & (np.abs(along) < SIDE_BY_SIDE_M)
    return {"leg_crossing_m": float(-np.min(across[crossed])) if crossed.any() else 0.0,
            "legs_crossed_s": float(np.count_nonzero(crossed) * log.dt_s)}


def _time_until_held(t: np.ndarray, ok: np.ndarray, after_s: float, hold_s: float
                     ) -> float | None:
    """Time [s] from ``after_s`` to the first tick from which ``ok`` stays True for
    ``hold_s`` (None if never)."""
    hold = max(int(round(hold_s / (t[1] - t[0]))), 1) if len(t) > 1 else 1
    first = int(np.searchsorted(t, after_s))
    tail = ok[first:]
    idx = np.arange(len(tail))
    next_false = np.minimum.accumulate(np.where(tail, len(tail), idx)[::-1])[::-1]
    hits = np.nonzero(next_false - idx >= hold)[0]
    # to the nanosecond: a tick's time minus the push's end is 8.9e-16 for "at once"
    return round(float(t[first + hits[0]] - after_s), 9) if len(hits) else None


SPEED_WINDOW_S = 3.0
"""The mean speed (``mean_speed_mps``) is over the last this many seconds of a walk."""


def speed_window(metrics: dict) -> str:
    """What ``mean_speed_mps`` of ``metrics`` was the mean of: ``last 3 s``, or ``last 2 s``
    for a run of 2 s, ``... before the fall`` for a run that fell (its window ends there)."""
    fell = bool(metrics.get("fell"))
    end = metrics.get("fall_time_s") if fell else None
    end = metrics.get("duration_s") if end is None else end
    window = SPEED_WINDOW_S if not is_real(end) or not math.isfinite(end) \
        else min(SPEED_WINDOW_S, end)
    return f"last {window:g} s" + (" before the fall" if fell else "")


def walking_metrics(log: SimulationLog, desired_speed_mps: float | None = None) -> dict:
    """steps, mean forward speed over the last 3 s, heading RMS, recovery after the last push,
    the feet's crossing (:func:`leg_crossing`).

    The mean speed (``mean_speed_mps``) of a run that fell is over the last 3 s before the
    fall (``log.fall_time_s``): the speed it walked at, not the fall's (a run goes on
    ``stop_after_fall_s`` after its fall).

    Recovery: the first time after the last push ends at which the forward CoM speed is back
    within 10 % of the target (the desired speed, else the mean speed over the second before
    that push) and stays there for 1 s; None if never. The speed compared is the trailing
    0.5 s mean (about two steps): the instantaneous CoM speed of any gait swings by +-15 %
    within each step.
    """
    require_log(log, "walking_metrics")
    require_ticks(log, "walking_metrics")
    t, v = log["t"], log["com_velocity"][:, 0]
    if log.fell and log.fall_time_s is not None:
        last = (t >= log.fall_time_s - SPEED_WINDOW_S) & (t < log.fall_time_s)
    else:
        last = t >= t[-1] - SPEED_WINDOW_S
    yaw = log["base_rpy"][:, 2]
    out = {"steps": log.counters.get("steps"),
           "mean_speed_mps": float(np.mean(v[last])) if last.any() else None,
           "heading_error_rad": float(np.sqrt(np.mean(yaw**2))),
           "recovery_time_s": None,
           **(leg_crossing(log) or {"leg_crossing_m": None, "legs_crossed_s": None})}
    end_s = t[-1] + log.dt_s if len(t) else 0.0
    pushes = [p for p in log.pushes if 0.5 < p.start_s < end_s]  # the run's, not its start's
    # per push: time from its end until |heading error| < 0.1 rad for 0.5 s (None: never)
    heading_ok = np.abs(yaw) < 0.1
    out["heading_recovery_s"] = [_time_until_held(t, heading_ok, p.start_s + p.duration_s, 0.5)
                                 for p in pushes]
    if pushes:
        p = max(pushes, key=lambda q: q.start_s)
        if desired_speed_mps is not None:
            target = desired_speed_mps
        else:
            before = (t >= p.start_s - 1.0) & (t < p.start_s)
            target = float(np.mean(v[before])) if before.any() else None
        if target and abs(target) > 1e-3:
            window = max(int(round(0.5 / log.dt_s)), 1)
            cumulative = np.concatenate([[0.0], np.cumsum(v)])
            idx = np.arange(len(v))
            start = np.maximum(idx + 1 - window, 0)
            trailing = (cumulative[idx + 1] - cumulative[start]) / (idx + 1 - start)
            ok = np.abs(trailing - target) <= 0.1 * abs(target)
            out["recovery_time_s"] = _time_until_held(t, ok, p.start_s + p.duration_s, 1.0)
    return out


def compute_metrics(log: SimulationLog, skip_s: float = 0.0) -> dict:
    """Tracking RMS (after ``skip_s``), ZMP containment, timings and counters (the
    containment, extremes, timings and counters over the whole run)."""
    require_log(log, "compute_metrics")
    t = log["t"]
    if not is_real(skip_s) or not math.isfinite(skip_s) or skip_s < 0 \
            or (len(t) and skip_s > t[-1]):
        last = float(t[-1]) if len(t) else 0.0
        raise ConfigError(f"skip_s must be a number in [0, {last:g}] s (the log's last tick), "
                          f"got {skip_s!r}")
    require_ticks(log, "compute_metrics")
    sel = t >= skip_s
    com_err = (log["com"] - log["com_ref"])[sel]
    com_rms = _rms(com_err)
    zmp_err = (log["zmp_measured"] - log["zmp_desired"])[sel]
    valid = np.all(np.isfinite(zmp_err), axis=1)
    duration = float(t[-1] + log.dt_s) if len(t) else 0.0
    forces_meas = log["forces_measured"]
    forces_cmd = log["forces_commanded"]
    measured = np.all(np.isfinite(log["zmp_measured"]), axis=1)
    return {
        "scenario": log.scenario,
        "distributor": log.distributor,
        "robot": log.robot,
        "duration_s": duration,
        "fell": bool(log.fell),
        "fall_time_s": log.fall_time_s,
        "fall_cause": log.fall_cause,
        "com_rms_m": {"x": float(com_rms[0]), "y": float(com_rms[1]), "z": float(com_rms[2])},
        "com_max_error_m": float(np.max(np.linalg.norm(com_err, axis=1))) if len(com_err) else 0.0,
        "torso_rms_rad": float(_rms(log["torso_error_rad"][sel])),
        "base_max_tilt_rad": _max_tilt_rad(log["base_rpy"]),
        "zmp_rms_m": float(_rms(np.linalg.norm(zmp_err[valid], axis=1))) if valid.any() else None,
        # over the ticks with a measured ZMP (a normal force on the feet)
        "zmp_inside_fraction": float(np.mean(log["zmp_inside"][measured]))
        if measured.any() else None,
        "feet_loaded_fraction": float(np.mean(measured)) if len(measured) else 0.0,
        "zmp_min_margin_m": float(np.min(log["zmp_margin_m"][measured]))
        if measured.any() else None,  # a tick without a measured ZMP has no margin (0)
        # over the ticks and the groups: |f_measured - f_commanded| of each group, not of the
        # groups stacked (which grew with their number, by sqrt(2) on two feet)
        "contact_force_rms_N": float(_rms(np.linalg.norm(
            forces_meas - forces_cmd, axis=2)[sel], axis=None)),
        "max_abs_torque_Nm": float(np.max(np.abs(log["torques"]))),
        "conditions": log.conditions,
        "faults": log.faults,
        "plant_variation": log.plant_variation,
        # None: no friction bound (the paper's spring ground)
        "mu": log.plant_mu if np.isfinite(log.plant_mu) else None,
        "friction_violations": friction_violation_ticks(
            log["site_forces_commanded"], ground_mu(log),
            site_normals=log.series.get("site_normals")) if np.isfinite(log.plant_mu) else None,
        # after the scenario's settling phase (its start_s), when it has one
        "load_share": load_share(log, max(skip_s, float(
            (log.scenario_config or {}).get("start_s", 0.0) or 0.0))),
        "min_normal_force_N": _min_active_normal(log["site_forces_commanded"]),
        "foot_slip_m": foot_slip(log["foot_position"], log["foot_contact"]),
        "support_lost_s": support_lost_s(forces_cmd, log["foot_contact"], log.dt_s),
        "swing_rms_m": _swing_rms(log),
        "solve_time_us": timing_stats(log["solve_time_us"]),
        "tick_time_us": timing_stats(log["tick_time_us"]),
        "kinematics_time_us": timing_stats(log["kinematics_time_us"])
        if "kinematics_time_us" in log.series else None,
        "loop_time_us": timing_stats(log["loop_time_us"]) if "loop_time_us" in log.series
        else None,
        "real_time_factor": duration / log.wall_time_s if log.wall_time_s > 0 else None,
        "wall_time_s": log.wall_time_s,
        "pushes": [p.as_dict() for p in log.pushes if p.start_s < log.n * log.dt_s],
        **log.counters,
        **(walking_metrics(log, (log.scenario_config or {}).get("speed_mps"))
           if "steps" in log.counters else {}),
        "scenario_config": log.scenario_config,
        "controller_config": log.controller_config,
    }
