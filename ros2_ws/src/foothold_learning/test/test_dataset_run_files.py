"""Dataset inputs by run file: .json.gz (format 3), plain .json (older), a bag beside them."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from foothold_learning.dataset import build_dataset
from foothold_learning.dataset.inputs import discover_inputs
from foothold_msgs_py.run_files import MCAP_MAGIC
from foothold_recorder.recording import write_recording
from foothold_sim.terrain import TerrainConfig, generate_terrain, save_terrain
from foothold_testing.synthetic_recordings import synthetic_recording

FOOTHOLDS_PER_RUN = 30


def bag_warnings(report) -> list[dict[str, str]]:
    """The build's warnings about bags (synthetic runs also draw one for no terrain hash)."""
    return [w for w in report.warnings if 'its bag' in w['reason']]


@pytest.fixture(scope='module')
def runs(tmp_path_factory) -> tuple[Path, Path]:
    """A terrain and two runs: run-0 gzip (format 3), run-1 plain JSON (an older recording)."""
    root = tmp_path_factory.mktemp('run_files')
    terrain = generate_terrain(TerrainConfig(size_px=301), seed=3, terrain_id='t_a')
    save_terrain(terrain, root / 'terrains')
    rng = np.random.default_rng(5)
    rec = root / 'rec'
    rec.mkdir()
    for r, suffix in enumerate(('.json.gz', '.json')):
        recording = synthetic_recording(
            't_a',
            f'run-{r}',
            f'2024-05-01T12:00:0{r}.000+00:00',
            FOOTHOLDS_PER_RUN,
            rng,
            start_xy=(-0.6, -0.5 + 0.3 * r),
            terrain=terrain,
        )
        write_recording(rec / f'run-{r}{suffix}', recording)
    return root / 'terrains', rec


def test_both_formats_are_found_and_a_bag_is_read_only_alone(runs, tmp_path: Path) -> None:
    _, rec = runs
    (rec / 'run-0.mcap').write_bytes(MCAP_MAGIC + b'data' + MCAP_MAGIC)
    (rec / 'run-9.mcap').write_bytes(MCAP_MAGIC + b'data' + MCAP_MAGIC)
    try:
        files, skipped = discover_inputs([rec])
    finally:
        (rec / 'run-0.mcap').unlink()
        (rec / 'run-9.mcap').unlink()
    assert [p.name for p in files] == ['run-0.json.gz', 'run-1.json', 'run-9.mcap']
    assert skipped == []


def test_gzip_and_plain_recordings_build_into_one_dataset(runs, tmp_path: Path) -> None:
    terrains, rec = runs
    report = build_dataset([rec], terrains, tmp_path / 'ds.h5')
    assert report.inputs_read == 2 and not report.skipped and not bag_warnings(report)
    assert report.footholds_in == 2 * FOOTHOLDS_PER_RUN


def test_a_cut_bag_beside_a_whole_recording_builds_with_a_warning_naming_the_bag(
    runs, tmp_path: Path
) -> None:
    terrains, rec = runs
    cut = rec / 'run-0.mcap'
    cut.write_bytes(MCAP_MAGIC + b'chunk cut by a crash')
    try:
        report = build_dataset([rec], terrains, tmp_path / 'ds.h5')
    finally:
        cut.unlink()
    assert report.inputs_read == 2 and not report.skipped
    assert len(bag_warnings(report)) == 1
    warning = bag_warnings(report)[0]
    assert Path(warning['path']).name == 'run-0.json.gz'
    assert f'its bag {cut} is truncated' in warning['reason']
    assert f'warning {warning["path"]}: its bag {cut} is truncated' in report.summary()
