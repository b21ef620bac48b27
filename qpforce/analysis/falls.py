"""How a pushed run falls: when each warning sign first appeared after the push.

A fall is the end of a chain (a motor at its limit, the pelvis turning, a sole sliding, the
feet leaving the ground, ...). :func:`fall_signs` dates the first appearance of each sign in
a log from a given time (the push) to the fall or the end; :func:`summarize_fall_signs`
counts them over the runs of a grid, the fallen apart from the survivors, so that what comes
first in the falls and rarely in the survivors stands out (``qpforce push-study`` prints it
for a survival grid; docs/walking.md, "How the capture-point law's walks fall").
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, fields
from typing import NamedTuple

import numpy as np

from ..checks import is_real
from ..control.settings import known_fields, validate_settings
from ..errors import ConfigError
from ..robots.description import FOOT_GROUPS
from ..sim.loop import SimulationLog
from .metrics import require_log

SIGNS = ("torque_saturation", "pelvis_roll", "pelvis_yaw", "pelvis_pitch", "stance_slip",
         "sole_turn", "flight")
"""The signs :func:`fall_signs` dates, in a fixed order (a tie goes to the earlier one)."""


@known_fields
@dataclass(frozen=True)
class FallSignThresholds:
    """Where each sign begins.

    Attributes:
        saturation_fraction: a joint's commanded torque at this fraction of its limit.
        pelvis_roll_rad, pelvis_pitch_rad: the pelvis's ZYX roll, pitch beyond these [rad].
        pelvis_yaw_rad: the pelvis turned this far from its yaw at the push [rad].
        stance_slip_m: a foot's horizontal travel while in contact, summed from the push [m]
            (:func:`~qpforce.analysis.metrics.foot_slip` over the window).
        sole_turn_rad: a foot's turn about the vertical (the yaw of the log's ``foot_rpy``)
            within one stance, from its touchdown (or the push) [rad]: a sole twisting on
            the floor (flag gaps under :data:`STANCE_GAP_S` are the same stance).
        flight_s: no contact group in contact (no foot, no hand on a support) for this long
            without a break [s].
    """

    saturation_fraction: float = 0.98
    pelvis_roll_rad: float = 0.3
    pelvis_pitch_rad: float = 0.5
    pelvis_yaw_rad: float = 0.5
    stance_slip_m: float = 0.15
    sole_turn_rad: float = 0.3
    flight_s: float = 0.03

    def __post_init__(self) -> None:
        validate_settings(self)  # finite numbers
        for f in fields(self):
            if not getattr(self, f.name) > 0:
                raise ConfigError(f"FallSignThresholds.{f.name} must be > 0, got "
                                  f"{getattr(self, f.name)!r}")


class FallSigns(NamedTuple):
    """Each sign's first appearance [s after the push] (None: not seen), the joint whose
    torque reached its limit first (None: none did) and how long the log was searched from
    the push [s] (0: the run ended or fell before it)."""

    onset_s: dict[str, float | None]
    saturated_joint: str | None = None
    window_s: float = 0.0

    @property
    def first(self) -> str | None:
        """The sign seen first (None: none)."""
        seen = [(t, SIGNS.index(s), s) for s, t in self.onset_s.items() if t is not None]
        return min(seen)[2] if seen else None

    def as_dict(self) -> dict:
        return {"onset_s": dict(self.onset_s), "saturated_joint": self.saturated_joint,
                "first": self.first, "window_s": self.window_s}


def fall_signs(log: SimulationLog, after_s: float,
               torque_limits_Nm: np.ndarray | None = None,
               thresholds: FallSignThresholds | None = None) -> FallSigns:
    """The signs of :data:`SIGNS` dated in ``log`` from ``after_s`` [s] to the fall (or the
    end), each by the tick it first holds at, minus ``after_s`` [s] (rounded to 1 ns).

    ``torque_limits_Nm`` (n_joints,): the motors' limits (> 0; inf: unlimited), for
    ``torque_saturation`` (None: not dated); the other signs need the log's ``base_rpy``,
    ``foot_position``, ``foot_rpy`` and ``foot_contact`` series (a sign whose series is
    missing is None).
    Non-finite samples (a diverging state) count as no sign at their ticks.
    """
    require_log(log, "fall_signs")
    if thresholds is not None and not isinstance(thresholds, FallSignThresholds):
        raise ConfigError(f"fall_signs: thresholds must be a FallSignThresholds (e.g. "
                          f"FallSignThresholds(pelvis_roll_rad=0.2)) or None, got "
                          f"{thresholds!r:.80}")
    th = thresholds or FallSignThresholds()
    s = log.series
    if "t" not in s:
        raise ConfigError("fall_signs needs a log with its time series 't'")
    if not is_real(after_s) or not np.isfinite(after_s) or after_s < 0:
        raise ConfigError(f"fall_signs: after_s must be a finite time >= 0 [s] (the push's "
                          f"start), got {after_s!r}")
    limits = None if torque_limits_Nm is None else _checked_limits(torque_limits_Nm, log)
    t = s["t"]
    if len(t) and after_s > float(t[-1]) and not log.fell:  # a fall before it: no signs
        warnings.warn(f"fall_signs: after_s = {after_s:g} s is after the log's end "
                      f"({float(t[-1]):g} s), which no fall cut short: no sign can be dated "
                      f"(every onset None); give the push's start within the run",
                      stacklevel=2)
    window = t >= after_s
    if log.fell and log.fall_time_s is not None:
        window &= t < log.fall_time_s
    ticks = np.flatnonzero(window)
    onset: dict[str, float | None] = dict.fromkeys(SIGNS)
    joint = None
    if not len(ticks):
        return FallSigns(onset)

    def at(k: int) -> float:
        return round(float(t[ticks[k]] - after_s), 9)

    def first(mask: np.ndarray) -> float | None:
        hits = np.flatnonzero(mask)
        return None if not len(hits) else at(int(hits[0]))

    if limits is not None and "torques" in s:
        tau = s["torques"][ticks]
        if limits.shape != (tau.shape[1],):
            raise ConfigError(f"fall_signs: torque_limits_Nm and the log's joint_names for its "
                              f"{tau.shape[1]} joints expected, got shape {limits.shape} and "
                              f"{len(log.joint_names)} names")
        with np.errstate(invalid="ignore"):
            at_limit = np.abs(tau) >= th.saturation_fraction * limits
        saturated = np.flatnonzero(at_limit.any(axis=1))
        if len(saturated):
            onset["torque_saturation"] = at(int(saturated[0]))
            joint = log.joint_names[int(np.flatnonzero(at_limit[saturated[0]])[0])]
    if "base_rpy" in s:
        rpy = s["base_rpy"][ticks]
        with np.errstate(invalid="ignore"):
            onset["pelvis_roll"] = first(np.abs(rpy[:, 0]) > th.pelvis_roll_rad)
            onset["pelvis_pitch"] = first(np.abs(rpy[:, 1]) > th.pelvis_pitch_rad)
        finite = np.flatnonzero(np.isfinite(rpy[:, 2]))
        if len(finite):  # the turn from the first finite heading, unwrapped over finite ones
            yaw = np.unwrap(rpy[finite, 2])
            turned = np.flatnonzero(np.abs(yaw - yaw[0]) > th.pelvis_yaw_rad)
            if len(turned):
                onset["pelvis_yaw"] = at(int(finite[turned[0]]))
    feet = [log.groups.index(g) for g in FOOT_GROUPS if g in log.groups]
    if feet and "foot_contact" in s:
        flags = s["foot_contact"][ticks].astype(bool)  # every contact group's (hands too)
        contact = flags[:, feet]
        off = ~flags.any(axis=1)  # the robot touches nothing: no foot, no hand on a table
        hold = max(int(round(th.flight_s / log.dt_s)), 1)
        run = np.convolve(off.astype(float), np.ones(hold), mode="full")[:len(off)]
        held_off = np.flatnonzero(run >= hold - 0.5)  # the last tick of each held stretch
        if len(held_off):  # dated from the stretch's first tick
            onset["flight"] = at(int(held_off[0]) - hold + 1)
        if "foot_position" in s:
            position = s["foot_position"][ticks][:, feet, :2]
            step = np.linalg.norm(np.diff(position, axis=0), axis=2)
            held = contact[1:] & contact[:-1] & np.isfinite(step)
            travel = np.cumsum(np.where(held, step, 0.0), axis=0).max(axis=1)
            onset["stance_slip"] = first(np.r_[False, travel > th.stance_slip_m])
        if "foot_rpy" in s:
            gap = max(int(round(STANCE_GAP_S / log.dt_s)), 1)
            turned = _first_sole_turn(s["foot_rpy"][ticks][:, feet, 2], contact, gap,
                                      th.sole_turn_rad)
            onset["sole_turn"] = None if turned is None else at(turned)
    return FallSigns(onset, joint, round(len(ticks) * log.dt_s, 9))


STANCE_GAP_S = 0.02
"""A foot's contact flag off for less than this [s] is the same stance (the flag flickers
for a few milliseconds as a sole chatters): :func:`fall_signs`' ``sole_turn``."""


