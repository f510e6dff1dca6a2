"""Fixtures: workers and supervisors wired to stand-in graphs with short timeouts."""

from __future__ import annotations

import contextlib
import os
import shutil
import signal
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest

from foothold_testing.stand_in import StandInGraph
from foothold_testing.supervision import FAST, TICK_S, make_terrains
from process_supervisor.campaign import Campaign, EventLog
from process_supervisor.collect import Supervisor
from process_supervisor.config import SupervisorConfig, TerrainOrder, WorkerConfig
from process_supervisor.graph import graph_environment
from process_supervisor.terrain_choice import TerrainChooser, TerrainFile
from process_supervisor.terrains import find_terrains
from process_supervisor.worker import Worker, WorkerSetup


@pytest.fixture(scope='session')
def shared_terrain_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Two small terrains made once per test session (generation is the slow part)."""
    folder = tmp_path_factory.mktemp('terrains')
    make_terrains(folder)
    return folder


@pytest.fixture
def terrain_dir(shared_terrain_dir: Path, tmp_path: Path) -> Path:
    """A private copy of the small terrain set (tests may damage it)."""
    return Path(shutil.copytree(shared_terrain_dir, tmp_path / 'terrains'))


class WorkerFactory:
    """Builds workers in tmp_path and stops whatever they left running at teardown."""

    def __init__(self, tmp_path: Path, terrains: list[TerrainFile]) -> None:
        self.tmp_path = tmp_path
        self.workers: list[Worker] = []
        self.terrains = terrains

    def __call__(
        self, builder: StandInGraph | None = None, config: WorkerConfig = FAST, index: int = 0
    ) -> Worker:
        worker_id = f's001-w{index}'
        setup = WorkerSetup(
            index=index,
            worker_id=worker_id,
            domain_id=40 + index,
            worker_dir=self.tmp_path / 'workers' / worker_id,
            recordings_dir=self.tmp_path / 'recordings' / worker_id,
            terrain_dir=self.tmp_path / 'terrains',
            campaign_seed=7,
        )
        chooser = TerrainChooser(self.terrains, TerrainOrder.ROUND_ROBIN, seed=7)
        worker = Worker(
            setup,
            config,
            build_graph=builder or StandInGraph(),
            environment=graph_environment(40 + index),
            terrains=chooser,
            events=EventLog(None, session='s001'),
        )
        self.workers.append(worker)
        return worker

    def cleanup(self) -> None:
        """Kill the groups of workers a failing test left running."""
        for worker in self.workers:
            if worker.graph is not None and worker.graph.pgid is not None:
                with contextlib.suppress(ProcessLookupError):
                    os.killpg(worker.graph.pgid, signal.SIGKILL)
                for proc in worker.graph.processes.values():
                    with contextlib.suppress(Exception):
                        proc.wait(timeout=2)


@pytest.fixture
def make_worker(tmp_path: Path, terrain_dir: Path) -> Iterator[WorkerFactory]:
    """Factory of workers on stand-in graphs with the FAST config."""
    factory = WorkerFactory(tmp_path, find_terrains(terrain_dir))
    yield factory
    factory.cleanup()


@pytest.fixture
def fast_supervisor_config(tmp_path: Path) -> Callable[..., SupervisorConfig]:
    """SupervisorConfig with short ticks, a private shm dir and the FAST worker config."""

    def make(**overrides: object) -> SupervisorConfig:
        values = {
            'workers': 1,
            'tick_interval_s': TICK_S,
            'shm_dir': tmp_path / 'shm',
            'shm_min_age_s': 0.0,
            'seed': 3,
            'worker': FAST,
        }
        values.update(overrides)
        return SupervisorConfig(**values)  # type: ignore[arg-type]

    return make


@pytest.fixture
def open_supervisor(tmp_path: Path, terrain_dir: Path) -> Iterator[Callable[..., Supervisor]]:
    """Opens a campaign in tmp_path/campaign and a Supervisor on it; stops both at teardown."""
    opened: list[tuple[Campaign, Supervisor]] = []
    terrains = find_terrains(terrain_dir)

    def make(
        config: SupervisorConfig, builder: StandInGraph | None = None, folder: Path | None = None
    ) -> Supervisor:
        campaign = Campaign.open(folder or tmp_path / 'campaign', argv=['test'])
        supervisor = Supervisor(
            campaign,
            config,
            terrains,
            terrain_dir=terrain_dir,
            graph_builder=builder or StandInGraph(),
        )
        opened.append((campaign, supervisor))
        return supervisor

    yield make
    for campaign, supervisor in opened:
        if supervisor.started and not supervisor.finished:
            supervisor.stop('test teardown')
        campaign.close()


# A Ray cluster takes tens of seconds to start and its tests wait up to minutes: every test
# that uses one (directly or through another fixture) is `slow`, left out of `make test-fast`.
RAY_CLUSTER_FIXTURE = 'cluster'


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """Mark the tests of a Ray cluster `slow`, as ros_graph_fixtures marks graph tests."""
    for item in items:
        if RAY_CLUSTER_FIXTURE in getattr(item, 'fixturenames', ()):
            item.add_marker(pytest.mark.slow)
