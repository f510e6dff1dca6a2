"""Run walk-eval's (trial, arm) jobs here, on worker processes, or as Ray tasks.

Every job is independent: a trial's start pose, physics seed and scorer depend on the trial
spec and the arm only, never on which process ran it or in which order, so any --workers and
either backend give the same results (a test holds this). Results come back in job order.
Each process loads the models once per arm and keeps them.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from multiprocessing import get_context
from pathlib import Path

BACKENDS = ('local', 'ray')
# Environment a Ray task needs to import the colcon install and the ROS wheels' libraries.
RAY_ENV_VARS = ('PYTHONPATH', 'LD_LIBRARY_PATH', 'AMENT_PREFIX_PATH', 'PATH', 'VIRTUAL_ENV')
RAY_OBJECT_STORE_BYTES = 100 * 1024 * 1024  # results are small: a few kB per trial


@dataclass(frozen=True)
class TrialJob:
    """One arm walking one trial."""

    spec: object  # walk_eval.TrialSpec
    arm: str


@dataclass(frozen=True)
class JobSettings:
    """What every job of one walk-eval shares (picklable: it travels to the workers)."""

    models: str | None
    rim_diameter_m: float
    record_root: str | None  # OUT/recordings, or None
    gait_config: object  # foothold_sim.gait.GaitConfig or None
    threads: int = 1
    explore_radius_m: float = 0.0  # > 0: collection around each arm's choice


_PROCESS_CACHE: dict = {}  # (arm, models folder) -> (predictor, inputs), per process


def scorer_for(job: TrialJob, models: str | None, cache: dict):
    """The in-process scorer of a job's arm on its terrain (None for nominal); the random arm
    is seeded by the trial, so its choices do not depend on the order of the jobs."""
    if job.arm == 'nominal':
        return None
    from foothold_learning.closed_loop.foothold_scorers import (
        ORACLE_ARM,
        OracleScorer,
        PatchScorer,
        TerrainHeightSource,
        make_scorer,
    )
    from foothold_learning.closed_loop.random_arm import RANDOM_ARM, random_predictor
    from foothold_sim.terrain import load_terrain

    if job.arm == ORACLE_ARM:
        return OracleScorer(load_terrain(job.spec.terrain_file))
    source = TerrainHeightSource(load_terrain(job.spec.terrain_file))
    if job.arm == RANDOM_ARM:
        return PatchScorer(RANDOM_ARM, source, random_predictor(job.spec.seed))
    key = (job.arm, str(models))  # a process may score for several model folders
    if key not in cache:
        scorer = make_scorer(job.arm, source, models)
        cache[key] = (scorer.predict, scorer.inputs)
    predict, inputs = cache[key]
    return PatchScorer(job.arm, source, predict, inputs)


def run_job(job: TrialJob, settings: JobSettings, cache: dict | None = None):
    """Walk one job; the TrialResult."""
    from foothold_learning.closed_loop.walk_eval import run_trial

    cache = _PROCESS_CACHE if cache is None else cache
    scorer = scorer_for(job, settings.models, cache)
    record = Path(settings.record_root) / job.arm if settings.record_root else None
    return run_trial(
        job.spec,
        job.arm,
        scorer,
        settings.rim_diameter_m,
        record,
        settings.gait_config,
        explore_radius_m=settings.explore_radius_m,
    )


def _init_process(threads: int) -> None:
    """A worker process: quiet pybullet, the torch threads of the benchmark."""
    from foothold_learning.runtime import prepare_environment

    prepare_environment()
    import torch

    torch.set_num_threads(threads)


def run_jobs(
    jobs: Sequence[TrialJob],
    settings: JobSettings,
    workers: int = 1,
    backend: str = 'local',
    ray_address: str | None = None,
    on_result: Callable[[int, object], None] | None = None,
) -> list:
    """TrialResults of all jobs, in job order; on_result(index, result) as each one ends."""
    if backend not in BACKENDS:
        raise ValueError(f'unknown backend {backend!r}; choose one of {BACKENDS}')
    results: list = [None] * len(jobs)

    def done(index: int, result) -> None:
        results[index] = result
        if on_result is not None:
            on_result(index, result)

    if backend == 'ray':
        _run_on_ray(jobs, settings, workers, ray_address, done)
    elif workers <= 1:
        for index, job in enumerate(jobs):
            done(index, run_job(job, settings))
    else:
        # spawn: each worker gets a fresh interpreter (no forked PyBullet or torch state)
        with ProcessPoolExecutor(
            workers,
            mp_context=get_context('spawn'),
            initializer=_init_process,
            initargs=(settings.threads,),
        ) as pool:
            futures = {pool.submit(run_job, job, settings): i for i, job in enumerate(jobs)}
            from concurrent.futures import as_completed

            for future in as_completed(futures):
                done(futures[future], future.result())
    return results


def _ray_job(job: TrialJob, settings: JobSettings):
    _init_process(settings.threads)
    return run_job(job, settings)


def _run_on_ray(jobs, settings, workers, address, done) -> None:
    """One Ray task per job, at most `workers` (or the cluster's CPUs) at a time."""
    import signal

    import ray

    # ray.init installs its own SIGTERM handler in the driver and shutdown leaves it there
    handlers = {sig: signal.getsignal(sig) for sig in (signal.SIGINT, signal.SIGTERM)}
    env = {name: os.environ[name] for name in RAY_ENV_VARS if name in os.environ}
    kwargs: dict = {'include_dashboard': False, 'log_to_driver': False}
    if address is None:
        kwargs['object_store_memory'] = RAY_OBJECT_STORE_BYTES
        kwargs['num_cpus'] = max(1, workers)
    try:
        ray.init(address=address, runtime_env={'env_vars': env}, **kwargs)
    except (ConnectionError, RuntimeError, ValueError) as err:
        from foothold_learning.errors import BackendError

        where = f'at {address}' if address else 'on this machine'
        raise BackendError(
            f'cannot reach or start Ray {where}: {str(err).strip().splitlines()[0][:160]}; '
            'start a cluster with `ray start --head` or leave out --ray-address'
        ) from err
    try:
        task = ray.remote(num_cpus=1)(_ray_job)
        pending = {task.remote(job, settings): i for i, job in enumerate(jobs)}
        while pending:
            ready, _ = ray.wait(list(pending), num_returns=1)
            for ref in ready:
                done(pending.pop(ref), ray.get(ref))
    finally:
        ray.shutdown()
        for sig, handler in handlers.items():
            signal.signal(sig, handler)
