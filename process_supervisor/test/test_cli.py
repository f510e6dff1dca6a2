"""`collect` command line: bad input refused before anything starts, a full short run."""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from foothold_testing.stand_in import StandInGraph
from process_supervisor import cli
from process_supervisor.config import parse_duration
from process_supervisor.errors import ConfigError

HOLD_LOCK = (
    'import sys, time\n'
    'from process_supervisor.campaign import Campaign\n'
    'campaign = Campaign.open(sys.argv[1])\n'
    'print("locked", flush=True)\n'
    'time.sleep(60)\n'
)


def collect(capsys, *args: str) -> tuple[int, str]:
    """Run `collect` with a stand-in graph; (exit code, stderr)."""
    code = cli.main(['collect', *args], graph_builder=StandInGraph())
    return code, capsys.readouterr().err


@pytest.mark.parametrize(
    ('text', 'seconds'),
    [
        ('90s', 90.0),
        ('30m', 1800.0),
        ('8h', 28800.0),
        ('1h30m', 5400.0),
        ('45', 45.0),
        ('0.5s', 0.5),
        ('2d', 172800.0),
    ],
)
def test_durations(text: str, seconds: float) -> None:
    """Durations with units, combined units and plain seconds."""
    assert parse_duration(text) == seconds


@pytest.mark.parametrize('text', ['8x', 'h', '', '-5s', '1h 30'])
def test_bad_durations_say_how(text: str) -> None:
    """A bad duration names the expected form."""
    with pytest.raises(ConfigError, match='invalid duration'):
        parse_duration(text)


def test_missing_terrains_folder(capsys, tmp_path: Path) -> None:
    """No such folder: refused, nothing created."""
    code, err = collect(
        capsys, '--terrains', str(tmp_path / 'nope'), '--out', str(tmp_path / 'out')
    )
    assert code == 2 and 'does not exist' in err and '--terrains' in err
    assert not (tmp_path / 'out').exists()


def test_no_terrains_in_folder(capsys, tmp_path: Path) -> None:
    """An empty folder: refused, saying what a terrain is."""
    (tmp_path / 'empty').mkdir()
    code, err = collect(
        capsys, '--terrains', str(tmp_path / 'empty'), '--out', str(tmp_path / 'out')
    )
    assert code == 2 and 'no terrains in' in err and '<id>.png' in err


def test_corrupt_sidecar(capsys, tmp_path: Path, terrain_dir: Path) -> None:
    """A sidecar that is not JSON: refused, naming the file."""
    (tmp_path / 'terrains' / 't1.json').write_text('{"cut')
    code, err = collect(
        capsys, '--terrains', str(tmp_path / 'terrains'), '--out', str(tmp_path / 'out')
    )
    assert code == 2 and 't1' in err and 't1.json' in err


def test_corrupt_png(capsys, tmp_path: Path, terrain_dir: Path) -> None:
    """A height image that is not a PNG: refused, naming the file."""
    (tmp_path / 'terrains' / 't0.png').write_bytes(b'not a png')
    code, err = collect(
        capsys, '--terrains', str(tmp_path / 'terrains'), '--out', str(tmp_path / 'out')
    )
    assert code == 2 and 't0.png' in err


def test_unwritable_output_folder(capsys, tmp_path: Path, terrain_dir: Path) -> None:
    """An output path that cannot be a folder: refused before anything starts."""
    blocker = tmp_path / 'a_file'
    blocker.write_text('')
    code, err = collect(
        capsys, '--terrains', str(tmp_path / 'terrains'), '--out', str(blocker / 'campaign')
    )
    assert code == 2 and 'is not writable' in err and '--out' in err


@pytest.mark.skipif(os.geteuid() == 0, reason='root writes into read-only folders')
def test_read_only_output_folder(capsys, tmp_path: Path, terrain_dir: Path) -> None:
    """A read-only folder: refused."""
    (tmp_path / 'ro').mkdir(mode=0o555)
    code, err = collect(
        capsys,
        '--terrains',
        str(tmp_path / 'terrains'),
        '--out',
        str(tmp_path / 'ro' / 'campaign'),
    )
    assert code == 2 and 'is not writable' in err


def test_second_supervisor_on_the_same_folder(capsys, tmp_path: Path, terrain_dir: Path) -> None:
    """The campaign folder of a running supervisor: refused with a clear message."""
    holder = subprocess.Popen(
        [sys.executable, '-c', HOLD_LOCK, str(tmp_path / 'campaign')],
        stdout=subprocess.PIPE,
        text=True,
    )
    try:
        assert holder.stdout is not None and holder.stdout.readline().strip() == 'locked'
        code, err = collect(
            capsys, '--terrains', str(tmp_path / 'terrains'), '--out', str(tmp_path / 'campaign')
        )
    finally:
        holder.kill()
        holder.wait()
    assert code == 2 and 'another supervisor is already working in' in err


def test_bad_option_value_is_an_argparse_error(capsys, tmp_path: Path) -> None:
    """A malformed duration stops at parsing with exit code 2."""
    with pytest.raises(SystemExit) as exit_info:
        cli.main(['collect', '--out', str(tmp_path), '--duration', '8x'])
    assert exit_info.value.code == 2
    assert 'invalid duration' in capsys.readouterr().err


def test_register_adds_collect() -> None:
    """The project CLI gets `collect` with its options and a func to call."""
    parser = argparse.ArgumentParser(prog='foothold')
    cli.register(parser.add_subparsers(dest='command'))
    args = parser.parse_args(
        [
            'collect',
            '--out',
            'x',
            '--workers',
            '2',
            '--duration',
            '8h',
            '--max-graph-lifetime',
            'off',
            '--terrain-order',
            'random',
        ]
    )
    assert args.func is cli.run_collect and args.workers == 2 and args.duration == 28800
    assert args.max_graph_lifetime is None and args.terrain_order == 'random'


