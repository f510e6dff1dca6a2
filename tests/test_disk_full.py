"""A disk that fills during a run, on a real small file system (a size-limited tmpfs).

Real graphs (one process each) doing short numbered runs in lockstep. Session 1 records run
0. Session 2 (runs 0-1) starts with room to spare; once its run is being written, another
file fills the file system to the last byte. The run in progress must be discarded (no file of it
under a final name, its hidden files gone), the campaign must stop with one line and exit 1
without a restart, and the run of session 1 must be byte for byte what it was. After the
filler is deleted, the same command resumes and records run 1.
"""

from __future__ import annotations

import errno
import hashlib
import json
import os
import re
import shutil
import subprocess
import threading
import time
from collections.abc import Iterator
from pathlib import Path

import pytest
from rclpy.serialization import serialize_message
from synthetic_states import crawl_states

from foothold_msgs_py.run_files import is_recording
from foothold_recorder.errors import DiskFullError
from foothold_recorder.run_session import RecorderConfig, RecorderSession
from foothold_sim.terrain import TerrainConfig, generate_terrain, save_terrain
from foothold_testing.short_runs import TERRAIN_SIZE_PX, ShortRuns, collect_argv
from process_supervisor.campaign import read_events
from process_supervisor.cli import main as collect_main
from process_supervisor.verify import verify_recordings

# Domains of this test only (faults 210+, reproducible 216+, one process 224+).
DOMAIN_ID_BASE = 230
SEED = 7
# Room for the campaign's own disk estimate of one run left (400 footholds of full-length
# runs, about 37 MB) and a few short runs; filled to the last byte during session 2.
TMPFS_SIZE = '64m'
FILL_BLOCKS = (1024 * 1024, 4096)  # write large blocks, then pages, until ENOSPC
RUN_IN_PROGRESS_TIMEOUT_S = 120.0
LEFT_FREE_BYTES = 64 * 1024  # for the recorder alone: a few compressed chunks fit, not a run


@pytest.fixture
def small_disk(tmp_path: Path) -> Iterator[Path]:
    """A tmpfs of TMPFS_SIZE mounted for this test; skipped where mounting is not allowed."""
    mount_point = tmp_path / 'small_disk'
    mount_point.mkdir()
    if shutil.which('mount') is None:
        pytest.skip('no mount command here: the disk-full test needs a real small file system')
    done = subprocess.run(
        ['mount', '-t', 'tmpfs', '-o', f'size={TMPFS_SIZE}', 'tmpfs', str(mount_point)],
        capture_output=True,
        text=True,
    )
    if done.returncode != 0:
        pytest.skip(
            f'cannot mount a tmpfs here ({done.stderr.strip() or done.returncode}; it needs'
            ' root): the disk-full test needs a real small file system'
        )
    try:
        yield mount_point
    finally:
        subprocess.run(['umount', '-l', str(mount_point)], check=False)


def fill(path: Path) -> int:
    """Write `path` until the file system is full; the bytes written."""
    written = 0
    with open(path, 'wb', buffering=0) as out:
        for block in FILL_BLOCKS:
            chunk = b'\0' * block
            while True:
                try:
                    written += out.write(chunk)
                except OSError as err:
                    assert err.errno == errno.ENOSPC
                    break
    return written


def fill_when_a_run_is_written(recordings: Path, filler: Path, filled: list[int]) -> None:
    """Wait for a run in progress (a hidden .partial) in session 2, then fill the disk."""
    deadline = time.monotonic() + RUN_IN_PROGRESS_TIMEOUT_S
    while time.monotonic() < deadline:
        if any(p.name.endswith('.partial') for p in recordings.glob('s002-*/.*')):
            filled.append(fill(filler))
            return
        time.sleep(0.05)


def digests(recordings: Path) -> dict[str, str]:
    """sha256 of every file under a final name."""
    return {
        str(p.relative_to(recordings)): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(recordings.rglob('*'))
        if p.is_file() and not p.name.startswith('.')
    }


def test_a_full_disk_discards_the_run_stops_the_campaign_and_a_resume_finishes(
    small_disk: Path, tmp_path: Path, capfd: pytest.CaptureFixture[str]
) -> None:
    terrains = tmp_path / 'terrains'  # outside the small disk
    save_terrain(generate_terrain(TerrainConfig(size_px=TERRAIN_SIZE_PX), seed=11), terrains)
    campaign = small_disk / 'campaign'
    recordings = campaign / 'recordings'

    def collect(runs: int) -> int:
        argv = collect_argv(terrains, campaign, DOMAIN_ID_BASE, '--runs', str(runs))
        return collect_main([*argv, '--seed', str(SEED)], graph_builder=ShortRuns('one'))

    assert collect(1) == 0
    before = digests(recordings)
    assert any(is_recording(Path(name).name) for name in before)
    capfd.readouterr()

    filler = small_disk / 'filler'
    filled: list[int] = []
    thread = threading.Thread(
        target=fill_when_a_run_is_written, args=(recordings, filler, filled), daemon=True
    )
    thread.start()
    started = time.monotonic()
    code = collect(2)
    thread.join(timeout=5)
    err = capfd.readouterr().err
    assert filled, 'no run of session 2 was seen in progress'
    assert code == 1
    last = err.strip().splitlines()[-1]
    assert re.search(
        r'error: the disk is full, no space left on the device of .*recordings/s002-w0'
        r' \(\d+(\.\d+)? [kMG]B free\): the run in progress was discarded and its hidden'
        r' files removed \(\d+(\.\d+)? [kMG]B\)',
        last,
    ), last
    events = list(read_events(campaign / 'events.jsonl'))
    session2 = [e for e in events if e.get('session') == 's002']
    assert [e['event'] for e in session2 if e['event'] in ('disk_full', 'restart')] == [
        'disk_full'
    ]  # never retried as a crash
    assert any(e['event'] == 'failed' and 'no space' in e['reason'] for e in session2)
    assert time.monotonic() - started < RUN_IN_PROGRESS_TIMEOUT_S
    # The lost run left nothing: no hidden file, and no file under a final name is cut.
    assert not [p for p in recordings.rglob('.*') if p.is_file()]
    report = verify_recordings(recordings)
    assert report.verified and not report.unpaired, report.to_json()
    after = digests(recordings)
    assert {k: after[k] for k in before} == before  # session 1's run: unchanged

    filler.unlink()
    assert collect(2) == 0  # resumes on the same folder: the run left is done
    report = verify_recordings(recordings)
    assert report.verified and report.runs_complete == 2
    assert {k: digests(recordings)[k] for k in before} == before
    summary = json.loads((campaign / 'summary.json').read_text())
    disk = json.loads((campaign / 'campaign.json').read_text())['disk']
    assert summary['bytes_per_foothold'] == disk['bytes_per_foothold'] > 0
    assert disk['bytes_in_whole_runs'] == report.bytes_complete


def test_the_recorder_discards_the_run_in_progress_on_a_full_disk(small_disk: Path) -> None:
    """The recorder alone (no graph): the write that fails leaves no file of the run at all."""
    out = small_disk / 'recordings'
    session = RecorderSession(RecorderConfig(out))
    filler = small_disk / 'filler'
    fill(filler)
    os.truncate(filler, filler.stat().st_size - LEFT_FREE_BYTES)
    run_id = session.start('terrain_000')
    with pytest.raises(DiskFullError, match=rf'run {run_id} was discarded, nothing of it is kept'):
        for state in crawl_states(n_cycles=40):
            session.on_state(serialize_message(state))
        session.stop('done')
    assert not session.recording
    assert list(out.iterdir()) == []  # no final name, no hidden temporary
