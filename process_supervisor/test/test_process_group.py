"""Process groups: one group per graph, reaping, and stop escalation on the whole group."""

from __future__ import annotations

import os
import signal
import sys
import time
from pathlib import Path

from foothold_testing.stand_in import SCRIPT
from foothold_testing.supervision import gone
from foothold_testing.waiting import wait_until
from process_supervisor.config import StopEscalation
from process_supervisor.process_group import Command, ExitInfo, ProcessGroup, stop_group

SLEEPER = (sys.executable, '-c', 'import time; time.sleep(30)')
QUICK = StopEscalation(sigint_timeout_s=0.3, sigterm_timeout_s=0.3, sigkill_timeout_s=2.0)
# For asserting that SIGINT alone suffices: on a loaded machine a Python child can take longer
# than QUICK's 0.3 s to act on it; stop_group returns as soon as the group is gone anyway.
PATIENT = StopEscalation(sigint_timeout_s=20.0, sigterm_timeout_s=5.0, sigkill_timeout_s=5.0)


def stand_in(*flags: str) -> tuple[str, ...]:
    """argv of a stand-in node with flags."""
    return (sys.executable, str(SCRIPT), '--role', 'simulator', *flags)


def wait_for(path: Path) -> None:
    """Wait until a child wrote path."""
    assert wait_until(path.exists), f'{path} never appeared'


def test_commands_share_one_new_process_group(tmp_path: Path) -> None:
    """All commands run in one group led by the first, not the supervisor's group."""
    group = ProcessGroup(
        [Command('a', SLEEPER), Command('b', SLEEPER), Command('c', SLEEPER)],
        env=os.environ,
        log_dir=tmp_path,
    )
    group.spawn()
    try:
        pgids = {os.getpgid(pid) for pid in group.pids.values()}
        assert pgids == {group.pgid} and group.pgid == group.pids['a']
        assert group.pgid != os.getpgid(0)
        assert {p.pid for p in group.members()} == set(group.pids.values())
    finally:
        result = stop_group(group, PATIENT)
    logs = {log.name: log.read_text()[-500:] for log in tmp_path.glob('*.log')}
    assert result.signals == ['SIGINT'], (result.holdouts, logs)
    assert sorted((tmp_path).glob('*.log')) == [tmp_path / f'{n}.log' for n in 'abc']


def ignored_signals(pid: int) -> int:
    """SigIgn mask of a process (bit n-1 for signal n)."""
    line = next(
        x for x in Path(f'/proc/{pid}/status').read_text().splitlines() if x.startswith('SigIgn:')
    )
    return int(line.split()[1], 16)


def test_nodes_get_default_sigint_when_the_supervisor_ignores_it(tmp_path: Path) -> None:
    """Started in the background by a script (SIGINT, SIGQUIT ignored), SIGINT still stops."""
    ready = tmp_path / 'ready'
    previous = {sig: signal.signal(sig, signal.SIG_IGN) for sig in (signal.SIGINT, signal.SIGQUIT)}
    try:
        code = f'import pathlib, time; pathlib.Path({str(ready)!r}).touch(); time.sleep(30)'
        group = ProcessGroup([Command('node', (sys.executable, '-c', code))], env=os.environ)
        group.spawn()
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    wait_for(ready)
    mask = ignored_signals(group.pids['node'])
    assert not mask & (1 << (signal.SIGINT - 1)) and not mask & (1 << (signal.SIGQUIT - 1))
    result = stop_group(group, PATIENT)
    assert result.signals == ['SIGINT'], result.holdouts


def test_poll_reports_each_exit_once() -> None:
    """poll() returns a finished command once, with its exit code."""
    group = ProcessGroup(
        [
            Command('quick', (sys.executable, '-c', 'raise SystemExit(4)')),
            Command('slow', SLEEPER),
        ],
        env=os.environ,
    )
    group.spawn()
    deadline = time.monotonic() + 10
    exits: list[ExitInfo] = []
    while not exits:
        assert time.monotonic() < deadline
        exits = group.poll()
        time.sleep(0.02)
    assert exits[0].name == 'quick' and exits[0].returncode == 4
    assert exits[0].describe() == f'quick (pid {exits[0].pid}) exited with code 4'
    assert group.poll() == []
    stop_group(group, QUICK)


