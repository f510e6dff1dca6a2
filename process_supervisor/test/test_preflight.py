"""Before a session starts: the disk estimate, and a numbered campaign with nothing left."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from foothold_testing.stand_in import StandInGraph
from foothold_testing.supervision import make_terrains
from process_supervisor.campaign import SESSIONS_DIR, Campaign
from process_supervisor.cli import main as collect_main
from process_supervisor.config import SupervisorConfig, TerrainOrder
from process_supervisor.disk import free_bytes
from process_supervisor.preflight import (
    BAG_STATES_BYTES_PER_FOOTHOLD,
    BYTES_PER_FOOTHOLD,
    FOOTHOLDS_PER_RUN,
    FOOTHOLDS_PER_WORKER_HOUR,
    DiskEstimate,
    estimate_disk,
)
from process_supervisor.run_plan import RunPlan, recording_name

SEED = 7
DOMAIN_ID_BASE = 150


def test_the_estimate_is_runs_or_hours_times_the_measured_constants(tmp_path: Path) -> None:
    with Campaign.open(tmp_path / 'c', argv=['test']) as campaign:
        runs = estimate_disk(SupervisorConfig(runs=10, seed=SEED), campaign, 4)
        hours = estimate_disk(SupervisorConfig(workers=2, duration_s=1800.0), campaign, 0)
        endless = estimate_disk(SupervisorConfig(), campaign, 0)
        with_states = estimate_disk(SupervisorConfig(runs=10, seed=SEED), campaign, 4, True)
    assert runs.needed_bytes == 4 * FOOTHOLDS_PER_RUN * BYTES_PER_FOOTHOLD
    assert hours.needed_bytes == pytest.approx(FOOTHOLDS_PER_WORKER_HOUR * BYTES_PER_FOOTHOLD)
    assert endless is None  # until Ctrl-C: nothing to estimate
    assert '4 run(s) x 400 footholds x 25.0 kB' in runs.describe()
    assert with_states.needed_bytes == runs.needed_bytes + 4 * 400 * BAG_STATES_BYTES_PER_FOOTHOLD


@pytest.mark.parametrize(
    ('free', 'short', 'tight'),
    [(50, True, False), (100, False, True), (199, False, True), (200, False, False)],
)
def test_short_and_tight(free: int, short: bool, tight: bool) -> None:
    estimate = DiskEstimate(needed_bytes=100.0, free_bytes=free, basis='x')
    assert (estimate.short, estimate.tight) == (short, tight)


def test_a_campaign_the_disk_cannot_hold_is_refused_in_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    terrains = tmp_path / 'terrains'
    make_terrains(terrains)
    hours = 2 * free_bytes(tmp_path) / (FOOTHOLDS_PER_WORKER_HOUR * BYTES_PER_FOOTHOLD)
    out = tmp_path / 'new_campaign'
    argv = ['collect', '--terrains', str(terrains), '--out', str(out)]
    code = collect_main(
        [*argv, '--duration', f'{hours:.0f}h', '--domain-id-base', str(DOMAIN_ID_BASE)],
        graph_builder=StandInGraph(),
    )
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2
    assert len(err) == 1
    assert 'error: not enough free space in' in err[0]
    assert ' needs about ' in err[0] and ' free; free space, pass --out on a larger disk' in err[0]
    assert not out.exists()  # a refused first start leaves no folder


def test_rerunning_a_finished_numbered_campaign_adds_no_session(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """As docs/reproduce_results.sh does on a finished campaign: nothing to do, nothing added."""
    terrains_dir = tmp_path / 'terrains'
    terrains = make_terrains(terrains_dir)
    folder = tmp_path / 'campaign'
    with Campaign.open(folder, argv=['first']) as campaign:
        config = SupervisorConfig(runs=2, seed=SEED)
        campaign.events.emit('session_start', config=config.to_json())
        campaign.write_summary({'sessions': ['s001']})
    plan = RunPlan(2, SEED, terrains, TerrainOrder.ROUND_ROBIN, folder / 'recordings', 1)
    for index in range(2):
        name = recording_name(index, plan.terrain_of(index).terrain_id)
        (folder / 'recordings' / 's001-w0').mkdir(parents=True, exist_ok=True)
        (folder / 'recordings' / 's001-w0' / name).write_text('{}')
    before = {p.name: p.read_bytes() for p in folder.iterdir() if p.is_file()}
    code = collect_main(
        ['collect', '--terrains', str(terrains_dir), '--out', str(folder), '--runs', '2'],
        graph_builder=StandInGraph(),
    )
    assert code == 0
    assert 'all 2 numbered runs are recorded' in capsys.readouterr().out
    assert sorted(p.name for p in (folder / SESSIONS_DIR).iterdir()) == ['s001.json']
    after = {p.name: p.read_bytes() for p in folder.iterdir() if p.is_file()}
    assert {k: v for k, v in after.items() if k != 'campaign.lock'} == {
        k: v for k, v in before.items() if k != 'campaign.lock'
    }
    assert json.loads(after['summary.json']) == {'sessions': ['s001']}