def _first_sole_turn(yaw_rad: np.ndarray, contact: np.ndarray, gap_ticks: int,
                     threshold_rad: float) -> int | None:
    """The first tick (index into the rows of ``yaw_rad`` (n, feet)) at which a foot has
    turned by more than ``threshold_rad`` since its stance began (the stance: ticks in
    ``contact`` (n, feet) with gaps of at most ``gap_ticks``, its yaw unwrapped over the
    finite samples), or None."""
    hits = []
    for j in range(yaw_rad.shape[1]):
        down = np.flatnonzero(contact[:, j])
        if not len(down):
            continue
        breaks = np.flatnonzero(np.diff(down) > gap_ticks)
        for a, b in zip(np.r_[down[0], down[breaks + 1]], np.r_[down[breaks], down[-1]],
                        strict=True):
            finite = np.flatnonzero(np.isfinite(yaw_rad[a:b + 1, j]))
            if len(finite) < 2:
                continue
            yaw = np.unwrap(yaw_rad[a + finite, j])
            beyond = np.flatnonzero(np.abs(yaw - yaw[0]) > threshold_rad)
            if len(beyond):
                hits.append(int(a + finite[beyond[0]]))
                break
    return min(hits) if hits else None


def _checked_limits(torque_limits_Nm, log: SimulationLog) -> np.ndarray:
    """``torque_limits_Nm`` as an array, one limit > 0 (inf: unlimited) per joint of ``log``:
    checked whatever the log holds (a run that ended before the push, a log without its
    torques), not only when a torque is compared with them."""
    try:
        limits = np.asarray(torque_limits_Nm, dtype=float)
    except (TypeError, ValueError):
        raise ConfigError(f"fall_signs: torque_limits_Nm must be the motors' limits, one "
                          f"number per joint [N m], got {torque_limits_Nm!r:.80}") from None
    if limits.shape != (len(log.joint_names),):
        raise ConfigError(f"fall_signs: torque_limits_Nm must hold one limit per joint of the "
                          f"log's joint_names ({len(log.joint_names)}), got shape "
                          f"{limits.shape}")
    if not np.all(limits > 0):  # NaN and -inf too
        raise ConfigError(f"fall_signs: torque_limits_Nm must be > 0 (inf: unlimited), "
                          f"got {limits.tolist()}")
    return limits


