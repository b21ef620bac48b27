"""The support scheduler alone: gating by contact flags with debouncing, never an empty
support, and the blend after a change of the support set."""

import numpy as np
import pytest

from qpforce.control.state import RobotState
from qpforce.control.support import SupportScheduler

BOTH = ("left_foot", "right_foot")


def state(t, **flags):
    return RobotState(np.zeros(7), np.zeros(6), t, flags)


def test_blend_fraction_rises_linearly_over_the_transition():
    s = SupportScheduler(gate_with_contact_flags=False, contact_off_delay_s=0.02,
                         transition_s=0.2)
    assert s.update(state(0.0), BOTH).previous is None
    first = s.update(state(1.0), ("left_foot",))
    assert first.groups == ("left_foot",) and first.previous == BOTH
    assert first.fraction == pytest.approx(0.0)
    assert s.update(state(1.05), ("left_foot",)).fraction == pytest.approx(0.25)
    assert s.update(state(1.15), ("left_foot",)).fraction == pytest.approx(0.75)
    done = s.update(state(1.201), ("left_foot",))
    assert done.previous is None and done.fraction == 1.0


def test_no_transition_switches_at_once():
    s = SupportScheduler(False, 0.02, transition_s=0.0)
    s.update(state(0.0), BOTH)
    switched = s.update(state(0.001), ("right_foot",))
    assert switched.groups == ("right_foot",) and switched.previous is None


def test_a_lost_contact_is_dropped_only_after_the_debounce_delay():
    s = SupportScheduler(gate_with_contact_flags=True, contact_off_delay_s=0.02,
                         transition_s=0.0)
    assert s.update(state(0.0, left_foot=True, right_foot=True), BOTH).groups == BOTH
    # the right flag flickers off for 10 ms: kept
    for t in np.arange(0.001, 0.011, 0.001):
        assert s.update(state(t, left_foot=True, right_foot=False), BOTH).groups == BOTH
    # off for longer than 20 ms: dropped
    groups = [s.update(state(t, left_foot=True, right_foot=False), BOTH).groups
              for t in np.arange(0.011, 0.03, 0.001)]
    assert groups[-1] == ("left_foot",)


def test_gating_never_empties_the_support():
    s = SupportScheduler(True, contact_off_delay_s=0.0, transition_s=0.0)
    s.update(state(0.0, left_foot=False, right_foot=False), BOTH)
    assert s.update(state(0.1, left_foot=False, right_foot=False), BOTH).groups == BOTH


def test_without_gating_the_flags_are_ignored():
    s = SupportScheduler(False, 0.02, 0.0)
    assert s.update(state(0.0, left_foot=False), BOTH).groups == BOTH
    assert s.update(state(1.0, left_foot=False), BOTH).groups == BOTH


def test_a_group_named_twice_is_refused_even_while_gated_out():
    """("left_foot", "left_foot", "right_foot") counts the left corners twice: refused at
    once, not when the left foot lands and the gate lets it through."""
    from qpforce.errors import ConfigError

    s = SupportScheduler(gate_with_contact_flags=True, contact_off_delay_s=0.0,
                         transition_s=0.0)
    with pytest.raises(ConfigError, match="must name each group once"):
        s.update(state(0.0, left_foot=False, right_foot=True),
                 ("left_foot", "left_foot", "right_foot"))
