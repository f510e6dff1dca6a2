"""The ball-centre label and centre, old recordings, and recordings bound to their terrain.

Every case writes real recording files and builds a real HDF5 dataset from them.
"""

from __future__ import annotations

import dataclasses
import warnings
from pathlib import Path

import h5py
import numpy as np
import pytest

from foothold_learning.dataset import DatasetConfig, build_dataset
from foothold_learning.dataset.reader import load_dataset
from foothold_learning.errors import DatasetError
from foothold_recorder.recording import default_filename, write_recording
from foothold_recorder.terrain_binding import terrain_binding
from foothold_sim.terrain import TerrainConfig, generate_terrain, save_terrain
from foothold_testing.synthetic_recordings import FOOT_RADIUS_M, synthetic_recording

N_FOOTHOLDS = 16
PLANTED = 8  # the foothold that slides or hops
SLIDE_M = 0.03
EDGE_OFFSET_M = 0.018  # first loaded contact on the step edge, beside the ball
BALL_MOTION_M = 0.001
BRUSH_N = 3.0  # a swinging foot brushing a step face, below contract.LOADED_CONTACT_FORCE_N


@pytest.fixture(scope='module')
def terrains(tmp_path_factory) -> Path:
    """Terrain t_a, and the same id with another seed in a second folder."""
    root = tmp_path_factory.mktemp('terrains')
    for folder, seed in (('right', 1), ('wrong', 2)):
        save_terrain(
            generate_terrain(TerrainConfig(size_px=201), seed=seed, terrain_id='t_a'),
            root / folder,
        )
    return root


def _recording(run: str, with_foot_centre: bool = True, terrain: dict | None = None):
    rng = np.random.default_rng(len(run))
    rec = synthetic_recording(
        't_a',
        run,
        f'2024-05-01T12:00:0{len(run) % 10}.000+00:00',
        N_FOOTHOLDS,
        rng,
        start_xy=(-0.4, 0.0),
        yaw_rad=0.3,
        slip_m=np.zeros(N_FOOTHOLDS),
        roll_noise_m=0.0,
        with_foot_centre=with_foot_centre,
    )
    return dataclasses.replace(rec, meta=dataclasses.replace(rec.meta, terrain=terrain))


def _plant(rec, contact: np.ndarray, centre: np.ndarray):
    footholds = list(rec.footholds)
    footholds[PLANTED] = dataclasses.replace(
        footholds[PLANTED], foot_position=contact, foot_centre=centre
    )
    return dataclasses.replace(rec, footholds=tuple(footholds))


def _build(tmp_path: Path, recordings, terrains: Path, **config) -> Path:
    folder = tmp_path / 'rec'
    folder.mkdir(exist_ok=True)
    for rec in recordings:
        write_recording(folder / default_filename(rec.meta), rec)
    out = tmp_path / 'd.h5'
    build_dataset([folder], terrains, out, config=DatasetConfig(**config))
    return out


def _row(path: Path, name: str) -> np.ndarray:
    with h5py.File(path, 'r') as h5:
        return h5['footholds'][name][()]


@pytest.mark.slow
def test_planted_slide_is_large_under_both_labels(tmp_path: Path, terrains: Path) -> None:
    rec = _recording('slide')
    ball = rec.footholds[PLANTED].foot_centre.copy()
    ramp = np.linspace(0.0, 1.0, ball.shape[0])[:, None]
    ball[:, :2] += ramp * [SLIDE_M, 0.0]  # the whole foot slides 3 cm along +x
    contact = ball - (0.0, 0.0, FOOT_RADIUS_M)
    out = _build(tmp_path, [_plant(rec, contact, ball)], terrains / 'right')
    assert _row(out, 'foot_slip_m')[PLANTED] == pytest.approx(SLIDE_M, abs=1e-6)
    assert _row(out, 'slip_m')[PLANTED] == pytest.approx(SLIDE_M, abs=1e-6)
    others = np.delete(_row(out, 'foot_slip_m'), PLANTED)
    assert np.all(others < 1e-6)


def test_planted_edge_hop_is_large_only_under_the_contact_label(
    tmp_path: Path, terrains: Path
) -> None:
    rec = _recording('edge_hop')
    ball = rec.footholds[PLANTED].foot_centre.copy()
    ball[1:, 0] += BALL_MOTION_M  # the ball settles by a millimetre
    contact = ball - (0.0, 0.0, FOOT_RADIUS_M)
    contact[0, 1] += EDGE_OFFSET_M  # touchdown on the edge beside the ball ...
    contact[0, 2] += 0.01  # ... and higher; one sample later it is under the ball
    out = _build(tmp_path, [_plant(rec, contact, ball)], terrains / 'right')
    foot_slip, slip = _row(out, 'foot_slip_m')[PLANTED], _row(out, 'slip_m')[PLANTED]
    assert foot_slip == pytest.approx(BALL_MOTION_M, abs=1e-6)
    assert slip > 0.02
    centre = _row(out, 'patch_centre_m')[PLANTED]
    np.testing.assert_allclose(centre, ball[0], atol=1e-12)  # patch on the ball, not the edge
    contact_out = tmp_path / 'contact'
    contact_out.mkdir()
    again = _build(
        contact_out, [_plant(rec, contact, ball)], terrains / 'right', patch_centre='contact'
    )
    np.testing.assert_allclose(_row(again, 'patch_centre_m')[PLANTED], contact[0], atol=1e-12)
    both = load_dataset(out)
    assert both.target == 'foot' and both.slip_m[PLANTED] == pytest.approx(foot_slip)
    assert load_dataset(out, 'contact').slip_m[PLANTED] == pytest.approx(slip)
    np.testing.assert_array_equal(both.contact_slip_m, _row(out, 'slip_m'))