def test_escalation_reaches_sigkill_and_grandchildren(tmp_path: Path) -> None:
    """A child ignoring SIGINT and SIGTERM, and its grandchild, end with SIGKILL."""
    pid_file = tmp_path / 'grandchild.pid'
    group = ProcessGroup(
        [
            Command(
                'stubborn',
                stand_in(
                    '--ignore-signals', '--grandchild', '--grandchild-pid-file', str(pid_file)
                ),
            )
        ],
        env=os.environ,
    )
    group.spawn()
    wait_for(pid_file)
    grandchild = int(pid_file.read_text())
    result = stop_group(group, QUICK)
    assert result.signals == ['SIGINT', 'SIGTERM', 'SIGKILL']
    holdouts = result.holdouts
    assert list(holdouts) == ['SIGTERM', 'SIGKILL'] and len(holdouts['SIGKILL']) == 2
    assert holdouts['SIGTERM'][0].startswith(f'stubborn (pid {group.pids["stubborn"]}, ')
    assert result.exits[0].returncode == -signal.SIGKILL
    assert result.survivors == []
    assert gone(grandchild) and gone(group.pids['stubborn'])


def test_sigkill_reaches_a_stopped_process(tmp_path: Path) -> None:
    """A SIGSTOPped child that ignores SIGINT/SIGTERM is still killed."""
    ready = tmp_path / 'ready'
    group = ProcessGroup(
        [Command('stopped', stand_in('--ignore-signals', '--ready-file', str(ready)))],
        env=os.environ,
    )
    group.spawn()
    wait_for(ready)
    os.kill(group.pids['stopped'], signal.SIGSTOP)
    result = stop_group(group, QUICK)
    assert result.signals[-1] == 'SIGKILL'
    assert gone(group.pids['stopped'])


def test_grandchild_that_left_the_group_is_found_by_marker(tmp_path: Path) -> None:
    """A grandchild in its own session is still stopped, found through the env marker."""
    pid_file = tmp_path / 'escaped.pid'
    group = ProcessGroup(
        [
            Command(
                'parent', stand_in('--escape-grandchild', '--grandchild-pid-file', str(pid_file))
            )
        ],
        env=os.environ,
        marker=('FOOTHOLD_TEST_MARKER', str(tmp_path)),
    )
    group.spawn()
    wait_for(pid_file)
    escaped = int(pid_file.read_text())
    assert os.getpgid(escaped) != group.pgid
    result = stop_group(group, QUICK)
    assert result.signals[-1] == 'SIGKILL'  # it ignores SIGINT/SIGTERM
    assert gone(escaped)


def test_parent_death_signal_stops_orphaned_graph(tmp_path: Path) -> None:
    """If the supervisor dies, its graph processes get SIGTERM (PR_SET_PDEATHSIG)."""
    pid_file = tmp_path / 'child.pid'
    code = (
        'import os, sys, time\n'
        'from process_supervisor.process_group import Command, ProcessGroup\n'
        f'group = ProcessGroup([Command("n", ({sys.executable!r}, "-c",'
        ' "import time; time.sleep(30)"))], env=os.environ)\n'
        'group.spawn()\n'
        f'open({str(pid_file)!r}, "w").write(str(group.pids["n"]))\n'
        'time.sleep(30)\n'
    )
    import subprocess

    supervisor = subprocess.Popen([sys.executable, '-c', code], env=os.environ)
    try:
        wait_for(pid_file)
        while not pid_file.read_text():
            time.sleep(0.02)
        child = int(pid_file.read_text())
        supervisor.kill()
        supervisor.wait()
        deadline = time.monotonic() + 5
        while not gone(child):
            assert time.monotonic() < deadline, 'graph process outlived its supervisor'
            time.sleep(0.05)
    finally:
        supervisor.kill()