@pytest.mark.slow
def test_short_campaign_end_to_end(capsys, tmp_path: Path, terrain_dir: Path) -> None:
    """A 1.5 s campaign with two stand-in workers: exit 0, summary written and printed."""
    code = cli.main(
        [
            'collect',
            '--terrains',
            str(tmp_path / 'terrains'),
            '--out',
            str(tmp_path / 'campaign'),
            '--workers',
            '2',
            '--duration',
            '1.5s',
            '--seed',
            '11',
            '--shm-dir',
            str(tmp_path / 'shm'),
            '--domain-id-base',
            '60',
        ],
        graph_builder=StandInGraph(),
    )
    out = capsys.readouterr().out
    assert code == 0
    summary = json.loads((tmp_path / 'campaign' / 'summary.json').read_text())
    assert summary['footholds_reported_by_graphs'] > 0 and summary['graphs'] == 2
    assert 'footholds per hour' in out and 'files verified' in out
    session = json.loads((tmp_path / 'campaign' / 'sessions' / 's001.json').read_text())
    assert session['config']['seed'] == 11 and session['end_reason'] == 'duration reached'


def test_default_terrain_set_is_generated_and_kept(tmp_path: Path) -> None:
    """Without --terrains a set is generated with foothold_sim; a resumed run keeps it."""
    pytest.importorskip('foothold_sim.terrain')
    from process_supervisor.terrains import generate_default_terrains, load_terrain_set

    folder = generate_default_terrains(tmp_path / 'terrains', seed=1, count=2, size_px=33)
    terrains = load_terrain_set(folder)
    assert [t.terrain_id for t in terrains] == ['default_00', 'default_01']
    before = terrains[0].png.read_bytes()
    generate_default_terrains(folder, seed=99, count=2, size_px=33)
    assert terrains[0].png.read_bytes() == before


def test_default_terrain_ids_differ_between_campaigns(tmp_path: Path) -> None:
    """Two campaigns' default terrains never share an id (they are different terrains)."""
    pytest.importorskip('foothold_sim.terrain')
    from process_supervisor.terrains import generate_default_terrains, load_terrain_set

    ids = [
        [
            t.terrain_id
            for t in load_terrain_set(
                generate_default_terrains(
                    tmp_path / name, seed=1, count=1, size_px=33, campaign_id=campaign
                )
            )
        ]
        for name, campaign in (('a', 'f00dcafe0123'), ('b', '0badbeef4567'))
    ]
    assert ids == [['default_f00dcafe0123_00'], ['default_0badbeef4567_00']]


def test_relative_paths_reach_the_graph_as_absolute_paths(
    capsys, tmp_path: Path, terrain_dir: Path, monkeypatch
) -> None:
    """Nodes run in their graph folder, so a relative --terrains must not reach them as is."""
    launches = []

    def recording_builder(launch):
        launches.append(launch)
        return StandInGraph()(launch)

    monkeypatch.chdir(tmp_path)
    code = cli.main(
        [
            'collect',
            '--terrains',
            'terrains',
            '--out',
            'campaign',
            '--duration',
            '0.5s',
            '--seed',
            '1',
            '--shm-dir',
            str(tmp_path / 'shm'),
            '--domain-id-base',
            '61',
        ],
        graph_builder=recording_builder,
    )
    assert code == 0 and launches
    for launch in launches:
        assert launch.terrain.png.is_absolute() and launch.terrain_dir.is_absolute()
        assert launch.recordings_dir.is_absolute() and launch.status_file.is_absolute()


def test_demo_names_its_unseen_terrain_unlike_a_collection_terrain(tmp_path: Path) -> None:
    """make demo's score map is of `unseen_000`, never of an id the models trained on."""
    from process_supervisor.demo import DemoConfig, stage_commands

    stages = dict(stage_commands(DemoConfig(), tmp_path))
    unseen = stages['generate a terrain that is never used for training']
    assert unseen[unseen.index('--prefix') + 1] == 'unseen'
    assert '--prefix' not in stages['generate the collection terrains']
    assert Path(stages['score the unseen terrain'][1]).name == 'unseen_000.png'


def test_demo_walks_stepping_stones_with_the_reference_models_and_prints_their_table(
    tmp_path: Path, capsys
) -> None:
    """Beside its campaign, the demo runs nominal against the shipped reference CNN on a
    stepping-stones terrain of its own and prints the reference leave-one-terrain-out table."""
    from process_supervisor.demo import DemoConfig, _print_results, stage_commands

    stages = dict(stage_commands(DemoConfig(), tmp_path))
    terrain = stages['generate a stepping-stones terrain for the guided walk']
    assert terrain[terrain.index('--family') + 1] == 'stones'
    walk = stages['guided walk on stepping stones: nominal against the reference CNN']
    assert walk[0] == 'walk-eval'
    assert walk[walk.index('--models') + 1] == 'reference'
    assert walk[walk.index('--arms') + 1] == 'nominal,cnn'
    assert walk[walk.index('--gait') + 1] == 'family'
    assert walk[walk.index('--terrains') + 1] == terrain[terrain.index('--out') + 1]
    titles = [title for title, _ in stage_commands(DemoConfig(), tmp_path)]
    assert titles.index('guided walk on stepping stones: nominal against the reference CNN') < (
        titles.index('write the report')
    )
    _print_results(tmp_path)
    printed = capsys.readouterr().out
    assert 'Leave-one-terrain-out cross-validation' in printed
    assert '### Mean +- std over folds' in printed and 'Primary comparisons' in printed
