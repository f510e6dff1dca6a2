"""Tests of the recording model, RunRecorder segmentation, and the JSON writer and reader."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from foothold_recorder.errors import (
    FootholdRecorderError,
    RecorderStateError,
    RecordingExistsError,
    RecordingFormatError,
)
from foothold_recorder.ndarray_json import NDARRAY_KEY, decode_ndarray, encode_ndarray
from foothold_recorder.precision import rounded
from foothold_recorder.recording import (
    FOOT_IDS,
    FootSample,
    RecordingWriter,
    RunRecorder,
    command_from_twist,
    default_filename,
    read_recording,
    write_recording,
)

DT_S = 0.02  # 50 Hz: a 10-sample swing lasts 0.2 s, longer than STANCE_MIN_AIR_S


def _feet(contacts: dict[str, bool], k: int) -> list[FootSample]:
    """Four foot samples whose values encode the sample number k (to check what was kept)."""
    return [
        FootSample(
            f,
            contacts[f],
            (k, i, 0.01 * k),
            (k, i, 0.01 * k + 0.025),
            (0.0, 0.0, 0.0, 1.0),
            (0.0, 0.0, 90.0 + k),
            (0.0, 0.1 * i, 0.0),
        )
        for i, f in enumerate(FOOT_IDS)
    ]


def _run(contact_pattern: list[dict[str, bool]], run_id: str = 'run-1') -> RunRecorder:
    """Feed one sample per contact dict into a new RunRecorder."""
    recorder = RunRecorder('terrain_a', run_id, date='2024-05-01T12:00:00.000+00:00')
    for k, contacts in enumerate(contact_pattern):
        recorder.count_message('quadruped_state')
        recorder.add_sample(
            k * DT_S,
            (0.1 * k, 0.0, 0.45),
            (0.0, 0.0, 0.0, 1.0),
            (0.1, 0, 0),
            (0, 0, 0.01),
            0.1,
            0.0,
            _feet(contacts, k),
        )
    return recorder


def _crawl_pattern(n_samples: int) -> list[dict[str, bool]]:
    """A crawl gait: one foot in the air at a time, 10 samples per swing, order RF LH LF RH."""
    order = ('RF', 'LH', 'LF', 'RH')
    return [{f: f != order[(k // 10) % 4] for f in FOOT_IDS} for k in range(n_samples)]


def _sample_recording():
    return _run(_crawl_pattern(120)).finish('roll_pitch_limit', extra={'seed': 7, 'sim': 'x'})


def test_segmentation_opens_at_touchdown_and_closes_at_liftoff() -> None:
    # LF: down 2-4, a 0.18 s swing, down 13-15; the recorder confirms the lift-off at 12.
    pattern = [
        {'LF': k in (2, 3, 4, 13, 14, 15), 'RF': True, 'LH': False, 'RH': False} for k in range(16)
    ]
    recording = _run(pattern).finish('stopped')
    assert [(f.index, f.foot_id) for f in recording.footholds] == [(0, 'RF'), (1, 'LF'), (2, 'LF')]
    rf, lf1, lf2 = recording.footholds
    np.testing.assert_array_equal(lf1.timestamps, np.array([2, 3, 4]) * DT_S)
    np.testing.assert_array_equal(lf1.foot_position[:, 0], [2, 3, 4])
    np.testing.assert_array_equal(lf1.force_profile[:, 2], [92, 93, 94])
    np.testing.assert_array_equal(lf2.foot_position[:, 0], [13, 14, 15])
    # Physics values are kept at float32 precision (format 4), the stamps at float64.
    np.testing.assert_array_equal(
        lf1.foot_centre[:, 2], rounded(0.01 * np.array([2, 3, 4]) + 0.025)
    )
    assert lf1.touchdown_observed and lf1.liftoff_observed
    assert lf2.touchdown_observed and not lf2.liftoff_observed  # cut by the stop
    assert not rf.touchdown_observed and not rf.liftoff_observed  # down at start and at stop
    assert recording.global_track.timestamps.shape == (16,)
    assert recording.meta.message_counts == {'quadruped_state': 16}


def test_segmentation_counts_crawl_footholds_and_drops_non_monotonic_time() -> None:
    recorder = _run(_crawl_pattern(80))
    assert recorder.footholds_started == 3 + 7  # three feet down at start, then 7 touchdowns
    recorder.add_sample(0.0, (0, 0, 0), (0, 0, 0, 1), (0, 0, 0), (0, 0, 0), 0, 0, [])
    recording = recorder.finish('stopped')
    assert recording.meta.message_drops == {'non_monotonic_time': 1}
    assert len(recording.footholds) == 10
    assert [f.index for f in recording.footholds] == list(range(10))
    with pytest.raises(RecorderStateError, match='finished'):
        recorder.add_sample(9.0, (0, 0, 0), (0, 0, 0, 1), (0, 0, 0), (0, 0, 0), 0, 0, [])
    assert recorder.finish('again') is recording  # idempotent


def test_unknown_foot_id_is_refused() -> None:
    recorder = RunRecorder('t', 'r')
    bad = FootSample('XX', True, (0, 0, 0), (0, 0, 0), (0, 0, 0, 1), (0, 0, 0), (0, 0, 0))
    with pytest.raises(ValueError, match='XX'):
        recorder.add_sample(0.0, (0, 0, 0), (0, 0, 0, 1), (0, 0, 0), (0, 0, 0), 0, 0, [bad])


def test_write_read_round_trip_is_equal(tmp_path: Path) -> None:
    recording = _sample_recording()
    path = write_recording(tmp_path / default_filename(recording.meta), recording)
    assert path.name == '2024-05-01T12-00-00-000-00-00_run-1.json'
    again = read_recording(path)
    assert again == recording
    assert again.meta.extra == {'seed': 7, 'sim': 'x'}
    assert again.footholds[5].foot_orientation.shape == (again.footholds[5].n_samples, 4)
    document = json.loads(path.read_text())
    assert list(document) == [recording.key]
    assert set(document[recording.key]) == {'meta', 'footholds', 'global'}
    assert NDARRAY_KEY in document[recording.key]['global']['body_quaternion']


def test_ndarray_codec_round_trip_keeps_dtype_and_shape() -> None:
    for array in (np.arange(6, dtype=np.float32).reshape(2, 3), np.zeros((0, 3)), np.ones(4)):
        out = decode_ndarray(encode_ndarray(array), 'x')
        assert out.dtype == array.dtype and np.array_equal(out, array)


def test_writer_refuses_to_overwrite(tmp_path: Path) -> None:
    recording = _sample_recording()
    path = tmp_path / 'run.json'
    path.write_text('precious')
    with pytest.raises(RecordingExistsError, match='never overwritten'):
        write_recording(path, recording)
    assert path.read_text() == 'precious'
    assert [p.name for p in tmp_path.iterdir()] == ['run.json']  # no temporary left behind


def test_writer_refuses_a_file_that_appears_while_writing(tmp_path: Path) -> None:
    recording = _sample_recording()
    path = tmp_path / 'run.json'
    writer = RecordingWriter(path).open()
    writer.write(recording)
    path.write_text('other')
    with pytest.raises(FootholdRecorderError):
        writer.finish()
    assert path.read_text() == 'other'
    assert [p.name for p in tmp_path.iterdir()] == ['run.json']


def test_file_appears_only_when_finished_and_finish_is_idempotent(tmp_path: Path) -> None:
    recording = _sample_recording()
    path = tmp_path / 'run.json'
    with RecordingWriter(path) as writer:
        writer.write(recording)
        assert not path.exists()
        temps = list(tmp_path.iterdir())
        assert len(temps) == 1 and temps[0].name.startswith('.run.json.')
        assert temps[0].suffix == '.tmp'
    assert writer.finish() == path and writer.close() == path
    assert [p.name for p in tmp_path.iterdir()] == ['run.json']
    assert read_recording(path) == recording


def test_exception_inside_writer_leaves_no_file(tmp_path: Path) -> None:
    recording = _sample_recording()
    with pytest.raises(RuntimeError, match='crash'):
        with RecordingWriter(tmp_path / 'run.json') as writer:
            writer.write(recording)
            raise RuntimeError('crash')
    assert list(tmp_path.iterdir()) == []


def test_finish_without_write_is_refused(tmp_path: Path) -> None:
    writer = RecordingWriter(tmp_path / 'run.json').open()
    with pytest.raises(RecorderStateError, match='nothing written'):
        writer.finish()
    writer.abort()
    writer.abort()
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize('cut', [0.0, 0.3, 0.999])
def test_truncated_file_is_refused(tmp_path: Path, cut: float) -> None:
    path = write_recording(tmp_path / 'run.json', _sample_recording())
    data = path.read_bytes()
    path.write_bytes(data[: int(cut * len(data))])
    with pytest.raises(RecordingFormatError, match='truncated or corrupt'):
        read_recording(path)


def _mutated(tmp_path: Path, mutate) -> Path:
    recording = _sample_recording()
    path = write_recording(tmp_path / 'src.json', recording)
    document = json.loads(path.read_text())
    mutate(document[recording.key])
    out = tmp_path / 'bad.json'
    out.write_text(json.dumps(document))
    return out


def _flip_base64(body: dict) -> None:
    field = body['footholds']['3']['foot_position']
    field[NDARRAY_KEY] = field[NDARRAY_KEY][:-12] + 'AAAA'


@pytest.mark.parametrize(
    'mutate, message',
    [
        (lambda b: b.pop('global'), 'missing field "global"'),
        (lambda b: b['meta'].update(format='other'), 'not a foothold recording'),
        (lambda b: b['meta'].update(format_version=99), 'update foothold_recorder'),
        (lambda b: b['meta'].update(terrain_id=3), 'terrain_id: expected str'),
        (lambda b: b['footholds']['2'].update(foot_id='XY'), "foot_id 'XY'"),
        (lambda b: b['footholds']['2'].update(timestamps=[1, 2]), '__ndarray__'),
        (_flip_base64, 'truncated or corrupt'),
        (
            lambda b: b['footholds']['4'].update(timestamps=b['global']['timestamps']),
            'rows, expected',
        ),
        (
            lambda b: b['global'].update(body_quaternion=b['global']['body_position']),
            'expected \\(K, 4\\)',
        ),
        (lambda b: b['meta'].update(date='other'), 'meta.date'),
        (
            lambda b: b['footholds']['4'].update(
                foot_centre=b['footholds']['4']['foot_orientation']
            ),
            'foot_centre: shape',
        ),
        (lambda b: b['meta'].update(format_version='2'), 'format_version is .2.'),
    ],
)
def test_wrong_schema_is_refused_with_a_clear_message(
    tmp_path: Path, mutate, message: str
) -> None:
    with pytest.raises(RecordingFormatError, match=message):
        read_recording(_mutated(tmp_path, mutate))


def test_not_json_object_is_refused(tmp_path: Path) -> None:
    path = tmp_path / 'list.json'
    path.write_text('[1, 2]')
    with pytest.raises(RecordingFormatError, match='one top-level key'):
        read_recording(path)
    path.write_bytes(b'\xff\xfe\x00garbage')
    with pytest.raises(RecordingFormatError):
        read_recording(path)


def test_command_from_twist() -> None:
    speed, direction = command_from_twist(0.0, 0.2)
    assert speed == pytest.approx(0.2) and direction == pytest.approx(np.pi / 2)


def test_format_3_stores_the_ball_centre_the_terrain_and_the_targets(tmp_path: Path) -> None:
    recorder = _run(_crawl_pattern(40))
    # The RH swing that starts at sample 30: its targets go to the next RH touchdown only.
    recorder.add_swing_target('RH', 30 * DT_S, (0.1, 0.2, 0.025), (0.12, 0.18, 0.03))
    for k in range(40, 60):
        recorder.add_sample(
            k * DT_S,
            (0, 0, 0),
            (0, 0, 0, 1),
            (0, 0, 0),
            (0, 0, 0),
            0,
            0,
            _feet({f: True for f in FOOT_IDS}, k),
        )
    recorder.terrain = {
        'png_sha256': 'ab' * 32,
        'width_px': 9,
        'height_px': 9,
        'resolution_m': 0.01,
    }
    recording = recorder.finish('stopped')
    path = write_recording(tmp_path / 'run.json', recording)
    body = json.loads(path.read_text())[recording.key]
    assert body['meta']['format_version'] == 4
    assert body['meta']['terrain']['png_sha256'] == 'ab' * 32
    assert all('foot_centre' in f for f in body['footholds'].values())
    again = read_recording(path)
    assert again == recording and again.meta.terrain == recording.meta.terrain
    assert again.footholds[3].foot_centre.shape == (again.footholds[3].n_samples, 3)
    targeted = [f for f in again.footholds if f.commanded_target is not None]
    assert [(f.foot_id, f.timestamps[0]) for f in targeted] == [('RH', 40 * DT_S)]
    np.testing.assert_array_equal(targeted[0].nominal_target, (0.1, 0.2, 0.025))
    np.testing.assert_array_equal(targeted[0].commanded_target, (0.12, 0.18, 0.03))
    assert all('commanded_target' not in f for f in list(body['footholds'].values())[:-1])


def test_version_1_recording_loads_with_the_new_fields_absent(tmp_path: Path) -> None:
    def to_version_1(body: dict) -> None:
        body['meta']['format_version'] = 1
        for foothold in body['footholds'].values():
            del foothold['foot_centre']

    recording = read_recording(_mutated(tmp_path, to_version_1))
    assert len(recording.footholds) == len(_sample_recording().footholds)
    assert all(f.foot_centre is None for f in recording.footholds)
    assert recording.meta.terrain is None
    np.testing.assert_array_equal(
        recording.footholds[2].foot_position, _sample_recording().footholds[2].foot_position
    )
