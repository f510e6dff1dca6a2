"""Recording format 4: float32 physics arrays, float64 stamps; writing never loses a digit."""

from __future__ import annotations

import base64
import gzip
import io
import json
from pathlib import Path

import numpy as np

from foothold_recorder.precision import compact, rounded
from foothold_recorder.recording import (
    FOOT_IDS,
    FORMAT_VERSION,
    FootSample,
    Recording,
    RunRecorder,
    read_recording,
    write_recording,
)

DT_S = 0.01
DATE = '2024-05-01T12:00:00.000+00:00'


def _recording(dtype: type = np.float32, samples: int = 120) -> Recording:
    """A crawl-like run with values that float32 cannot hold exactly (thirds, 1/7 m/s)."""
    rng = np.random.default_rng(4)
    recorder = RunRecorder('terrain_a', 'run-1', date=DATE, dtype=dtype)
    for k in range(samples):
        up = FOOT_IDS[(k // 10) % 4]
        feet = [
            FootSample(
                f,
                f != up,
                tuple(rng.normal(size=3)),
                tuple(rng.normal(size=3)),
                (0.0, 0.0, 0.0, 1.0),
                (0.0, 0.0, 90.0 + k / 3),
                (0.0, 0.01 * i, 0.0),
            )
            for i, f in enumerate(FOOT_IDS)
        ]
        recorder.add_sample(
            1000.0 + k * DT_S, tuple(rng.normal(size=3)), (0, 0, 0, 1), (1 / 7, 0, 0),
            (0, 0, 0), 1 / 7, 0.0, feet,
        )  # fmt: skip
        recorder.count_message('quadruped_state')
    return recorder.finish('stopped')


def _stored_arrays(path: Path) -> dict[str, np.ndarray]:
    """Every array of the file as a plain JSON reader and np.load see it."""
    document = json.loads(gzip.decompress(path.read_bytes()))
    (body,) = document.values()
    out = {}
    for key, foothold in body['footholds'].items():
        for name, value in foothold.items():
            if isinstance(value, dict):
                out[f'{key}.{name}'] = np.load(io.BytesIO(base64.b64decode(value['__ndarray__'])))
    for name, value in body['global'].items():
        out[f'global.{name}'] = np.load(io.BytesIO(base64.b64decode(value['__ndarray__'])))
    assert body['meta']['format_version'] == FORMAT_VERSION == 4
    return out


def test_format_4_stores_physics_as_float32_and_stamps_as_float64(tmp_path: Path) -> None:
    recording = _recording()
    path = write_recording(tmp_path / 'run.json.gz', recording)
    arrays = _stored_arrays(path)
    stamps = {k: a for k, a in arrays.items() if k.endswith('timestamps')}
    physics = {k: a for k, a in arrays.items() if not k.endswith(('timestamps', '_target'))}
    assert stamps and physics
    assert {a.dtype for a in stamps.values()} == {np.dtype('<f8')}  # 1000.01 s is no float32
    assert {a.dtype for a in physics.values()} == {np.dtype('<f4')}
    again = read_recording(path)
    assert again == recording
    assert again.global_track.timestamps[1] == 1000.0 + DT_S  # the stamp itself, not rounded
    assert again.global_track.twist_linear[0, 0] == float(np.float32(1 / 7)) != 1 / 7


def test_the_writer_keeps_float64_where_float32_would_lose_digits(tmp_path: Path) -> None:
    """A recording kept at full precision (or read from an older file) is written exactly."""
    full = _recording(np.float64)
    path = write_recording(tmp_path / 'full.json.gz', full)
    arrays = _stored_arrays(path)
    assert arrays['global.twist_linear'].dtype == np.float64
    assert arrays['global.body_quaternion'].dtype == np.float32  # 0 and 1: exact in float32
    assert read_recording(path) == full
    assert full != _recording()  # the recorder's own rounding is what differs


def test_a_format_3_float64_file_reads_with_every_digit(tmp_path: Path) -> None:
    """Files written before format 4 hold float64 arrays; they read as they were."""
    full = _recording(np.float64)
    path = write_recording(tmp_path / 'old.json', full)
    document = json.loads(path.read_text())
    document[full.key]['meta']['format_version'] = 3
    path.write_text(json.dumps(document))
    again = read_recording(path)
    assert again.footholds == full.footholds and again.global_track == full.global_track
    assert again.global_track.desired_speed[0] == 1 / 7


def test_rounded_and_compact_agree() -> None:
    values = np.array([0.1, 1 / 3, np.nan, 2.5, -1e-9])
    kept = rounded(values)
    assert compact(kept).dtype == np.float32
    np.testing.assert_array_equal(compact(kept).astype(np.float64), kept)
    assert compact(values).dtype == np.float64  # 0.1 is not a float32
    assert compact(np.array([np.nan, 0.5])).dtype == np.float32
    np.testing.assert_array_equal(rounded(values, np.float64), values)


def test_a_finite_value_beyond_float32_stays_finite_and_its_array_stays_float64() -> None:
    values = np.array([0.15, -1e300, 3.5e38, np.nan, np.inf])  # a hostile command, say
    kept = rounded(values)
    assert kept[0] == np.float64(np.float32(0.15))  # in range: rounded as every value
    assert kept[1] == -1e300 and kept[2] == 3.5e38  # beyond float32: unchanged, not inf
    assert np.isnan(kept[3]) and kept[4] == np.inf  # what was not finite stays so
    assert compact(kept).dtype == np.float64  # the writer keeps every digit of it
