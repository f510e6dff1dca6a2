"""The CLI error convention, table-driven (docs/reliability.md).

Every case runs one `foothold` command on bad input and gives its exit code and its one
line on stderr; the files it was given stay byte-for-byte the same (sha256) and no file or
folder appears. Most cases fail before any heavy work, so the table runs in seconds.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import os
import shutil
import signal
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import h5py
import numpy as np
import pytest

from foothold_recorder.recording import default_filename, write_recording
from foothold_sim.terrain import TerrainConfig, generate_terrain, save_terrain
from foothold_testing.synthetic_datasets import SyntheticConfig, write_synthetic
from foothold_testing.synthetic_recordings import synthetic_recording
from foothold_testing.waiting import wait_until
from process_supervisor.foothold_cli import main

TERRAIN_PX = 301  # 3 m: big enough for a synthetic run, far too small for the 9.9 m rim
SMALL_DATASET = SyntheticConfig(n_terrains=2, runs_per_terrain=4, footholds_per_run=(20, 30))
INTERRUPT_TIMEOUT_S = 30.0


@dataclass(frozen=True)
class Case:
    """One command line, its exit code and a fragment of its one stderr line."""

    name: str
    argv: str  # {root} is replaced by the fixture folder
    code: int
    message: str


CASES = [
    Case('unknown command', 'bogus', 2, "invalid choice: 'bogus'"),
    Case(
        'bag export missing bag',
        'bag export {root}/nope.mcap --out {root}/view.mcap',
        2,
        'no such bag',
    ),
    Case(
        'bag export not a bag',
        'bag export {root}/afile --out {root}/view.mcap',
        2,
        'not a complete MCAP bag',
    ),
    Case(
        'missing flag',
        'train {root}/ds.h5 --model svr',
        2,
        'the following arguments are required: --out; see foothold train --help',
    ),
    Case(
        'terrain negative seed',
        'terrain generate --count 1 --seed -1 --out {root}/new',
        2,
        '--seed -1 is out of range',
    ),
    Case(
        'terrain count unbounded',
        'terrain generate --count 1000000000 --seed 1 --out {root}/new',
        2,
        '--count 1000000000 is outside [1, 1000]',
    ),
    Case(
        'terrain size beyond memory',
        'terrain generate --count 1 --seed 1 --size-px 100000 --out {root}/new',
        2,
        'size_px=100000 must be in [3, 8193]',
    ),
    Case(
        'terrain prefix too long for a terrain id',
        'terrain generate --count 1 --seed 1 --size-px 65 --out {root}/new --prefix ' + 'p' * 300,
        2,
        '--prefix has 300 characters: its terrain ids would have 304, the recorder takes at most',
    ),
    Case(
        'terrain out under a file',
        'terrain generate --count 1 --seed 1 --out {root}/afile/new',
        2,
        'is a file, not a folder',
    ),
    Case(
        'terrain out is a file',
        'terrain generate --count 1 --seed 1 --out {root}/afile',
        2,
        'is a file, not a folder',
    ),
    Case(
        'terrain out unwritable',
        'terrain generate --count 1 --seed 1 --out /proc/new',
        2,
        'cannot write in /proc',
    ),
    Case(
        'terrain would overwrite',
        'terrain generate --count 1 --seed 1 --out {root}/terrains --size-px 65',
        2,
        'refusing to overwrite',
    ),
    Case(
        'terrain unknown family',
        'terrain generate --count 1 --seed 1 --size-px 201 --out {root}/new --family lava',
        2,
        "argument --family: invalid choice: 'lava'",
    ),
    Case(
        'terrain level off the ladder',
        'terrain generate --count 1 --seed 1 --size-px 201 --out {root}/new --family stones '
        '--level 7',
        2,
        'level 7 is not on the stones ladder; pass --level 1..6',
    ),
    Case(
        'terrain difficulty out of range',
        'terrain generate --count 1 --seed 1 --size-px 201 --out {root}/new --family stairs '
        '--step-m 0.5',
        2,
        'step_m=0.5 must be in [0.01, 0.3]',
    ),
    Case(
        'terrain stone smaller than the ball',
        'terrain generate --count 1 --seed 1 --size-px 201 --out {root}/new --family stones '
        '--stone-min-m 0.03',
        2,
        'stone_min_m=0.03 must be in [0.05, 2]',
    ),
    Case(
        'terrain family pattern does not fit',
        'terrain generate --count 1 --seed 1 --size-px 201 --out {root}/new --family gaps '
        '--spacing-m 1.0',
        2,
        'but the half side is 1.00 m. Pass a larger --size-px',
    ),
    Case(
        'terrain parameter of another family',
        'terrain generate --count 1 --seed 1 --size-px 201 --out {root}/new --family gaps '
        '--step-m 0.05',
        2,
        '--step-m is not a parameter of --family gaps',
    ),
    Case(
        'terrain slope on a family',
        'terrain generate --count 1 --seed 1 --size-px 201 --out {root}/new --family stones '
        '--slope-deg 5',
        2,
        '--slope-deg and --step-height-m belong to the thesis family',
    ),
    Case(
        'terrain info of a missing terrain',
        'terrain info {root}/terrains/nope.json',
        2,
        'terrain sidecar {root}/terrains/nope.json is missing',
    ),
    Case(
        'build out under a file',
        'dataset build {root}/recordings --terrains {root}/terrains --out {root}/afile/ds.h5',
        2,
        'is a file, not a folder',
    ),
    Case(
        'build out unwritable',
        'dataset build {root}/recordings --terrains {root}/terrains --out /proc/ds.h5',
        2,
        'cannot write in /proc',
    ),
    Case(
        'build reads nothing: no terrains',
        'dataset build {root}/recordings --terrains '
        '{root}/missing --out {root}/out.h5 --no-progress',
        2,
        'read none of the 1 recordings, so no dataset was written',
    ),
    Case(
        'build reads nothing: corrupt',
        'dataset build {root}/corrupt --terrains '
        '{root}/terrains --out {root}/out.h5 --no-progress',
        2,
        'read none of the 2 recordings',
    ),
    Case(
        'recording format_version string',
        'dataset build {root}/corrupt/run_v1.json '
        '--terrains {root}/terrains --out {root}/out.h5 --no-progress',
        2,
        "format_version is '1', not an integer",
    ),
    Case(
        'build no recordings',
        'dataset build {root}/missing --terrains {root}/terrains --out {root}/out.h5',
        2,
        'no recordings found',
    ),
    Case(
        'train empty rebalanced set',
        'train {root}/ds.h5 --model svr --out {root}/new/m --boundary-m 5 --quiet',
        2,
        'no footholds above the boundary 5 m in the train and '
        'val set; lower --boundary-m or pass --no-rebalance',
    ),
    Case(
        'train unknown holdout terrain names the choices',
        'train {root}/ds.h5 --model svr --out {root}/m --holdout-terrain nope',
        2,
        "holdout terrain 'nope' has no filtered footholds; pass one of terrain00, terrain01",
    ),
    Case(
        'report campaign that is a file',
        'report --campaign {root}/afile',
        2,
        'campaign directory {root}/afile is a file, not a folder',
    ),
    Case(
        'train out under a file',
        'train {root}/ds.h5 --model svr --out {root}/afile/m',
        2,
        'is a file, not a folder',
    ),
    Case(
        'train out unwritable',
        'train {root}/ds.h5 --model svr --out /proc/m',
        2,
        'cannot write in /proc',
    ),
    Case(
        'train nan flag',
        'train {root}/ds.h5 --model svr --out {root}/m --boundary-m nan',
        2,
        '--boundary-m nan is not a finite number',
    ),
    Case(
        'scoremap heading nan',
        'scoremap {root}/terrains/terrain_000.png --models '
        '{root}/models --heading nan --out {root}/maps',
        2,
        '--heading nan is not a finite number',
    ),
    Case(
        'scoremap out under a file',
        'scoremap {root}/terrains/terrain_000.png --models '
        '{root}/models --heading 0 --out {root}/afile/maps',
        2,
        'is a file, not a folder',
    ),
    Case(
        'scoremap out unwritable',
        'scoremap {root}/terrains/terrain_000.png --models '
        '{root}/models --heading 0 --out /proc/maps',
        2,
        'cannot write in /proc',
    ),
    Case(
        'scoremap truncated png',
        'scoremap {root}/broken/cut.png --models {root}/models --heading 0 --out {root}/maps',
        2,
        'cannot be decoded as a PNG image (truncated',
    ),
    Case(
        'scoremap height array with NaN',
        'scoremap {root}/broken/holes.npy --models {root}/models --heading 0 --out {root}/maps',
        2,
        'holes.npy has 1 heights that are NaN or infinite',
    ),
    Case(
        'scoremap .npy that is not an array',
        'scoremap {root}/broken/junk.npy --models {root}/models --heading 0 --out {root}/maps',
        2,
        'junk.npy is not a .npy array of heights in metres (',
    ),
    Case(
        'terrain format_version string',
        'scoremap {root}/broken/v1.png --models {root}/models --heading 0 --out {root}/maps',
        2,
        "format_version is '1', not an integer",
    ),
    Case(
        'scoremap svr pickle truncated',
        'scoremap {root}/terrains/terrain_000.png --models {root}/models_cut --heading 0 '
        '--out {root}/maps',
        2,
        'svr.joblib cannot be read (',
    ),
    Case(
        'scoremap svr pickle of another object',
        'scoremap {root}/terrains/terrain_000.png --models {root}/models_dict --heading 0 '
        '--out {root}/maps',
        2,
        'svr.joblib holds a dict, not the SVR pipeline',
    ),
    Case(
        'scoremap cnn weights of another shape',
        'scoremap {root}/terrains/terrain_000.png --models {root}/models_shape --heading 0 '
        '--out {root}/maps',
        2,
        'cnn.pt does not match the architecture in',
    ),
    Case(
        'scoremap cnn weights garbage',
        'scoremap {root}/terrains/terrain_000.png --models {root}/models_junk --heading 0 '
        '--out {root}/maps',
        2,
        'cnn.pt cannot be read (',
    ),
    Case(
        'scoremap model sidecar not json',
        'scoremap {root}/terrains/terrain_000.png --models {root}/models_badjson --heading 0 '
        '--out {root}/maps',
        2,
        'cnn.json cannot be read (JSONDecodeError',
    ),
    Case(
        'evaluate out under a file',
        'evaluate --dataset {root}/ds.h5 --models {root}/models --out {root}/afile/eval',
        2,
        'is a file, not a folder',
    ),
    Case(
        'evaluate out unwritable',
        'evaluate --dataset {root}/ds.h5 --models {root}/models --out /proc/eval',
        2,
        'cannot write in /proc',
    ),
    Case(
        'train zero epochs',
        'train {root}/ds.h5 --model cnn --out {root}/m --epochs 0',
        2,
        'argument --epochs: 0 is out of range; pass at least 1',
    ),
    Case(
        'train svr C not positive',
        'train {root}/ds.h5 --model svr --out {root}/m --svr-c 0',
        2,
        'argument --svr-c: 0 is outside (0, inf]',
    ),
    Case(
        'scoremap zero threads',
        'scoremap {root}/terrains/terrain_000.png --models {root}/models --heading 0 '
        '--out {root}/maps --threads 0',
        2,
        'argument --threads: 0 is out of range; pass at least 1, at most 256',
    ),
    Case(
        'scoremap negative slow region',
        'scoremap {root}/terrains/terrain_000.png --models {root}/models --heading 0 '
        '--out {root}/maps --slow-region -5',
        2,
        'argument --slow-region: -5 is out of range',
    ),
    Case(
        'walk-eval no runs',
        'walk-eval --terrains {root}/terrains --arms nominal --out {root}/we --runs-per-terrain 0',
        2,
        'argument --runs-per-terrain: 0 is out of range',
    ),
    Case(
        'walk-eval no workers',
        'walk-eval --terrains {root}/terrains --arms nominal --out {root}/we --workers 0',
        2,
        'argument --workers: 0 is out of range',
    ),
    Case(
        'walk-eval footholds per arm of zero',
        'walk-eval --terrains {root}/terrains --arms nominal --out {root}/we '
        '--footholds-per-arm 0',
        2,
        'argument --footholds-per-arm: 0 is out of range',
    ),
    Case(
        'walk-eval unknown backend',
        'walk-eval --terrains {root}/terrains --arms nominal --out {root}/we --backend slurm',
        2,
        "argument --backend: invalid choice: 'slurm'",
    ),
    Case(
        'walk-eval terrain too small for the rim',
        'walk-eval --terrains {root}/terrains --arms nominal --out {root}/we',
        2,
        'is too small for the rim: a start at',
    ),
    Case(
        'walk-eval damaged model, before any trial',
        'walk-eval --terrains {root}/terrains --arms nominal,svr --models {root}/models_cut '
        '--rim-diameter-m 1 --out {root}/we',
        2,
        'svr.joblib cannot be read (',
    ),
    Case(
        'walk-eval model that cannot score, before any trial',
        'walk-eval --terrains {root}/terrains --arms nominal,svr --models {root}/models_dict '
        '--rim-diameter-m 1 --out {root}/we',
        2,
        'svr.joblib holds a dict',
    ),
    Case(
        'train dataset of a newer schema',
        'train {root}/ds_new.h5 --model svr --out {root}/m',
        2,
        'ds_new.h5 has schema version 99, newer than this reader',
    ),
    Case(
        'build append to a file that is not HDF5',
        'dataset build {root}/recordings --terrains {root}/terrains --out {root}/afile --append',
        2,
        'afile is not an HDF5 file; --append to a dataset',
    ),
    Case(
        'build append to a file that is not a dataset, named as given (not its temporary)',
        'dataset build {root}/recordings --terrains {root}/terrains --out {root}/ds_new.h5 '
        '--append --no-progress',
        2,
        '/ds_new.h5 is not a foothold dataset (format attribute None)',
    ),
    Case(
        'run unknown executable',
        'run no_such_package no_such_node',
        2,
        "foothold run: error: no executable 'no_such_node' in package 'no_such_package'",
    ),
    Case(
        'collect ray cpus not positive, before the campaign folder',
        'collect --backend ray --ray-cpus-per-worker 0 --terrains {root}/terrains '
        '--out {root}/campaign --duration 10s',
        2,
        '--ray-cpus-per-worker must be > 0, got 0.0',
    ),
    Case(
        'collect ray restarts below -1',
        'collect --backend ray --ray-max-restarts -5 --terrains {root}/terrains '
        '--out {root}/campaign --duration 10s',
        2,
        '--ray-max-restarts must be >= 0, or -1 for no limit',
    ),
    Case(
        'collect ray shared terrains without terrains',
        'collect --backend ray --ray-shared-terrains --out {root}/campaign --duration 10s',
        2,
        '--ray-shared-terrains needs --terrains DIR',
    ),
    Case(
        'collect terrain id the recorder refuses',
        'collect --terrains {root}/spaced --out {root}/campaign --duration 10s',
        2,
        "terrain_id 'a b' has characters other than A-Z a-z 0-9 _ -",
    ),
    Case(
        'collect explore radius beyond the selector reach',
        'collect --terrains {root}/terrains --out {root}/campaign --runs 2 --explore-radius-m 0.2',
        2,
        "explore radius 0.2 m is larger than the foothold selector's reach 0.15 m",
    ),
    Case(
        'train failure target on a dataset without the outcome label',
        'train {root}/ds.h5 --model svr --out {root}/new_models --target failure',
        2,
        'has no outcome label',
    ),
    Case(
        'collect terrain too small for the rim',
        'collect --terrains {root}/terrains --out {root}/campaign --duration 10s',
        2,
        'does not fit terrain terrain_000',
    ),
]


def _tree(root: Path) -> dict[str, str]:
    """sha256 of every file under root, and every folder (as 'dir')."""
    return {
        str(p.relative_to(root)): 'dir'
        if p.is_dir()
        else hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(root.rglob('*'))
    }


def _save_broken_terrains(terrain, folder: Path) -> None:
    """cut.png: a truncated image whose sidecar names its hash; v1.png: version "1"."""
    for name in ('cut', 'v1'):
        save_terrain(dataclasses.replace(terrain, terrain_id=name), folder)
    png = folder / 'cut.png'
    png.write_bytes(png.read_bytes()[:200])
    meta = json.loads((folder / 'cut.json').read_text())
    meta['png_sha256'] = hashlib.sha256(png.read_bytes()).hexdigest()
    (folder / 'cut.json').write_text(json.dumps(meta))
    meta = json.loads((folder / 'v1.json').read_text())
    meta['format_version'] = str(meta['format_version'])
    (folder / 'v1.json').write_text(json.dumps(meta))


def _save_broken_models(root: Path) -> None:
    """Models folders whose svr.joblib / cnn.pt / svr.json are damaged or of another kind."""
    import joblib
    import torch

    from foothold_learning.models.model_configs import CnnConfig

    good_cnn_meta = json.dumps({'architecture': dataclasses.asdict(CnnConfig())})
    files = {
        'models_cut': {'svr.joblib': _pickle_bytes(joblib.dump, {'a': 1})[:20]},
        'models_dict': {'svr.joblib': _pickle_bytes(joblib.dump, {'a': 1})},
        'models_badjson': {'cnn.pt': b'', 'cnn.json': b'{"architecture":'},
        'models_shape': {
            'cnn.pt': _pickle_bytes(torch.save, {'conv.weight': torch.zeros(3, 3)}),
            'cnn.json': good_cnn_meta.encode(),
        },
        'models_junk': {'cnn.pt': b'not a torch file', 'cnn.json': good_cnn_meta.encode()},
    }
    for folder, contents in files.items():
        (root / folder).mkdir()
        model = 'cnn' if 'cnn.pt' in contents else 'svr'
        defaults = {f'{model}_split.npz': b'', f'{model}.json': b'{}'}
        for name, data in {**defaults, **contents}.items():
            (root / folder / name).write_bytes(data)


def _pickle_bytes(dump, value) -> bytes:
    """What joblib.dump / torch.save write for `value`."""
    import io

    buffer = io.BytesIO()
    dump(value, buffer)
    return buffer.getvalue()


@pytest.fixture(scope='module')
def root(tmp_path_factory) -> Path:
    """Terrains, recordings (good and broken), a small dataset, a regular file."""
    root = tmp_path_factory.mktemp('cli_errors')
    terrain = generate_terrain(TerrainConfig(size_px=TERRAIN_PX), seed=5, terrain_id='terrain_000')
    save_terrain(terrain, root / 'terrains')
    _save_broken_terrains(terrain, root / 'broken')
    save_terrain(dataclasses.replace(terrain, terrain_id='a b'), root / 'spaced')
    holes = terrain.heights_m.copy()
    holes[5, 5] = np.nan
    np.save(root / 'broken' / 'holes.npy', holes)
    (root / 'broken' / 'junk.npy').write_text('not an array\n')
    recording = synthetic_recording(
        'terrain_000',
        'run-0',
        '2024-05-01T12:00:00.000Z',
        20,
        np.random.default_rng(0),
        start_xy=(-1.0, 0.0),
        terrain=terrain,
    )
    (root / 'recordings').mkdir()
    good = write_recording(root / 'recordings' / default_filename(recording.meta), recording)
    (root / 'corrupt').mkdir()
    (root / 'corrupt' / 'run_garbage.json').write_text('{"not": "a recording"')
    document = json.loads(good.read_text())
    next(iter(document.values()))['meta']['format_version'] = '1'
    (root / 'corrupt' / 'run_v1.json').write_text(json.dumps(document))
    write_synthetic(root / 'ds.h5', SMALL_DATASET)
    shutil.copy(root / 'ds.h5', root / 'ds_new.h5')
    with h5py.File(root / 'ds_new.h5', 'r+') as h5:
        h5.attrs['schema_version'] = 99  # written by a later Foothold
    (root / 'models').mkdir()
    _save_broken_models(root)
    (root / 'afile').write_text('a regular file\n')
    return root


@pytest.mark.parametrize('case', CASES, ids=[c.name for c in CASES])
def test_bad_input_gives_one_line_and_its_exit_code_and_changes_nothing(
    case: Case, root: Path, capsys
) -> None:
    before = _tree(root)
    argv = case.argv.format(root=root).split()
    try:
        code = main(argv)
    except SystemExit as stop:  # argparse's usage errors exit from the parser
        code = stop.code
    captured = capsys.readouterr()
    lines = [line for line in captured.err.splitlines() if line.strip()]
    assert code == case.code, captured.err
    assert len(lines) == 1, captured.err
    assert lines[0].startswith('foothold'), lines[0]
    assert case.message.replace('{root}', str(root)) in lines[0], lines[0]
    assert 'Traceback' not in captured.err + captured.out
    assert _tree(root) == before  # nothing changed, nothing half-made


@pytest.mark.slow
def test_ctrl_c_exits_130_in_one_line_without_a_traceback(tmp_path: Path) -> None:
    command = [
        sys.executable,
        '-m',
        'process_supervisor.foothold_cli',
        'terrain',
        'generate',
        '--count',
        '50',
        '--seed',
        '1',
        '--out',
        str(tmp_path / 'set'),
        '--quiet',
    ]
    process = subprocess.Popen(command, stderr=subprocess.PIPE, text=True)
    first = tmp_path / 'set' / 'terrain_000.png'
    # Once the first terrain is whole the command is in its loop (49 more to go).
    assert wait_until(first.exists, INTERRUPT_TIMEOUT_S), 'no first terrain written in time'
    os.kill(process.pid, signal.SIGINT)
    _, err = process.communicate(timeout=INTERRUPT_TIMEOUT_S)
    assert process.returncode == 130, err
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1 and 'interrupted (Ctrl-C)' in lines[0], err
    assert not list((tmp_path / 'set').glob('.*.tmp')), 'a temporary was left behind'


def test_importing_the_simulator_writes_nothing_to_stderr() -> None:
    """pybullet's C build banner once made every walk-eval error two lines on stderr."""
    done = subprocess.run(
        [sys.executable, '-c', 'import foothold_sim.world'],
        capture_output=True,
        text=True,
        timeout=INTERRUPT_TIMEOUT_S,
    )
    assert done.returncode == 0 and done.stderr == '', done.stderr
