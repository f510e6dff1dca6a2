"""The stance rule: contact flicker within a stance is one stance; a swing ends it."""

from __future__ import annotations

from foothold_msgs_py.stance import (
    AIR,
    CLOSE,
    CONTINUE,
    GAP,
    OPEN,
    STANCE_MIN_AIR_S,
    StanceTracker,
    continues_stance,
    merge_groups,
)

DT_S = 0.01


def test_flicker_gaps_continue_the_stance_and_a_swing_closes_it() -> None:
    tracker = StanceTracker()
    # Down 0.1 s, 3 samples of flicker, down again, then a 0.2 s swing, then down.
    contact = [True] * 10 + [False] * 3 + [True] * 10 + [False] * 20 + [True] * 2
    events = [tracker.step('LF', i * DT_S, c) for i, c in enumerate(contact)]
    assert events[0] == OPEN
    assert events[10:13] == [GAP] * 3
    assert events[13] == CONTINUE
    closes = [i for i, e in enumerate(events) if e == CLOSE]
    # The swing closes the stance once it has lasted STANCE_MIN_AIR_S since the last contact.
    expected = next(i for i in range(23, 43) if i * DT_S - 22 * DT_S >= STANCE_MIN_AIR_S)
    assert closes == [expected]
    assert 36 <= expected <= 38
    assert events[closes[0] + 1] == AIR
    assert events[-2] == OPEN
    assert events.count(OPEN) == 2


def test_zero_min_air_cuts_at_every_contact_change() -> None:
    tracker = StanceTracker(min_air_s=0.0)
    contact = [True, True, False, True, False, False, True]
    events = [tracker.step('RH', i * DT_S, c) for i, c in enumerate(contact)]
    assert events == [OPEN, CONTINUE, CLOSE, OPEN, CLOSE, AIR, OPEN]


def test_feet_are_tracked_independently() -> None:
    tracker = StanceTracker()
    assert tracker.step('LF', 0.0, True) == OPEN
    assert tracker.step('RF', 0.0, False) == AIR
    assert tracker.is_open('LF') and not tracker.is_open('RF')
    assert tracker.step('LF', 0.01, False) == GAP
    assert not tracker.in_contact_now('LF', 0.01)


def test_continues_stance_boundary() -> None:
    assert continues_stance(STANCE_MIN_AIR_S - 1e-6)
    assert not continues_stance(STANCE_MIN_AIR_S)


def test_merge_groups_joins_the_segments_of_one_stance_per_foot() -> None:
    # LF: two segments 0.03 s apart (flicker), then one after a 0.3 s swing.
    # RF in between, its own single stance; it never joins LF's.
    feet = ['LF', 'RF', 'LF', 'LF']
    first = [0.00, 0.05, 0.53, 1.20]
    last = [0.50, 1.00, 0.90, 1.50]
    assert merge_groups(feet, first, last) == [[0, 2], [1], [3]]


def test_merge_groups_leaves_segments_a_swing_apart() -> None:
    feet = ['LF', 'LF', 'LF']
    first = [0.0, 1.0, 2.0]
    last = [0.8, 1.8, 2.8]
    assert merge_groups(feet, first, last) == [[0], [1], [2]]
