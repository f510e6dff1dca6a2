"""Numbered runs: labels, placements from (seed, index) alone, the endless sequence."""

from __future__ import annotations

import pytest

from foothold_supervisor.errors import SupervisorConfigError
from foothold_supervisor.placement import RimPlacer
from foothold_supervisor.run_list import RunList, parse_run_indices, run_label


def test_parse_run_indices():
    assert parse_run_indices('') is None
    assert parse_run_indices('0,3,6') == [0, 3, 6]
    assert parse_run_indices('5') == [5]
    for bad in ('a,b', '1,1', '-1'):
        with pytest.raises(SupervisorConfigError, match='runs='):
            parse_run_indices(bad)


def test_a_run_has_the_same_placement_whatever_runs_before_it():
    alone = RunList(seed=7, indices=[3])
    after_others = RunList(seed=7, indices=[0, 1, 3])
    for _ in range(2):
        after_others.next_placement()
        after_others.finished()
    assert after_others.label() == alone.label() == run_label(3) == 'r000003'
    assert after_others.next_placement() == alone.next_placement()
    assert (
        RunList(seed=8, indices=[3]).next_placement()
        != RunList(seed=7, indices=[3]).next_placement()
    )


def test_a_refused_reset_draws_the_runs_next_point_and_the_list_ends():
    runs = RunList(seed=1, indices=[4])
    first, second = runs.next_placement(), runs.next_placement()
    assert first != second
    assert RunList(seed=1, indices=[4]).next_placement() == first
    runs.finished()
    assert runs.done and runs.current_index is None


def test_endless_runs_keep_the_seeded_sequence_and_labels():
    runs = RunList(seed=3)
    assert runs.label() == 'seed3_run0001' and not runs.done
    assert runs.next_placement() == RimPlacer(3).next()
    runs.finished()
    assert runs.label() == 'seed3_run0002'
