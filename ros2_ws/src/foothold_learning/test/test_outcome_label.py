"""The outcome label (contract): a ball in a gap, an edge slip, a fall, the gait's own fall."""

from __future__ import annotations

import dataclasses

import numpy as np

from foothold_learning import contract
from foothold_learning.dataset.build_config import DatasetConfig
from foothold_learning.dataset.features import run_rows
from foothold_recorder.recording import Foothold, GlobalTrack, Recording, RunMeta
from foothold_sim.terrain import Terrain

R = contract.FOOT_RADIUS_M
RES_M = 0.01
TRENCH_X_M = (0.40, 0.48)  # 8 cm wide across the walking direction
DEPTH_M = 0.12
STAIR_X_M = 1.0  # a 9 cm step up beyond this x
STAIR_M = 0.09


def terrain() -> Terrain:
    """Flat at 0 with a trench 12 cm deep and, further on, a 9 cm step up."""
    n = 401
    x = (np.arange(n) - (n - 1) / 2) * RES_M
    heights = np.zeros((n, n), dtype=np.float32)
    trench = (x >= TRENCH_X_M[0]) & (x <= TRENCH_X_M[1])
    heights[:, trench] = -DEPTH_M
    heights[:, x >= STAIR_X_M] = STAIR_M
    return Terrain('outcome', heights, RES_M)


def test_a_ball_on_the_trench_floor_is_in_a_gap_and_one_on_top_or_at_a_riser_is_not() -> None:
    t = terrain()
    centres = np.array(
        [
            [0.44, 0.0, -DEPTH_M + R],  # on the trench floor, 4 cm from both rims
            [0.20, 0.0, R],  # on flat ground
            [0.44, 0.0, R + 0.001],  # bridging? no: above the trench, at the top height
            [STAIR_X_M - 0.03, 0.0, R],  # at the bottom of the riser: one side high only
            [0.44, 0.0, np.nan],  # no centre recorded
        ]
    )
    assert list(contract.ball_in_gap(t.heights_m, RES_M, centres)) == [
        True,
        False,
        False,
        False,
        False,
    ]
    support = contract.local_support_height(t.heights_m, RES_M, centres[:2, :2])
    np.testing.assert_allclose(support, [0.0, 0.0], atol=1e-6)


def test_edges_are_where_the_support_disc_spans_more_than_3_cm() -> None:
    t = terrain()
    xy = np.array([[TRENCH_X_M[0] - 0.01, 0.0], [0.20, 0.0], [STAIR_X_M, 0.0], [0.44, 0.0]])
    assert list(contract.at_edge(t.heights_m, RES_M, xy)) == [True, False, True, False]


def test_failure_causes_and_the_failure_flag() -> None:
    names = contract.FAILURE_CAUSES
    in_gap = np.array([True, False, False, False])
    edge = np.array([False, True, False, False])
    end = np.array([5.0, 9.5, 9.8, 3.0])
    codes = contract.failure_causes(in_gap, edge, end, 10.0, 'roll_pitch')
    # in stance during the fall (ended within 1 s of the end) after a recent edge slip: fall
    assert [names[c] for c in codes] == ['gap', 'edge_slip', 'fall', 'none']
    assert list(contract.is_failure(codes)) == [True, True, True, False]
    # The same fall with no foothold failure in the last swings: the gait's own.
    none = np.zeros(4, dtype=bool)
    codes = contract.failure_causes(none, none, end, 10.0, 'feet_in_air')
    assert [names[c] for c in codes] == ['none', 'gait', 'gait', 'none']
    assert not contract.is_failure(codes).any()
    # A gap failure long before the fall does not explain it.
    codes = contract.failure_causes(in_gap, none, end, 10.0, 'feet_in_air')
    assert [names[c] for c in codes] == ['gap', 'gait', 'gait', 'none']
    # No fall: no fall causes.
    codes = contract.failure_causes(in_gap, edge, end, 10.0, 'time_limit')
    assert [names[c] for c in codes] == ['gap', 'edge_slip', 'none', 'none']


def _foothold(index: int, foot: str, t0: float, start, end, n: int = 40) -> Foothold:
    t = t0 + np.arange(n) * 0.02
    ramp = np.linspace(0.0, 1.0, n)[:, None]
    centre = np.asarray(start) + ramp * (np.asarray(end) - np.asarray(start))
    return Foothold(
        index=index,
        foot_id=foot,
        timestamps=t,
        foot_position=centre - (0.0, 0.0, R),
        foot_orientation=np.tile((0.0, 0.0, 0.0, 1.0), (n, 1)),
        force_profile=np.tile((0.0, 0.0, 70.0), (n, 1)),
        torque_profile=np.zeros((n, 3)),
        foot_centre=centre,
    )


def _recording(stop_reason: str) -> Recording:
    rim = TRENCH_X_M[0] - 0.005
    footholds = (
        _foothold(0, 'RF', 0.0, (0.20, -0.2, R), (0.20, -0.2, R)),  # flat, still
        _foothold(1, 'LH', 1.0, (rim, 0.2, R), (0.44, 0.2, -DEPTH_M + R)),  # off the rim, in
        _foothold(2, 'LF', 2.0, (rim, 0.4, R), (rim - 0.03, 0.4, R)),  # 3 cm slip at the rim
        _foothold(3, 'RH', 2.5, (0.10, -0.2, R), (0.10, -0.2, R)),  # flat, in stance at the end
    )
    t = np.arange(0.0, 3.3, 0.02)
    n = t.shape[0]
    track = GlobalTrack(
        t,
        np.tile((0.0, 0.0, 0.45), (n, 1)),
        np.tile((0.0, 0.0, 0.0, 1.0), (n, 1)),
        np.zeros((n, 3)),
        np.zeros((n, 3)),
        np.full(n, 0.1),
        np.zeros(n),
    )
    meta = RunMeta('outcome', '2026-01-01T00:00:00.000+00:00', 'r', stop_reason)
    return Recording(meta, footholds, track)


def test_the_dataset_rows_carry_the_outcome_label() -> None:
    columns, _ = run_rows(_recording('roll_pitch'), terrain(), DatasetConfig(), 'r')
    causes = [contract.FAILURE_CAUSES[c] for c in columns['failure_cause']]
    assert causes == ['none', 'gap', 'edge_slip', 'fall']
    assert list(columns['failure']) == [False, True, True, True]
    columns, _ = run_rows(_recording('time_limit'), terrain(), DatasetConfig(), 'r')
    assert [contract.FAILURE_CAUSES[c] for c in columns['failure_cause']] == [
        'none',
        'gap',
        'edge_slip',
        'none',
    ]


def test_recordings_without_a_ball_centre_use_the_contact_point_plus_a_radius() -> None:
    recording = _recording('time_limit')
    stripped = tuple(dataclasses.replace(f, foot_centre=None) for f in recording.footholds)
    columns, _ = run_rows(
        dataclasses.replace(recording, footholds=stripped), terrain(), DatasetConfig(), 'r'
    )
    # The slip label then is the contact point's (the same 3 cm at the rim).
    assert [contract.FAILURE_CAUSES[c] for c in columns['failure_cause']] == [
        'none',
        'gap',
        'edge_slip',
        'none',
    ]
