"""Support scheduling: which contact groups carry the robot this tick (Sec. V-B).

The reference names the support groups; with contact flags the scheduler drops a group whose
contact is lost (debounced: a landing foot's flag flickers while it bounces) but never
empties the support; when the set changes, the forces are blended from the old set's
distribution to the new one's over ``transition_s``.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..errors import ConfigError
from .state import RobotState


@dataclass(frozen=True)
class SupportSchedule:
    """The support of one tick: ``groups`` now, ``previous`` while blending (else None), and
    the blend fraction in [0, 1] given to the new set (1: no blending)."""

    groups: tuple[str, ...]
    previous: tuple[str, ...] | None
    fraction: float


class SupportScheduler:
    """Gating, debouncing and blending of the support set; one per controller (stateful).

    ``gate_with_contact_flags``: drop groups whose flag has been False for
    ``contact_off_delay_s`` [s]; ``transition_s``: blend time after a change [s] (0: none).
    """

    def __init__(self, gate_with_contact_flags: bool, contact_off_delay_s: float,
                 transition_s: float):
        self.gate_with_contact_flags = gate_with_contact_flags
        self.contact_off_delay_s = contact_off_delay_s
        self.transition_s = transition_s
        self._support: tuple[str, ...] | None = None
        self._previous: tuple[str, ...] | None = None
        self._switch_time_s = 0.0
        self._last_contact_s: dict[str, float] = {}
        self._steady_schedule: SupportSchedule | None = None
        self._requested: tuple[str, ...] | None = None

    def update(self, state: RobotState, requested: tuple[str, ...]) -> SupportSchedule:
        """The schedule for this tick (call once per tick, with increasing times)."""
        if isinstance(requested, str):  # not read letter by letter
            raise ConfigError(f"support groups must be a tuple of names, e.g. "
                              f"({requested!r},), got the string {requested!r}")
        target = tuple(requested)
        if target != self._requested and len(set(target)) != len(target):  # checked once
            raise ConfigError(f"support groups must name each group once (its contact "
                              f"points would count twice), got {target!r}")
        self._requested = target
        if self.gate_with_contact_flags and state.contact_flags:
            gated = tuple(g for g in target if self.in_contact(g, state))
            target = gated or target
        if self._support is None:
            self._support = target
        if target != self._support:
            self._previous, self._support = self._support, target
            self._switch_time_s = state.time_s
        if self._previous is None or self.transition_s <= 0:
            return self._steady()
        fraction = (state.time_s - self._switch_time_s) / self.transition_s
        if fraction >= 1.0 or not self._previous or not self._support:
            self._previous = None
            return self._steady()
        return SupportSchedule(self._support, self._previous, max(fraction, 0.0))

    def _steady(self) -> SupportSchedule:
        """The schedule of the current support without blending (one object per support)."""
        if self._steady_schedule is None or self._steady_schedule.groups != self._support:
            self._steady_schedule = SupportSchedule(self._support, None, 1.0)
        return self._steady_schedule

    def in_contact(self, group: str, state: RobotState) -> bool:
        """Debounced contact state of ``group``: False only after its flag has been False for
        ``contact_off_delay_s`` (call once per tick and group, with increasing times)."""
        flag = state.contact_flags.get(group, True)
        if flag:
            self._last_contact_s[group] = state.time_s
            return True
        last = self._last_contact_s.get(group)
        return last is not None and state.time_s - last < self.contact_off_delay_s