def test_light_brushes_at_both_ends_are_left_out_of_both_labels(
    tmp_path: Path, terrains: Path
) -> None:
    rec = _recording('brush')
    ball = rec.footholds[PLANTED].foot_centre.copy()
    ball[0, 0] -= SLIDE_M  # touchdown brush 3 cm behind, lift-off scrape 3 cm ahead
    ball[-1, 0] += SLIDE_M
    contact = ball - (0.0, 0.0, FOOT_RADIUS_M)
    planted = _plant(rec, contact, ball)
    footholds = list(planted.footholds)
    force = footholds[PLANTED].force_profile.copy()
    force[[0, -1], 2] = BRUSH_N
    footholds[PLANTED] = dataclasses.replace(footholds[PLANTED], force_profile=force)
    out = _build(
        tmp_path, [dataclasses.replace(planted, footholds=tuple(footholds))], terrains / 'right'
    )
    assert _row(out, 'foot_slip_m')[PLANTED] < 1e-6
    assert _row(out, 'slip_m')[PLANTED] < 1e-6
    np.testing.assert_allclose(_row(out, 'patch_centre_m')[PLANTED], ball[1], atol=1e-12)


def test_version_1_recordings_are_kept_marked_absent(tmp_path: Path, terrains: Path) -> None:
    recordings = [_recording('new'), _recording('old_v1', with_foot_centre=False)]
    out = _build(tmp_path, recordings, terrains / 'right')
    has = _row(out, 'has_foot_centre').astype(bool)
    assert has.sum() == N_FOOTHOLDS and (~has).sum() == N_FOOTHOLDS
    assert np.isnan(_row(out, 'foot_slip_m')[~has]).all()
    with pytest.warns(UserWarning, match=f'dropped {N_FOOTHOLDS} of {2 * N_FOOTHOLDS}'):
        foot = load_dataset(out, 'foot')
    assert len(foot) == N_FOOTHOLDS and foot.rows_dropped == N_FOOTHOLDS
    assert np.isfinite(foot.slip_m).all()
    contact_only = tmp_path / 'contact'
    contact_only.mkdir()
    centred_on_contact = _build(
        contact_only, recordings, terrains / 'right', patch_centre='contact'
    )
    with warnings.catch_warnings():
        warnings.simplefilter('error')
        assert len(load_dataset(centred_on_contact, 'contact')) == 2 * N_FOOTHOLDS


def test_a_recording_of_another_terrain_is_refused_naming_both_hashes(
    tmp_path: Path, terrains: Path
) -> None:
    bound = terrain_binding(terrains / 'right', 't_a')
    wrong = terrain_binding(terrains / 'wrong', 't_a')['png_sha256']
    recordings = [_recording('bound', terrain=bound), _recording('unbound')]
    folder = tmp_path / 'rec'
    folder.mkdir()
    for rec in recordings:
        write_recording(folder / default_filename(rec.meta), rec)
    ok = build_dataset([folder], terrains / 'right', tmp_path / 'ok.h5')
    assert ok.inputs_read == 2 and not ok.skipped
    assert [w['reason'] for w in ok.warnings] == [
        'recording has no terrain hash (recorded before format 2 or without a terrain '
        "folder): terrain 't_a' accepted unchecked"
    ]
    refused = build_dataset([folder], terrains / 'wrong', tmp_path / 'refused.h5')
    assert refused.inputs_read == 1 and len(refused.skipped) == 1
    reason = refused.skipped[0]['reason']
    assert bound['png_sha256'] in reason and wrong in reason
    assert 'bound' in refused.skipped[0]['path']
    assert 'heavy slip' in refused.summary() and 'accepted unchecked' in refused.summary()


def test_target_foot_on_a_dataset_without_ball_labels_says_what_to_do(campaign_dataset) -> None:
    with pytest.raises(DatasetError, match='--target contact'):
        load_dataset(campaign_dataset, 'foot')
    assert load_dataset(campaign_dataset).target == 'contact'


@pytest.fixture
def campaign_dataset(tmp_path: Path) -> Path:
    """A dataset in the older layout (no foot_slip_m), as foothold_testing writes it."""
    from foothold_testing.synthetic_datasets import SyntheticConfig, write_synthetic

    return write_synthetic(
        tmp_path / 'old.h5', SyntheticConfig(n_terrains=1, runs_per_terrain=2, seed=1)
    )


def test_cli_builds_either_centre_and_reports_both_rates(
    tmp_path: Path, terrains: Path, capsys
) -> None:
    from foothold_learning.dataset.plots import heavy_slip_rates
    from foothold_learning.dataset_cli import main

    folder = tmp_path / 'rec'
    folder.mkdir()
    rec = _recording('cli')
    write_recording(folder / default_filename(rec.meta), rec)
    out = tmp_path / 'c.h5'
    assert (
        main(
            [
                'dataset',
                'build',
                str(folder),
                '--terrains',
                str(terrains / 'right'),
                '--out',
                str(out),
                '--centre',
                'contact',
                '--no-progress',
            ]
        )
        == 0
    )
    assert 'ball-centre label (foot_slip_m) 0 of 8' in capsys.readouterr().out
    with h5py.File(out, 'r') as h5:
        assert h5['footholds/heightmap'].attrs['patch_centre'] == 'contact'
        rates = heavy_slip_rates(h5)
    assert rates['ball centre (foot_slip_m)'] == {'footholds': 8, 'heavy': 0, 'rate': 0.0}
    assert rates['contact (slip_m)']['footholds'] == 8
