"""Per-foothold labels: slip (3D), maximal displacement, direction in the body frame, geometry."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from foothold_learning.dataset.build_config import FOOT_CODES, DatasetConfig
from foothold_learning.dataset.features import run_rows
from foothold_recorder.recording import Foothold
from foothold_sim.terrain import Terrain
from foothold_testing.synthetic_recordings import STANCE_SAMPLES, synthetic_recording

CONFIG = DatasetConfig()
DATE = '2024-05-01T12:00:00.000+00:00'


def _flat() -> Terrain:
    return Terrain.flat(size_px=401, terrain_id='flat')


def _run(slips, directions, yaw=0.0, **kwargs):
    n = len(slips)
    recording = synthetic_recording(
        'flat',
        'r1',
        DATE,
        n,
        np.random.default_rng(0),
        yaw_rad=yaw,
        slip_m=np.asarray(slips, dtype=float),
        slip_direction_body_rad=np.asarray(directions, dtype=float),
        roll_noise_m=0.0,
        **kwargs,
    )
    return recording, run_rows(recording, _flat(), CONFIG, 'r1@' + DATE)


def test_slip_is_touchdown_to_liftoff_distance_and_direction_is_in_body_frame() -> None:
    yaw = 0.8
    recording, (columns, _) = _run([0.0, 0.03, 0.01, 0.05], [0.0, np.pi / 2, -2.0, np.pi], yaw=yaw)
    np.testing.assert_allclose(columns['slip_m'], [0.0, 0.03, 0.01, 0.05], atol=1e-12)
    np.testing.assert_allclose(columns['max_displacement_m'], [0.0, 0.03, 0.01, 0.05], atol=1e-12)
    direction = columns['slip_direction_body_rad']
    np.testing.assert_allclose(direction[1:3], [np.pi / 2, -2.0], atol=1e-9)
    assert abs(abs(direction[3]) - np.pi) < 1e-9
    np.testing.assert_allclose(columns['body_yaw_rad'], yaw, atol=1e-12)
    np.testing.assert_allclose(
        columns['body_quaternion'][:, 2:], [[np.sin(yaw / 2), np.cos(yaw / 2)]] * 4, atol=1e-12
    )
    assert list(columns['foot_id']) == [FOOT_CODES[f] for f in ('RF', 'LH', 'LF', 'RH')]
    assert list(columns['foot_id']) == [1, 2, 0, 3]
    first = recording.footholds[1]
    np.testing.assert_array_equal(columns['touchdown_position_m'][1], first.foot_position[0])
    np.testing.assert_array_equal(columns['liftoff_position_m'][1], first.foot_position[-1])
    assert columns['stance_duration_s'][1] == pytest.approx(
        first.timestamps[-1] - first.timestamps[0]
    )
    assert columns['touchdown_time_s'][1] == first.timestamps[0]
    assert list(columns['foothold_index']) == [0, 1, 2, 3]


def test_slip_counts_height_change_and_max_displacement_sees_a_return() -> None:
    recording, _ = _run([0.0, 0.0], [0.0, 0.0])
    foothold = recording.footholds[1]
    k = foothold.n_samples
    position = foothold.foot_position.copy()
    position[:, 2] = np.linspace(0.0, 0.03, k)  # sinks 3 cm
    position[k // 2, 0] += 0.04  # and jumps 4 cm forward once in the middle
    moved = dataclasses.replace(foothold, foot_position=position)
    recording = dataclasses.replace(recording, footholds=(recording.footholds[0], moved))
    columns, _ = run_rows(recording, _flat(), CONFIG, 'r')
    assert columns['slip_m'][1] == pytest.approx(0.03)  # 3D: the vertical part counts
    expected = np.hypot(0.04, position[k // 2, 2])
    assert columns['max_displacement_m'][1] == pytest.approx(expected)


def test_foot_paths_are_ragged_with_starts_and_lengths() -> None:
    lengths = np.array([STANCE_SAMPLES, 5, STANCE_SAMPLES])
    recording, (columns, paths) = _run([0.01, 0.02, 0.0], [0, 0, 0], stance_samples=lengths)
    positions, times = paths['position_m'], paths['time_s']
    np.testing.assert_array_equal(columns['path_length'], lengths)
    np.testing.assert_array_equal(columns['path_start'], [0, lengths[0], lengths[:2].sum()])
    for i, foothold in enumerate(recording.footholds):
        s, n = columns['path_start'][i], columns['path_length'][i]
        np.testing.assert_array_equal(positions[s : s + n], foothold.foot_position)
        np.testing.assert_allclose(times[s : s + n], foothold.timestamps - foothold.timestamps[0])


def test_empty_foothold_gets_nan_labels_and_is_flagged() -> None:
    recording, _ = _run([0.01, 0.01], [0, 0])
    empty = Foothold(
        index=2,
        foot_id='LF',
        timestamps=np.zeros(0),
        foot_position=np.zeros((0, 3)),
        foot_orientation=np.zeros((0, 4)),
        force_profile=np.zeros((0, 3)),
        torque_profile=np.zeros((0, 3)),
    )
    recording = dataclasses.replace(recording, footholds=recording.footholds + (empty,))
    columns, paths = run_rows(recording, _flat(), CONFIG, 'r')
    assert np.isnan(columns['slip_m'][2]) and columns['path_length'][2] == 0
    assert np.isnan(columns['foot_slip_m'][2])
    assert columns['filter_flags'][2] & 8  # short_touchdown
    assert paths['position_m'].shape[0] == columns['path_length'].sum()
