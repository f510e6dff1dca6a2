"""`foothold dataset build|plot` end to end: the CLI builds a file and writes PNG figures."""

from __future__ import annotations

from pathlib import Path

import h5py
import numpy as np
import pytest

from foothold_learning.dataset.plots import (
    fired_filters,
    heavy_slips_on_flat,
    plotted_label,
    rates_text,
)
from foothold_learning.errors import DatasetError
from foothold_recorder.recording import default_filename, write_recording
from foothold_sim.terrain import TerrainConfig, generate_terrain, save_terrain
from foothold_testing.synthetic_recordings import synthetic_recording
from process_supervisor.foothold_cli import main

PNG_MAGIC = b'\x89PNG\r\n\x1a\n'


def _campaign(root: Path) -> tuple[Path, Path]:
    terrain = generate_terrain(TerrainConfig(size_px=301), seed=5, terrain_id='t_plot')
    save_terrain(terrain, root / 'terrains')
    rng = np.random.default_rng(0)
    (root / 'rec').mkdir()
    for r in range(3):
        recording = synthetic_recording(
            't_plot',
            f'run-{r}',
            f'2024-05-01T12:00:0{r}.000Z',
            60,
            rng,
            start_xy=(-1.0, -0.6 + 0.5 * r),
            yaw_rad=0.2 * r,
            terrain=terrain,
        )
        write_recording(root / 'rec' / default_filename(recording.meta), recording)
    return root / 'terrains', root / 'rec'


@pytest.mark.slow
def test_cli_build_then_plot_writes_png_figures(tmp_path: Path, capsys) -> None:
    terrains, rec = _campaign(tmp_path)
    out = tmp_path / 'ds.h5'
    build = ['dataset', 'build', str(rec), '--terrains', str(terrains), '--out', str(out)]
    build.append('--no-progress')
    assert main(build) == 0
    assert '180 in' in capsys.readouterr().out
    assert main(build) == 2  # refuses to overwrite
    assert '--append' in capsys.readouterr().err
    assert main([*build, '--append']) == 0
    assert '3 already present' in capsys.readouterr().out
    figures = tmp_path / 'figures'
    assert main(['dataset', 'plot', str(out), '--out', str(figures)]) == 0
    names = sorted(p.name for p in figures.glob('*.png'))
    assert names == [
        'footholds_on_t_plot.png',
        'patches_filtered.png',
        'patches_heavy_slip.png',
        'patches_little_slip.png',
        'slip_histogram.png',
    ]
    for name in names:
        data = (figures / name).read_bytes()
        assert data.startswith(PNG_MAGIC) and len(data) > 5000, name
    assert (figures / 'last_build_report.json').is_file()
    rates = (figures / 'heavy_slip_rates.txt').read_text()
    assert 'ball centre (foot_slip_m):' in rates and 'contact (slip_m):' in rates


def test_cli_reports_missing_inputs(tmp_path: Path, capsys) -> None:
    code = main(
        [
            'dataset',
            'build',
            str(tmp_path / 'nothing'),
            '--terrains',
            str(tmp_path),
            '--out',
            str(tmp_path / 'ds.h5'),
            '--no-progress',
        ]
    )
    assert code == 2 and 'no recordings found' in capsys.readouterr().err
    assert not (tmp_path / 'ds.h5').exists()


def test_fired_filters_names_bits() -> None:
    assert fired_filters(0) == [] and fired_filters(5) == ['first_last', 'after_slip']


def test_heavy_slips_on_flat_patches_are_counted_per_label(tmp_path: Path) -> None:
    """Rows: heavy on flat, heavy at a step, heavy at a step under the contact label only,
    little slip on flat, heavy on flat but filtered. Only kept heavy slips count."""
    flat = np.zeros((20, 20))
    flat[0, 0] = 0.005  # rough ground: 5 mm of relief
    step = np.zeros((20, 20))
    step[:, 12:] = 0.03  # a 3 cm step just ahead of the centre
    patches = np.stack([flat, step, step, flat, flat]).astype(np.float32)
    with h5py.File(tmp_path / 'd.h5', 'w') as h5:
        group = h5.create_group('footholds')
        group['heightmap_raw_m'] = patches
        group['foot_slip_m'] = np.array([0.025, 0.03, 0.01, 0.01, 0.05], dtype=np.float32)
        group['slip_m'] = np.array([0.021, 0.03, 0.04, 0.01, 0.05], dtype=np.float32)
        group['has_foot_centre'] = np.ones(5, dtype=np.uint8)
        group['filter_flags'] = np.array([0, 0, 0, 0, 4], dtype=np.uint8)
    with h5py.File(tmp_path / 'd.h5', 'r') as h5:
        counts = heavy_slips_on_flat(h5)
        text = rates_text(h5)
    ball, contact = counts['ball centre (foot_slip_m)'], counts['contact (slip_m)']
    assert (ball['heavy'], ball['on_flat']) == (2, 1)
    assert ball['largest_m'] == pytest.approx(0.025)
    assert (contact['heavy'], contact['on_flat']) == (3, 1)
    assert contact['largest_m'] == pytest.approx(0.021)
    assert 'ball centre (foot_slip_m): 1 of 2, largest 0.0250 m' in text


def test_figures_show_the_ball_centre_label_unless_told_otherwise(tmp_path: Path) -> None:
    with h5py.File(tmp_path / 'd.h5', 'w') as h5:
        group = h5.create_group('footholds')
        group['slip_m'] = np.array([0.04, 0.01, 0.02], dtype=np.float32)
        group['foot_slip_m'] = np.array([0.005, 0.03, 0.01], dtype=np.float32)
        group['has_foot_centre'] = np.array([1, 1, 0], dtype=np.uint8)
    with h5py.File(tmp_path / 'd.h5', 'r') as h5:
        ball, ball_name = plotted_label(h5['footholds'], None)
        contact, contact_name = plotted_label(h5['footholds'], 'contact')
    np.testing.assert_allclose(ball[:2], [0.005, 0.03], rtol=1e-6)
    assert np.isnan(ball[2]) and 'foot_slip_m' in ball_name  # no ball centre recorded
    np.testing.assert_allclose(contact, [0.04, 0.01, 0.02], rtol=1e-6)
    assert 'slip_m' in contact_name and 'foot' not in contact_name
    with h5py.File(tmp_path / 'old.h5', 'w') as h5:
        h5.create_group('footholds')['slip_m'] = np.array([0.04], dtype=np.float32)
        assert 'contact-point' in plotted_label(h5['footholds'], None)[1]
        with pytest.raises(DatasetError, match='--target contact'):
            plotted_label(h5['footholds'], 'foot')
