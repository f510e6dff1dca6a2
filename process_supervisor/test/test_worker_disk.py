"""A graph that stops on a full disk, and the CPU split a one-process graph logs at exit."""

from __future__ import annotations

import time
from dataclasses import replace
from pathlib import Path
from typing import Any

from foothold_msgs_py.cpu_split import CALLBACKS, MAIN_THREAD, STEPPING, format_cpu_split
from foothold_msgs_py.disk_full import DISK_FULL_EXIT_CODE
from foothold_testing.stand_in import StandInGraph
from foothold_testing.supervision import FAST, drive
from process_supervisor.cpu_use import cpu_use, cpu_use_rows
from process_supervisor.graph_process import COMPOSED_GRAPH
from process_supervisor.process_group import Command
from process_supervisor.states import WorkerState

S = WorkerState
SPLIT = {MAIN_THREAD: 12.5, STEPPING: 9.0, CALLBACKS: 3.5}


def test_a_graph_exiting_on_a_full_disk_is_not_restarted_and_its_partials_go(make_worker):
    """Exit code 28 (ENOSPC): disk_full, no restart, FAILED, the run's hidden files removed."""
    full = StandInGraph(
        {'recorder': ['--exit-after', '0.3', '--exit-code', str(DISK_FULL_EXIT_CODE)]}
    )
    worker = make_worker(full, replace(FAST, max_fast_failures=10))
    worker.start(time.monotonic())
    drive(worker, lambda: worker.state is S.FAILED)
    kinds = [e['event'] for e in worker.events.records]
    assert 'disk_full' in kinds and 'restart' not in kinds and 'crash' not in kinds
    assert worker.instance == 1
    assert 'no space left on the device of' in worker.events.of_kind('failed')[0]['reason']
    removed = worker.events.of_kind('partials_removed')
    assert removed and removed[0]['files'] == 1 and removed[0]['bytes'] > 0
    assert not list(worker.setup.recordings_dir.glob('.*'))
    assert worker.partial_bytes_removed == removed[0]['bytes']


def test_a_crash_is_still_restarted_and_keeps_its_partials(make_worker):
    """Any other exit code stays a crash: restarted; the partial is for the summary to count."""
    crashing = StandInGraph({'recorder': ['--exit-after', '0.3', '--exit-code', '3']})
    worker = make_worker(crashing, replace(FAST, max_fast_failures=10))
    worker.start(time.monotonic())
    drive(worker, lambda: bool(worker.events.of_kind('restart')))
    assert not worker.events.of_kind('disk_full') and worker.disk_full is None
    assert list(worker.setup.recordings_dir.glob('.*.partial'))


class OneProcessStandIn(StandInGraph):
    """The stand-in whose simulator is named like the one-process graph and logs its split."""

    def __call__(self, launch: Any) -> list[Any]:
        commands = []
        for command in super().__call__(launch):
            if command.name == 'simulator':
                argv = (*command.argv, '--say-at-exit', format_cpu_split(SPLIT))
                command = Command(COMPOSED_GRAPH[0], argv)
            commands.append(command)
        return commands


def test_the_cpu_split_a_one_process_graph_logs_at_exit_reaches_the_summary(make_worker):
    worker = make_worker(OneProcessStandIn())
    now = time.monotonic()
    worker.start(now)
    drive(worker, lambda: worker.state is S.RUNNING)
    worker.request_stop()
    drive(worker, lambda: worker.state is S.STOPPED)
    stop = worker.events.of_kind('stop')[0]
    assert stop['cpu_split'] == SPLIT
    cpu = cpu_use(list(worker.events.records), [stop, stop], sim_time_s=10.0, footholds=4)
    assert cpu['cpu_split'] == {part: 2 * s for part, s in SPLIT.items()}
    rows = dict(cpu_use_rows(cpu))
    line = rows['CPU collection graph split']
    assert 'main thread 25.0 s, simulator stepping and publishing 18.0 s' in line
    assert 'callbacks of all nodes 7.0 s; other threads (DDS, logging)' in line


def test_a_log_without_the_split_adds_nothing(make_worker, tmp_path: Path):
    worker = make_worker()
    worker.start(time.monotonic())
    drive(worker, lambda: worker.state is S.RUNNING)
    worker.request_stop()
    drive(worker, lambda: worker.state is S.STOPPED)
    assert 'cpu_split' not in worker.events.of_kind('stop')[0]