def summarize_fall_signs(signs: list[dict | None], fell: list[bool]) -> dict:
    """Over a grid's runs (each one's :meth:`FallSigns.as_dict`, None: not dated), for the
    fallen and the survivors apart: how many runs (``undated``: those that ended or fell
    before the push, left out), per sign how many showed it, how many showed it first, and
    its median onset [s after the push], and per joint how often it was the first at its
    limit."""
    if len(signs) != len(fell):
        raise ConfigError(f"summarize_fall_signs takes one entry of signs and one of fell per "
                          f"run, got {len(signs)} signs and {len(fell)} fell")
    out = {}
    for label, wanted in (("fell", True), ("survived", False)):
        judged = [x for x, f in zip(signs, fell, strict=True)
                  if x is not None and bool(f) == wanted]
        rows = [x for x in judged if x.get("window_s", 1.0) > 0]  # a window to search
        per = {}
        for sign in SIGNS:
            times = [x["onset_s"][sign] for x in rows if x["onset_s"].get(sign) is not None]
            per[sign] = {"runs": len(times), "first": sum(x["first"] == sign for x in rows),
                         "median_onset_s": float(np.median(times)) if times else None}
        joints: dict[str, int] = {}
        for x in rows:
            if x["saturated_joint"] is not None:
                joints[x["saturated_joint"]] = joints.get(x["saturated_joint"], 0) + 1
        out[label] = {"runs": len(rows), "undated": len(judged) - len(rows), "signs": per,
                      "first_saturated_joint": dict(sorted(joints.items(),
                                                           key=lambda kv: -kv[1]))}
    return out


def format_fall_signs(summary: dict) -> str:
    """The summary as a table: per sign, runs showing it / first / median onset, for the
    fallen and the survivors."""
    lines = [f"{'sign':<19}" + "".join(f"{label + ' (' + str(summary[label]['runs']) + ')':>30}"
                                        for label in ("fell", "survived")),
             f"{'':<19}" + f"{'seen  first  median onset':>30}" * 2]
    for sign in SIGNS:
        cells = []
        for label in ("fell", "survived"):
            c = summary[label]["signs"][sign]
            onset = "-" if c["median_onset_s"] is None else f"{c['median_onset_s']:.2f} s"
            cells.append(f"{c['runs']:>10}{c['first']:>7}{onset:>13}")
        lines.append(f"{sign:<19}" + "".join(cells))
    joints = summary["fell"]["first_saturated_joint"]
    if joints:
        lines.append("first joint at its limit in the falls: "
                     + ", ".join(f"{j} {n}" for j, n in list(joints.items())[:6]))
    return "\n".join(lines)
