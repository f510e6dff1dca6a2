"""`foothold improve`: the feedback loop of thesis Outlook 5.1, round after round.

Round 0 walks the training terrains with the nominal crawl. Round k >= 1 walks them with the
round k-1 scorer choosing the footholds, so the new data comes from where the scorer steps.
With --explore-radius-m R > 0 every collection swing goes to a
seeded random candidate within R of the foothold the round's arm chose (exploration, as in
`foothold collect`); the held-out trials never explore. Every round then
1. records its trials as ordinary recordings (`ROUND/recordings/<arm>/`),
2. adds them to the dataset of the previous round (`ROUND/dataset.h5`, `foothold dataset build
   --append` on a copy: earlier rounds' files are never changed),
3. trains the scorer on it (`ROUND/models`, `foothold train`), and
4. walk-evaluates nominal against that scorer on the held-out terrains (`ROUND/heldout`).
The held-out trials are the same in every round (the same seed), so rounds are paired too.
The loop stops after --rounds, or when the scorer's held-out crossing share has not beaten
its best by more than --min-gain for --patience rounds. Round k's collection trials use
seed (seed, k): reproducible, and new starts every round. Trials run through
`walk_eval_runner`, on --workers processes or on Ray.
"""

from __future__ import annotations

import json
import math
import shutil
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from foothold_learning.closed_loop.walk_eval import terrain_files  # noqa: F401 (re-exported)
from foothold_learning.errors import FootholdLearningError

NOMINAL = 'nominal'
ROUND_DIR = 'round_{k:02d}'
SUMMARY_FILE = 'improve.json'


@dataclass(frozen=True)
class ImproveConfig:
    """The loop's knobs (see `foothold improve --help`)."""

    train_terrains: tuple[str, ...]
    heldout_terrains: tuple[str, ...]
    terrains_dir: str  # one folder holding every training terrain (the dataset's terrains)
    model: str = 'cnn'  # the scorer trained and used: 'svr' or 'cnn'
    rounds: int = 4
    runs_per_terrain: int = 2  # collection trials per training terrain and round
    eval_runs_per_terrain: int = 2  # held-out trials per terrain (the same every round)
    rim_diameter_m: float = 3.0
    seed: int = 0
    min_gain: float = 0.0  # crossing share the scorer must gain over its best to go on
    patience: int = 1
    workers: int = 1
    backend: str = 'local'
    ray_address: str | None = None
    train_args: tuple[str, ...] = ()  # extra `foothold train` flags, e.g. ('--epochs', '20')
    explore_radius_m: float = 0.0  # collection only: random candidate around the arm's choice
    gait: str = 'thesis'  # every trial's crawl: 'thesis' or 'family' (walk_eval_cli.GAITS)


@dataclass
class RoundResult:
    """What one round produced and measured."""

    round: int
    collect_arm: str
    recordings: int
    dataset_rows: int
    heldout: dict  # {level: {arm: cell metrics}} (walk_eval_stats.metrics_table)
    crossing_share: float  # of the scorer arm, pooled over levels
    files: dict = field(default_factory=dict)


def round_seed(seed: int, k: int) -> int:
    """Seed of round k's collection trials."""
    return int(np.random.SeedSequence([seed, k]).generate_state(1, dtype=np.uint32)[0])


def pooled_crossing(table: dict, arm: str) -> float:
    """Crossing share of one arm over all levels of a metrics table."""
    runs = sum(cell[arm]['runs'] for cell in table.values() if arm in cell)
    crossed = sum(
        round(cell[arm]['crossing_share'] * cell[arm]['runs'])
        for cell in table.values()
        if arm in cell
    )
    return crossed / runs if runs else math.nan


def should_stop(shares: Sequence[float], min_gain: float, patience: int) -> bool:
    """True when the last `patience` rounds did not beat the best before them by > min_gain."""
    if len(shares) <= patience:
        return False
    best_before = max(s for s in shares[:-patience] if s == s) if shares[:-patience] else 0.0
    return all(not (s > best_before + min_gain) for s in shares[-patience:])


