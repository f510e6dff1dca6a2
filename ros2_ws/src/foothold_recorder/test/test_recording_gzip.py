"""Recording formats 3 and 4: the thesis JSON gzip-compressed; plain .json files still read."""

from __future__ import annotations

import gzip
import json
import subprocess
import sys
from pathlib import Path

import pytest

from foothold_recorder.errors import RecordingFormatError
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


def _recording(samples: int = 200) -> Recording:
    """A crawl-like run: one foot in the air at a time, 10 samples per swing."""
    recorder = RunRecorder('terrain_a', 'run-1', date='2024-05-01T12:00:00.000+00:00')
    for k in range(samples):
        up = FOOT_IDS[(k // 10) % 4]
        feet = [
            FootSample(
                f,
                f != up,
                (0.1 * i + 0.001 * k, 0.2, 0.0),
                (0.1 * i + 0.001 * k, 0.2, 0.02),
                (0.0, 0.0, 0.0, 1.0),
                (0.0, 0.0, 90.0 + k),
                (0.0, 0.01 * i, 0.0),
            )
            for i, f in enumerate(FOOT_IDS)
        ]
        recorder.count_message('quadruped_state')
        recorder.add_sample(
            k * DT_S, (0.01 * k, 0, 0.45), (0, 0, 0, 1), (0.1, 0, 0), (0, 0, 0), 0.1, 0.0, feet
        )
    return recorder.finish('stopped', extra={'seed': 7})


def test_gzip_recording_round_trips_and_is_plain_json_after_decompression(tmp_path: Path):
    recording = _recording()
    packed = write_recording(tmp_path / 'run.json.gz', recording)
    plain = write_recording(tmp_path / 'run.json', recording)
    assert packed.read_bytes()[:2] == b'\x1f\x8b'
    # A plain JSON reader after decompression sees exactly the uncompressed document.
    document = json.loads(gzip.decompress(packed.read_bytes()))
    assert document == json.loads(plain.read_text())
    assert document[recording.key]['meta']['format_version'] == FORMAT_VERSION == 4
    assert read_recording(packed) == recording == read_recording(plain)
    assert packed.stat().st_size < plain.stat().st_size / 2


def test_the_same_run_gives_the_same_bytes(tmp_path: Path) -> None:
    """No file name and no time in the gzip header: a repeated run is byte-identical."""
    recording = _recording()
    (tmp_path / 'a').mkdir()
    (tmp_path / 'b').mkdir()
    first = write_recording(tmp_path / 'a' / 'run.json.gz', recording)
    second = write_recording(tmp_path / 'b' / 'run.json.gz', recording)
    assert first.read_bytes() == second.read_bytes()


def test_the_documented_one_liner_reads_it(tmp_path: Path) -> None:
    """`zcat run.json.gz | python -m json.tool` (docs/recording_format.md) prints the JSON."""
    path = write_recording(tmp_path / 'run.json.gz', _recording(50))
    shown = subprocess.run(
        f'zcat {path} | {sys.executable} -m json.tool',
        shell=True,
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    assert '"format": "foothold_recording"' in shown


def test_an_uncompressed_version_2_file_still_reads(tmp_path: Path) -> None:
    recording = _recording()
    path = write_recording(tmp_path / 'old.json', recording)
    document = json.loads(path.read_text())
    document[recording.key]['meta']['format_version'] = 2
    path.write_text(json.dumps(document))
    again = read_recording(path)
    assert again.footholds == recording.footholds and again.global_track == recording.global_track


def test_a_truncated_gzip_recording_is_refused_naming_the_file(tmp_path: Path) -> None:
    path = write_recording(tmp_path / 'run.json.gz', _recording())
    cut = tmp_path / 'cut.json.gz'
    cut.write_bytes(path.read_bytes()[:-100])
    with pytest.raises(RecordingFormatError, match=r'cut\.json\.gz: not a whole gzip file'):
        read_recording(cut)
