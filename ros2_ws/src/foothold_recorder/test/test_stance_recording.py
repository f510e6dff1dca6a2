"""One foothold per stance in the recorder: an edge where contact flickers is one foothold."""

from __future__ import annotations

import numpy as np

from foothold_msgs_py.quadruped_state_cdr import FootView
from foothold_recorder.recording import RunRecorder
from foothold_recorder.stance_merge import one_foothold_per_stance

DATE = '2026-01-01T00:00:00.000+00:00'
FEET = ('LF', 'RF', 'LH', 'RH')
DT_S = 0.01  # 100 Hz, as the simulator publishes
SWING_SAMPLES = 30  # a 0.3 s swing (GaitConfig.swing_duration_s)
STANCE_SAMPLES = 90


def _contact_pattern(rng: np.random.Generator, n_cycles: int) -> dict[str, list[bool]]:
    """Crawl contacts; LF stands on an edge: 1-4 sample flickers during its stances."""
    cycle = 4 * SWING_SAMPLES
    pattern = {}
    for slot, foot in enumerate(('RF', 'LH', 'LF', 'RH')):
        contact = []
        for _ in range(n_cycles):
            one = [True] * cycle
            start = slot * SWING_SAMPLES
            one[start : start + SWING_SAMPLES] = [False] * SWING_SAMPLES
            contact += one
        if foot == 'LF':
            for k in rng.choice(np.arange(6, len(contact) - 10), size=25, replace=False):
                if all(contact[k - 6 : k + 10]):  # only inside a stance, away from swings
                    n = int(rng.integers(1, 5))
                    contact[k : k + n] = [False] * n
        pattern[foot] = contact
    return pattern


def _record(pattern: dict[str, list[bool]], **kwargs) -> RunRecorder:
    recorder = RunRecorder('t', 'r', date=DATE, **kwargs)
    n = len(pattern['LF'])
    for i in range(n):
        feet = []
        for j, foot in enumerate(FEET):
            down = pattern[foot][i]
            xyz = (0.3 * j + 1e-4 * i, 0.0, 0.0)
            feet.append(
                FootView(
                    foot,
                    down,
                    xyz,
                    (xyz[0], 0.0, 0.025),
                    (0.0, 0.0, 0.0, 1.0),
                    (0.0, 0.0, 60.0 if down else 0.0),
                    (0.0, 0.0, 0.0),
                )
            )
        recorder.add_sample(
            i * DT_S, (0, 0, 0.45), (0, 0, 0, 1), (0, 0, 0), (0, 0, 0), 0.1, 0.0, feet
        )
    return recorder


def _swings(contact: list[bool]) -> int:
    """Contact losses: what a recorder cutting at every contact change counts as lift-offs."""
    return sum(1 for a, b in zip(contact, contact[1:]) if a and not b)


def test_flicker_at_an_edge_gives_one_foothold_per_stance() -> None:
    pattern = _contact_pattern(np.random.default_rng(3), n_cycles=4)
    raw_segments = _swings(pattern['LF'])
    recording = _record(pattern).finish('done')
    per_foot = {f: sum(1 for h in recording.footholds if h.foot_id == f) for f in FEET}
    # One stance before each foot's first swing and one after each of its swings; RF starts in
    # the air, and RH's last swing ends with the recording.
    assert per_foot == {'RF': 4, 'LH': 5, 'LF': 5, 'RH': 4}
    assert raw_segments > 10  # the flicker really cut LF's contact many times
    lf = [h for h in recording.footholds if h.foot_id == 'LF']
    # A stance spans from its touchdown to its last contact before the swing, gaps included.
    durations = [h.timestamps[-1] - h.timestamps[0] for h in lf[1:-1]]
    np.testing.assert_allclose(durations, (STANCE_SAMPLES - 1) * DT_S, atol=1e-9)
    assert all(h.liftoff_observed for h in lf[:-1])
    assert not lf[-1].liftoff_observed


def test_the_old_segmentation_joined_by_the_rule_equals_the_recorder() -> None:
    pattern = _contact_pattern(np.random.default_rng(4), n_cycles=3)
    stances = _record(pattern).finish('done')
    cut = _record(pattern, stance_min_air_s=0.0).finish('done')
    assert len(cut.footholds) > len(stances.footholds) + 5
    joined = one_foothold_per_stance(cut)
    assert len(joined.footholds) == len(stances.footholds)
    for a, b in zip(joined.footholds, stances.footholds):
        assert a.foot_id == b.foot_id
        np.testing.assert_array_equal(a.timestamps, b.timestamps)
        np.testing.assert_array_equal(a.foot_position, b.foot_position)
        np.testing.assert_array_equal(a.foot_centre, b.foot_centre)
        assert (a.touchdown_observed, a.liftoff_observed) == (
            b.touchdown_observed,
            b.liftoff_observed,
        )
    # The rule is idempotent: a recording that follows it is left as it is.
    assert one_foothold_per_stance(stances) is stances


def test_a_swing_shorter_than_the_rule_is_not_cut_but_a_real_swing_is() -> None:
    pattern = {f: [True] * 200 for f in FEET}
    pattern['RH'][50:60] = [False] * 10  # 0.1 s: flicker, or a brush
    pattern['RH'][100:130] = [False] * 30  # 0.3 s: a swing
    recording = _record(pattern).finish('done')
    rh = [h for h in recording.footholds if h.foot_id == 'RH']
    assert len(rh) == 2
    assert rh[0].n_samples == 90 and rh[1].n_samples == 70