def _walk(specs, arms, models, config: ImproveConfig, record_root, explore_radius_m=0.0):
    from foothold_learning.closed_loop.walk_eval_runner import JobSettings, TrialJob, run_jobs
    from foothold_sim.gait import family_gait

    gait_config = family_gait() if config.gait == 'family' else None  # None: the defaults
    settings = JobSettings(
        models, config.rim_diameter_m, record_root, gait_config, 1, explore_radius_m
    )
    jobs = [TrialJob(spec, arm) for spec in specs for arm in arms]
    return run_jobs(jobs, settings, config.workers, config.backend, config.ray_address)


def run_round(
    k: int,
    config: ImproveConfig,
    out: Path,
    previous: tuple[Path, Path] | None,
    cli: Callable[[list[str]], int],
) -> RoundResult:
    """One round; previous = (dataset, models) of round k-1, or None for round 0."""
    from foothold_learning.closed_loop.walk_eval import make_specs
    from foothold_learning.closed_loop.walk_eval_stats import metrics_table

    folder = out / ROUND_DIR.format(k=k)
    folder.mkdir(parents=True, exist_ok=True)
    arm = NOMINAL if previous is None else config.model
    prev_models = None if previous is None else str(previous[1])
    train_specs = make_specs(
        [Path(p) for p in config.train_terrains],
        config.runs_per_terrain,
        round_seed(config.seed, k),
        config.rim_diameter_m,
    )
    recordings_dir = str(folder / 'recordings')
    _walk(train_specs, [arm], prev_models, config, recordings_dir, config.explore_radius_m)
    recordings = sorted((folder / 'recordings').rglob('*.json*'))
    dataset = folder / 'dataset.h5'
    if previous is None:
        build = ['build', str(folder / 'recordings'), '--terrains', config.terrains_dir]
    else:
        shutil.copyfile(previous[0], dataset)
        build = [
            'build',
            str(folder / 'recordings'),
            '--terrains',
            config.terrains_dir,
            '--append',
        ]
    _check(cli(['dataset', *build, '--out', str(dataset)]), f'dataset build of round {k}')
    models = folder / 'models'
    train = ['train', str(dataset), '--model', config.model, '--out', str(models), '--quiet']
    _check(cli([*train, '--seed', str(config.seed), *config.train_args]), f'training of round {k}')
    heldout_specs = make_specs(
        [Path(p) for p in config.heldout_terrains],
        config.eval_runs_per_terrain,
        config.seed,
        config.rim_diameter_m,
    )
    results = _walk(heldout_specs, [NOMINAL, config.model], str(models), config, None)
    table = metrics_table(results, config.seed)
    import h5py

    with h5py.File(dataset, 'r') as f:
        rows = int(f['footholds/slip_m'].shape[0])
    heldout_file = folder / 'heldout.json'
    heldout_file.write_text(json.dumps({'table': table, 'trials': [r.to_json() for r in results]}))
    return RoundResult(
        k,
        arm,
        len(recordings),
        rows,
        table,
        pooled_crossing(table, config.model),
        {'dataset': str(dataset), 'models': str(models), 'heldout': str(heldout_file)},
    )


def _check(code: int, what: str) -> None:
    if code != 0:
        raise FootholdLearningError(f'{what} failed (exit {code}); see the message above')


def improve(
    config: ImproveConfig,
    out: Path,
    cli: Callable[[list[str]], int],
    on_round: Callable[[RoundResult], None] | None = None,
) -> list[RoundResult]:
    """All rounds until the stop rule; writes OUT/improve.json after each round."""
    results: list[RoundResult] = []
    previous = None
    for k in range(config.rounds):
        result = run_round(k, config, out, previous, cli)
        results.append(result)
        previous = (Path(result.files['dataset']), Path(result.files['models']))
        payload = {'config': asdict(config), 'rounds': [asdict(r) for r in results]}
        (out / SUMMARY_FILE).write_text(json.dumps(payload, indent=1))
        if on_round is not None:
            on_round(result)
        if should_stop([r.crossing_share for r in results], config.min_gain, config.patience):
            break
    return results
